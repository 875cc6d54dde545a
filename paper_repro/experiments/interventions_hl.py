"""``train-hl-interventions``: the colour twin's HL pipeline trained with expert interventions.

``table-colours`` shows every randomised pipeline missing the paper's scene by collisions, and
``table-clearance`` shows that charging close passes in the reward moves the passes out without
making the seeds meet issue 16's targets more often. This trains the colour twin
(``train-hl-randomised --colours``: the same demos, trunk, RLPD settings, budget and layouts) with
one change, HIL-SERL's: the scripted expert takes over whenever the policy's subgoal would pass
nearer than 0.6 m to an obstacle, and the refused subgoal is charged as a collision (RLIF's signal;
``agents.high_level.interventions``). The policy sees what the twin sees; evaluation flies it alone.

  data/runs/hl_rlpd_randomised_colours_interventions[_seed<K>]/         the run (resumable)
  data/checkpoints/hl_rlpd_randomised_colours_interventions[_seed<K>]/  the shipped policy, and its run's
                                                                       interventions.csv (``keep_log``)

The demos and trunk are the colour twin's (recorded or pretrained here when missing, into the same
folders). The run folder keeps its rule (``interventions.json``); a resume with another is refused.
"""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path
from typing import Any

from paper_repro import atomic, paths
from paper_repro.agents.high_level.clearance import ClearanceShaping
from paper_repro.agents.high_level.interventions import InterventionRule
from paper_repro.experiments import clearance_hl
from paper_repro.experiments.twin_variant import TwinVariant, demo_config, twin_sources

RULE = InterventionRule()
VARIANT = TwinVariant("interventions")
NAME = VARIANT.name
shipped_name, shipped_dir = VARIANT.shipped_name, VARIANT.shipped_dir
seed_folders, train_config = VARIANT.seed_folders, VARIANT.train_config


def run(seed: int = 0, fresh: bool = False, demo_env=None, env=None, allow_random_trunk: bool = False,
        progress: bool = True) -> dict[str, Any]:
    """Demos and trunk (the colour twin's, made if missing), RLPD with interventions, and shipping; the
    training summary. ``demo_env`` replaces the recording env, ``env`` the HL env, and
    ``allow_random_trunk`` skips pretraining (tests)."""
    return train_variant(VARIANT, None, seed, fresh, demo_env, env, allow_random_trunk, progress)


def train_variant(variant: TwinVariant, shaping: ClearanceShaping | None, seed: int = 0, fresh: bool = False,
                  demo_env=None, env=None, allow_random_trunk: bool = False, progress: bool = True, *,
                  rule: InterventionRule = RULE) -> dict[str, Any]:
    """``variant`` of the colour twin trained with ``rule``'s interventions and, unless ``shaping`` is None,
    clearance shaping in its reward (``clearance_hl``'s wrapper, its numbers kept in the run folder); shipped to
    ``variant``'s folder. ``env`` is the plain HL env (the shaping wraps it)."""
    from paper_repro.agents.high_level import interventions_train, ship as ship_lib

    hl = variant.train_config(seed)  # a bad seed: an error before any work
    run_folder = paths.run_dir(hl.run_name)
    demos, trunk = twin_sources(demo_env, allow_random_trunk, progress)
    with clearance_hl.training_env(hl, run_folder, shaping, fresh, env) as train_env:
        summary = interventions_train.train(
            hl, rule, demo_config().expert, demo_path=demos, trunk_path=trunk, fresh=fresh, env=train_env,
            allow_random_trunk=allow_random_trunk, progress=progress)
    target = paths.checkpoints_dir() / variant.shipped_name(seed)
    ship_lib.ship(run_folder, target=target)
    keep_log(run_folder, target)
    command = "train-hl-" + variant.change.replace("_", "-")
    print(f"{command}: {summary['env_steps']} env steps, {summary['wall_clock_s'] / 60:.1f} min, "
          f"{summary['interventions']} interventions ({summary['expert_steps']} expert steps); shipped to {target}")
    extra = {} if shaping is None else {"shaping": dataclasses.asdict(shaping)}
    return {**summary, "shipped": str(target), "demos_path": str(demos), "trunk": str(trunk), "seed": seed, **extra}


def keep_log(run_folder: Path, target: Path) -> None:
    """Copy the run's interventions log beside the policy it shipped (``data/runs`` is not committed), so
    ``table-interventions`` draws the seed's training row in a clone that never trained it."""
    from paper_repro.agents.high_level.interventions_train import LOG_FILE

    with atomic.replacing(target / LOG_FILE) as temporary:
        shutil.copyfile(run_folder / LOG_FILE, temporary)
