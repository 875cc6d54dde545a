"""``train-hl-clearance-interventions``: the colour twin's HL pipeline trained with both of its fixes.

Each change alone moved the colour twin's passes out from the obstacles: clearance shaping
(``train-hl-clearance``) charges every HL step that passes nearer than the expert's 1 m, a dense
signal that never stops a collision; expert interventions (``train-hl-interventions``) stop the
subgoals that would pass nearer than 0.6 m and charge them as collisions, a sparse signal that
only fires at the edge. Their seeds still miss the paper's scene by collisions, one area per seed.
This trains the colour twin (the same demos, trunk, RLPD settings, budget and layouts) with both:
the shaped reward of ``clearance_hl.SHAPING`` and the take-overs of ``interventions_hl.RULE``, the
same numbers as each pipeline alone, so ``table-interventions`` can set the three side by side.

  data/runs/hl_rlpd_randomised_colours_clearance_interventions[_seed<K>]/         the run (resumable)
  data/checkpoints/hl_rlpd_randomised_colours_clearance_interventions[_seed<K>]/  the shipped policy

The run folder keeps both settings (``shaping.json``, ``interventions.json``); a resume with other
numbers is refused. Evaluation flies the policy alone, on the plain env.
"""

from __future__ import annotations

from typing import Any

from paper_repro.experiments import clearance_hl, interventions_hl
from paper_repro.experiments.twin_variant import TwinVariant

SHAPING, RULE = clearance_hl.SHAPING, interventions_hl.RULE
VARIANT = TwinVariant("clearance_interventions")
NAME = VARIANT.name
shipped_name, shipped_dir = VARIANT.shipped_name, VARIANT.shipped_dir
seed_folders, train_config = VARIANT.seed_folders, VARIANT.train_config


def run(seed: int = 0, fresh: bool = False, demo_env=None, env=None, allow_random_trunk: bool = False,
        progress: bool = True) -> dict[str, Any]:
    """Demos and trunk (the colour twin's, made if missing), RLPD with clearance shaping and interventions,
    and shipping; the training summary. ``demo_env`` replaces the recording env, ``env`` the plain HL env
    that the shaping wraps, and ``allow_random_trunk`` skips pretraining (tests)."""
    return interventions_hl.train_variant(VARIANT, SHAPING, seed, fresh, demo_env, env, allow_random_trunk, progress)
