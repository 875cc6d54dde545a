"""``config`` as a package: every name reachable from ``paper_repro.config``, and ``from_dict``
rebuilds every config class from its JSON."""

from __future__ import annotations

import dataclasses
import json

import pytest

from paper_repro import config
from paper_repro.config import ConfigError, from_dict

CONFIG_CLASSES = sorted((value for value in vars(config).values()
                         if isinstance(value, type) and dataclasses.is_dataclass(value)), key=lambda c: c.__name__)


def _variants(cls) -> list:
    """The default config, its scale variants and presets, and a variant with every tuple changed."""
    found = [cls()]
    if hasattr(cls, "for_scale"):
        found.append(cls.for_scale())
    presets = {config.NoiseConfig: config.NOISE_PRESETS, config.RLPDConfig: config.RLPD_PRESETS}.get(cls, {})
    found.extend(presets.values())
    if cls is config.SonarConfig:
        found.append(config.SonarConfig.for_model("kit"))
    if cls is config.LowLevelTrainConfig:
        found.append(cls().for_dynamics("holoocean"))
    if cls is config.SimConfig:
        found.append(cls(current=(0.2, -0.1, 0.0), noise=config.NoiseConfig.preset("paper")))
    return found


def test_every_config_class_is_found_and_frozen():
    import sys

    defined = {value for name, module in sys.modules.items() if name.startswith("paper_repro.config.")
               for value in vars(module).values()
               if isinstance(value, type) and dataclasses.is_dataclass(value) and value.__module__ == name}
    assert defined == set(CONFIG_CLASSES) and {cls.__name__ for cls in defined} >= {"SimConfig", "HLTrainConfig"}
    assert all(cls.__dataclass_params__.frozen for cls in CONFIG_CLASSES)


@pytest.mark.parametrize("cls", CONFIG_CLASSES, ids=lambda cls: cls.__name__)
def test_from_dict_round_trips_through_json(cls):
    for value in _variants(cls):
        data = json.loads(json.dumps(config.describe(value)))
        rebuilt = from_dict(cls, data)
        assert rebuilt == value and type(rebuilt) is cls
        assert config.describe(rebuilt) == config.describe(value)


def test_from_dict_keeps_defaults_for_fields_a_file_does_not_have():
    data = config.describe(config.LowLevelTrainConfig())
    del data["tracking_validation_commands"], data["env"]["sim"]["current"]
    assert from_dict(config.LowLevelTrainConfig, data) == config.LowLevelTrainConfig()


def test_from_dict_names_an_unknown_field():
    with pytest.raises(ConfigError, match=r"SimConfig has no field 'warp_drive'"):
        from_dict(config.LowLevelEnvConfig, {"sim": {"warp_drive": 1}})


def test_from_dict_validates_like_the_constructor():
    with pytest.raises(ConfigError, match=r"CameraConfig.width = 3 is not allowed"):
        from_dict(config.SimConfig, {"camera": {"width": 3}})
    with pytest.raises(ConfigError, match=r"CameraConfig must be rebuilt from a mapping"):
        from_dict(config.CameraConfig, [84, 84])
    with pytest.raises(TypeError, match="not a dataclass type"):
        from_dict(dict, {})


def test_each_section_module_is_reexported():
    from paper_repro.config import (checks, control, demos, environments, high_level, low_level, planning, protocols,
                                    scale, simulator)

    for module in (scale, checks, simulator, environments, control, planning, low_level, demos, high_level, protocols):
        public = [name for name, value in vars(module).items()
                  if not name.startswith("_") and getattr(value, "__module__", module.__name__) == module.__name__
                  and not isinstance(value, type(dataclasses))]
        missing = [name for name in public if name not in ("annotations", "T") and getattr(config, name, None) is None]
        assert not missing, f"{module.__name__}: not re-exported from paper_repro.config: {missing}"


def test_the_values_that_lived_in_their_modules_are_config_and_validated():
    from paper_repro.agents.low_level import train as ll_train
    from paper_repro.control import PDController, PDGains

    assert PDGains is config.PDGains and PDController().gains == config.PDGains()
    assert ll_train.default_config() == config.LowLevelTrainConfig.for_scale()
    assert config.LowLevelTrainConfig.for_scale().total_steps == 400  # smoke (the tests' scale)
    assert config.LowLevelTrainConfig.for_scale("holoocean", seed=3).seed == 3
    for bad, match in ((lambda: config.PDGains(yaw=-0.1), r"PDGains.yaw = -0.1"),
                       (lambda: config.LearnedRunConfig(max_hl_steps=0), r"max_hl_steps = 0"),
                       (lambda: config.ExpertPathsConfig(runs_per_goal=0), r"runs_per_goal = 0")):
        with pytest.raises(ConfigError, match=match):
            bad()

