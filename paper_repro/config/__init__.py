"""Every configuration of the kit: frozen dataclasses, validated on construction.

No Hydra. A configuration is a frozen dataclass; ``dataclasses.replace`` makes a variant.
Every ``__post_init__`` validates its fields and raises :class:`ConfigError` naming the
field, the bad value and what is allowed. ``describe`` turns a config into a plain dict and
``from_dict(cls, data)`` turns that dict (or its JSON) back into the config.

The one scale switch lives here and nowhere else: ``PAPER_REPRO_SCALE=smoke|paper``
(default ``paper``). ``smoke`` shrinks every experiment so that the tests and notebooks
run the real code quickly; ``paper`` runs at the paper's episode counts and budgets.

One module per section, each importing only those above it; every name is re-exported here,
so callers write ``from paper_repro.config import X`` whichever module holds ``X``:

- ``scale``: the scale switch and :class:`ConfigError`
- ``checks``: the validation helpers and the shared choices (LL controllers, vehicle presets)
- ``simulator``: camera and fog, sonar, sensor noise and its presets, the world
- ``environments``: the LL and HL MDPs
- ``control``: the PD controller's gains
- ``planning``: RRT*, potential field, waypoint follower, the trajectory table and its learned runs
- ``low_level``: SAC + HER training
- ``demos``: the scripted expert, the demo dataset, the expert's success measurement and paths
- ``high_level``: RLPD, its trunk and pretraining, HL training
- ``protocols``: the HL success tables' protocols (seed, episodes per area, fog, noise)
- ``serialize``: ``describe`` and ``from_dict``
"""

from paper_repro.config.scale import DEFAULT_SCALE, SCALE_ENV_VAR, SCALES, ConfigError, by_scale, is_smoke, scale
from paper_repro.config.checks import (DYNAMICS_PRESETS, LL_CONTROLLERS, check_choice, check_names, check_number,
                                       check_shape, is_run_name, reject)
from paper_repro.config.simulator import (MAX_CURRENT, NOISE_PRESETS, SONAR_MODEL_DEFAULTS, SONAR_MODELS, CameraConfig,
                                          NoiseConfig, SimConfig, SonarConfig)
from paper_repro.config.environments import (START_VELOCITY_LIMITS, START_VELOCITY_LIMITS_BY_DYNAMICS,
                                             SUBGOAL_REFERENCES, HighLevelEnvConfig, LowLevelEnvConfig)
from paper_repro.config.control import PDGains
from paper_repro.config.planning import (FollowerConfig, LearnedRunConfig, PotentialFieldConfig, RRTStarConfig,
                                         TrajectoryTableConfig)
from paper_repro.config.low_level import LowLevelTrainConfig
from paper_repro.config.demos import DemoConfig, ExpertConfig, ExpertEvalConfig, ExpertPathsConfig, check_conditions
from paper_repro.config.high_level import (CONCURRENT_FIELDS, HL_TRAIN_MODES, RLPD_PRESETS, HLTrainConfig, PretrainConfig,
                                           RLPDConfig,
                                           TrunkConfig)
from paper_repro.config.protocols import (AREA_ORDER, CROSS_CURRENTS, CURRENTS_PROTOCOL, FOG_PROTOCOL, NOISE_PROTOCOL,
                                          SUCCESS_TABLE_SEED, TESTS_PROTOCOL, SuccessTableProtocol)
from paper_repro.config.serialize import describe, from_dict

__all__ = [
    "DEFAULT_SCALE", "SCALE_ENV_VAR", "SCALES", "ConfigError", "by_scale", "is_smoke", "scale",
    "DYNAMICS_PRESETS", "LL_CONTROLLERS", "check_choice", "check_names", "check_number", "check_shape", "is_run_name", "reject",
    "MAX_CURRENT", "NOISE_PRESETS", "SONAR_MODEL_DEFAULTS", "SONAR_MODELS", "CameraConfig", "NoiseConfig",
    "SimConfig", "SonarConfig",
    "START_VELOCITY_LIMITS", "START_VELOCITY_LIMITS_BY_DYNAMICS", "SUBGOAL_REFERENCES", "HighLevelEnvConfig", "LowLevelEnvConfig",
    "PDGains",
    "FollowerConfig", "LearnedRunConfig", "PotentialFieldConfig", "RRTStarConfig", "TrajectoryTableConfig",
    "LowLevelTrainConfig",
    "DemoConfig", "ExpertConfig", "ExpertEvalConfig", "ExpertPathsConfig", "check_conditions",
    "CONCURRENT_FIELDS", "HL_TRAIN_MODES", "RLPD_PRESETS", "HLTrainConfig", "PretrainConfig", "RLPDConfig", "TrunkConfig",
    "AREA_ORDER", "CROSS_CURRENTS", "CURRENTS_PROTOCOL", "FOG_PROTOCOL", "NOISE_PROTOCOL", "SUCCESS_TABLE_SEED",
    "TESTS_PROTOCOL", "SuccessTableProtocol",
    "describe", "from_dict",
]
