"""``train-hl-randomised``: the HL pipeline on randomised scenes, shipped beside the paper's policy.

The paper trains in one scene from one start and says its generalisation "is currently tied to the
diversity of the training data". This trains the same HL (the kit's RLPD trainer, same settings)
on randomised layouts of the paper's training primitives (``scenario.random_layout``): the
expert's demos on those layouts, the trunks pretrained on their imagery, and RLPD episodes that
each fly in a seeded training layout. ``--layouts N`` limits every step to the first N layouts
(seeds 0..N-1; 0 = unlimited), for the curve of held-out success against training layouts:

  data/demos/expert_demos_randomised[_N]/        the demos (one per layout when unlimited)
  data/checkpoints/encoder_randomised[_N]/       the pretrained trunk (pretrain-encoder --scenes)
  data/runs/hl_rlpd_randomised[_N]/              the run (resumable like train-hl's)
  data/checkpoints/hl_rlpd_randomised[_N]/       the shipped policy (ship-hl's atomic swap)

Every step resumes. ``--fresh`` re-records the demos and restarts the run; the trunk is kept
unless ``--fresh-trunk``, because its frames are poses drawn over the layouts, not the demos, so
neither the expert nor the subgoal frame changes them. Nothing of the paper's pipeline (its demos, trunk, run, shipped policy) is
touched; the paper's policy stays the default for the paper's tables.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from paper_repro import paths
from paper_repro.config import DemoConfig, HLTrainConfig
from paper_repro.scenario import LAYOUT_GOAL_AREAS, RANDOMISED, check_training_layout_seed


def scenes(layouts: int) -> str:
    """The scenario name of ``layouts`` training layouts (0: unlimited): ``randomised[_N]``."""
    if isinstance(layouts, bool) or not isinstance(layouts, int) or layouts < 0:
        raise ValueError(f"layouts = {layouts!r} is not allowed: use 0 (unlimited) or a number of layouts >= 1")
    if layouts:
        check_training_layout_seed(layouts - 1, f"layouts = {layouts}: its largest layout seed")
    return RANDOMISED if layouts == 0 else f"{RANDOMISED}_{layouts}"


def shipped_name(layouts: int) -> str:
    """The shipped policy's folder name under ``data/checkpoints``."""
    from paper_repro.agents.high_level import policy as policy_lib

    return f"{policy_lib.SHIPPED_DIR}_{scenes(layouts)}"


def shipped_dir(layouts: int) -> Path:
    """The shipped policy trained on ``layouts`` layouts (this scale's, else the checkout's)."""
    return paths.shipped(f"checkpoints/{shipped_name(layouts)}")


def train_config(layouts: int = 0, **overrides: Any) -> HLTrainConfig:
    """train-hl's config at this scale, flying in the randomised layouts."""
    base = HLTrainConfig.for_scale(**overrides)
    env = dataclasses.replace(base.env, scenario=scenes(layouts), goal_areas=LAYOUT_GOAL_AREAS)
    return dataclasses.replace(base, env=env, run_name=f"{base.run_name}_{scenes(layouts)}")


def demo_config(layouts: int = 0, **overrides: Any) -> DemoConfig:
    """``make demos``' config at this scale, on the randomised layouts."""
    return DemoConfig.for_scale(scenario=RANDOMISED, layouts=layouts, **overrides)


def run(layouts: int = 0, fresh: bool = False, fresh_trunk: bool = False, demo_env=None, env=None,
        allow_random_trunk: bool = False, progress: bool = True) -> dict[str, Any]:
    """Demos, trunk pretraining, HL training and shipping on ``layouts`` layouts; the training summary.

    ``fresh``: re-record the demos and restart the run; ``fresh_trunk``: also pretrain the trunk again.

    ``demo_env`` / ``env`` replace the recording and training envs and ``allow_random_trunk`` skips
    pretraining (tests)."""
    from paper_repro.agents.high_level import pretrain, ship as ship_lib
    from paper_repro.agents.high_level.train import train
    from paper_repro.demos import recorder

    name = scenes(layouts)  # a bad value: an error before any work
    demos = paths.demos_dir() / f"expert_demos_{name}"
    config = demo_config(layouts)
    own_env = demo_env is None
    demo_env = demo_env or recorder.make_env(config.controller, config.fog_density, config.noise,
                                             recorder.demo_env_config(config))
    try:
        recorded = recorder.record_demos(config, demos, env=demo_env, overwrite=fresh, progress=progress)
    finally:
        if own_env:
            demo_env.close()
    print(f"train-hl-randomised: {recorded.get('demos', '?')} demos on {name} in {demos}")
    trunk = pretrain.randomised_output_path(name)
    if not allow_random_trunk and (fresh_trunk or not trunk.exists()):
        pretrain.train(pretrain.config_for_scenes(name), output=trunk, progress=progress)
    hl = train_config(layouts)
    summary = train(hl, demo_path=demos, fresh=fresh, ship=False, trunk_path=trunk, env=env,
                    allow_random_trunk=allow_random_trunk, progress=progress)
    target = paths.checkpoints_dir() / shipped_name(layouts)
    ship_lib.ship(paths.run_dir(hl.run_name), target=target)
    print(f"train-hl-randomised: {summary['env_steps']} env steps, {summary['wall_clock_s'] / 60:.1f} min; shipped "
          f"to {target}")
    return {**summary, "shipped": str(target), "demos_path": str(demos), "trunk": str(trunk)}
