"""``train-hl-clearance``: the colour twin's HL pipeline with clearance shaping in its RLPD reward.

``table-colours`` shows every randomised pipeline missing the paper's scene by collisions: a seed
clips the cone beside the near-cube area, another the capsule behind the cylinder, and a third of
the twin's successful runs pass nearer than 0.6 m to an obstacle, where the expert's route keeps 1 m.
This trains the colour twin (``train-hl-randomised --colours``: the same demos, the same trunk, the
same RLPD settings and budget, the same colour-randomised layouts) with one change, the training
env's reward: ``agents.high_level.clearance`` charges each HL step the clearance missing below the
expert's 1 m (``ClearanceShaping``). The policy sees what the twin sees; only what it is paid for
passing close differs, so ``table-clearance`` can set the two pipelines' seeds side by side.

  data/runs/hl_rlpd_randomised_colours_clearance[_seed<K>]/         the run (resumable like train-hl's)
  data/checkpoints/hl_rlpd_randomised_colours_clearance[_seed<K>]/  the shipped policy

The demos and trunk are the colour twin's (recorded or pretrained here when missing, into the same
folders, so either command resumes them). The run folder keeps the shaping it was trained with
(``shaping.json``); a resume with other numbers is refused.
"""

from __future__ import annotations

import contextlib
import dataclasses
from typing import Any, Iterator

from paper_repro import paths
from paper_repro.agents.high_level import run_settings
from paper_repro.agents.high_level.clearance import ClearancePenalty, ClearanceShaping
from paper_repro.experiments.twin_variant import TwinVariant, twin_sources

SHAPING = ClearanceShaping()
VARIANT = TwinVariant("clearance")
NAME = VARIANT.name
SHAPING_FILE = "shaping.json"
shipped_name, shipped_dir = VARIANT.shipped_name, VARIANT.shipped_dir
seed_folders, train_config = VARIANT.seed_folders, VARIANT.train_config


def check_shaping(run_folder, shaping: ClearanceShaping, fresh: bool) -> None:
    """Refuse to resume a run trained with other shaping numbers; record them in a new run."""
    run_settings.keep(run_folder / SHAPING_FILE, dataclasses.asdict(shaping), "clearance shaping", fresh)


@contextlib.contextmanager
def training_env(hl, run_folder, shaping: ClearanceShaping | None, fresh: bool, env=None) -> Iterator[Any]:
    """The env an HL run trains in: ``env`` (else a plain HL env for ``hl``, closed afterwards), wrapped in
    ``shaping`` unless it is None. The shaping numbers are checked against the run folder's before, and written
    back after a fresh run, because a fresh run empties the folder."""
    from paper_repro.agents.high_level import evaluate

    if shaping is not None:
        check_shaping(run_folder, shaping, fresh)
    plain = env or evaluate.make_env(controller=hl.controller, env_config=hl.env)
    try:
        yield plain if shaping is None else ClearancePenalty(plain, shaping)
    finally:
        if env is None:
            plain.close()
    if fresh and shaping is not None:
        check_shaping(run_folder, shaping, False)


def run(seed: int = 0, fresh: bool = False, demo_env=None, env=None, allow_random_trunk: bool = False,
        progress: bool = True) -> dict[str, Any]:
    """Demos and trunk (the colour twin's, made if missing), RLPD with clearance shaping, and shipping; the
    training summary. ``demo_env`` replaces the recording env, ``env`` the plain HL env that the shaping
    wraps, and ``allow_random_trunk`` skips pretraining (tests)."""
    from paper_repro.agents.high_level import ship as ship_lib
    from paper_repro.agents.high_level.train import train

    hl = train_config(seed)  # a bad seed: an error before any work
    run_folder = paths.run_dir(hl.run_name)
    demos, trunk = twin_sources(demo_env, allow_random_trunk, progress)
    with training_env(hl, run_folder, SHAPING, fresh, env) as shaped:
        summary = train(hl, demo_path=demos, fresh=fresh, ship=False, trunk_path=trunk, env=shaped,
                        allow_random_trunk=allow_random_trunk, progress=progress)
    target = paths.checkpoints_dir() / shipped_name(seed)
    ship_lib.ship(run_folder, target=target)
    print(f"train-hl-clearance: {summary['env_steps']} env steps, {summary['wall_clock_s'] / 60:.1f} min; shipped "
          f"to {target}")
    return {**summary, "shipped": str(target), "demos_path": str(demos), "trunk": str(trunk), "seed": seed,
            "shaping": dataclasses.asdict(SHAPING)}
