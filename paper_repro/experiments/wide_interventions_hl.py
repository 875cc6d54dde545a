"""``train-hl-wide-interventions``: the intervention-trained colour twin with a wider take-over margin.

``train-hl-interventions`` lets the expert take over when the policy's subgoal line passes nearer than
0.6 m to an obstacle (``interventions_hl.RULE``: the expert's hard limit). That leaves the LL
about 0.17 m between the line and the hull (~0.43 m), less than the LL's worst cross-track error
when it follows a turning path (about 0.3 m, ``figures/table_ll_tracking_paths.md``), and its seeds
still miss areas of the paper's scene by collisions. This trains the same pipeline (the colour
twin's demos, trunk, layouts, RLPD settings and budget, the same hold and penalty) with one number
changed, the trigger: :data:`TRIGGER` m, the hull plus that cross-track error, so a subgoal the
LL could fly into an obstacle is one the expert refuses.

  data/runs/hl_rlpd_randomised_colours_wide_interventions[_seed<K>]/         the run (resumable)
  data/checkpoints/hl_rlpd_randomised_colours_wide_interventions[_seed<K>]/  the shipped policy

The run folder keeps its rule (``interventions.json``); a resume with another is refused.
Evaluation flies the policy alone, on the plain env; ``table-interventions`` sets its seeds beside
the 0.6 m pipeline's.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from paper_repro.experiments import interventions_hl
from paper_repro.experiments.twin_variant import TwinVariant

TRIGGER = 0.8  # m: the hull (~0.43 m) plus the LL's worst cross-track error on turning paths (~0.3 m), rounded up
RULE = dataclasses.replace(interventions_hl.RULE, trigger=TRIGGER)
VARIANT = TwinVariant("wide_interventions")
NAME = VARIANT.name
shipped_name, shipped_dir = VARIANT.shipped_name, VARIANT.shipped_dir
seed_folders, train_config = VARIANT.seed_folders, VARIANT.train_config


def run(seed: int = 0, fresh: bool = False, demo_env=None, env=None, allow_random_trunk: bool = False,
        progress: bool = True) -> dict[str, Any]:
    """Demos and trunk (the colour twin's, made if missing), RLPD with :data:`RULE`'s interventions, and
    shipping; the training summary. ``demo_env`` replaces the recording env, ``env`` the HL env, and
    ``allow_random_trunk`` skips pretraining (tests)."""
    return interventions_hl.train_variant(VARIANT, None, seed, fresh, demo_env, env, allow_random_trunk, progress,
                                          rule=RULE)
