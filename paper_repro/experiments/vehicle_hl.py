"""``train-hl-vehicle``: the HL pipeline on another vehicle preset, the HL rows of ``table-vehicles``.

The paper's tables use the default preset (``SimConfig().dynamics``). To compare the presets on
the HL as well, this records the expert's demos with the other preset's LL policy, trains the HL
on them with the same settings and the same pretrained trunk (the images do not depend on the
vehicle), and ships the result beside the paper's policy:

  data/demos/expert_demos_<preset>/      the demos (not committed, like the paper's)
  data/runs/hl_rlpd_<preset>/            the run (resumable like train-hl's)
  data/checkpoints/hl_rlpd_<preset>/     the shipped policy (ship-hl's atomic swap)

Nothing of the paper's pipeline (its demos, run, shipped policy, results) is touched.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from paper_repro import paths
from paper_repro.config import DYNAMICS_PRESETS, ConfigError, DemoConfig, HLTrainConfig, SimConfig


def shipped_dir(dynamics: str) -> Path:
    """Where the HL policy trained on ``dynamics`` is shipped (the default preset: the paper's)."""
    from paper_repro.agents.high_level import policy as policy_lib

    if dynamics == SimConfig().dynamics:
        return policy_lib.shipped_dir()
    return paths.shipped(f"checkpoints/{policy_lib.SHIPPED_DIR}_{dynamics}")


def _check(dynamics: str) -> None:
    if dynamics not in DYNAMICS_PRESETS or dynamics == SimConfig().dynamics:
        others = [d for d in DYNAMICS_PRESETS if d != SimConfig().dynamics]
        raise ConfigError(f"dynamics {dynamics!r} is not allowed here: one of {', '.join(others)} (the default "
                          f"preset's HL is train-hl's)")


def run(dynamics: str = "holoocean", fresh: bool = False) -> dict[str, Any]:
    """Demos, HL training and shipping for one non-default preset; returns the training summary."""
    from paper_repro.agents.high_level import ship as ship_lib
    from paper_repro.agents.high_level.train import train
    from paper_repro.demos import recorder

    _check(dynamics)
    base = HLTrainConfig.for_scale()
    env_config = dataclasses.replace(base.env, sim=dataclasses.replace(base.env.sim, dynamics=dynamics))
    config = dataclasses.replace(base, env=env_config, run_name=f"{base.run_name}_{dynamics}")
    demos = paths.data_dir() / "demos" / f"expert_demos_{dynamics}"
    demo_config = DemoConfig.for_scale()
    env = recorder.make_env(demo_config.controller, demo_config.fog_density, demo_config.noise, env_config)
    try:
        recorded = recorder.record_demos(demo_config, demos, env=env, overwrite=fresh)
    finally:
        env.close()
    print(f"train-hl-vehicle: {recorded.get('demos', '?')} demos on {dynamics!r} in {demos}")
    summary = train(config, demo_path=demos, fresh=fresh, ship=False)
    target = paths.checkpoints_dir() / shipped_dir(dynamics).name
    ship_lib.ship(paths.run_dir(config.run_name), target=target)
    print(f"train-hl-vehicle: {summary['env_steps']} env steps, {summary['wall_clock_s'] / 60:.1f} min; shipped "
          f"to {target}")
    return summary
