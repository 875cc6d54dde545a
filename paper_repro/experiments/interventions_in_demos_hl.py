"""``train-hl-interventions-in-demos``: the intervention-trained colour twin, its expert steps also used as demos.

``train-hl-interventions`` stores the expert's take-overs in the online buffer only, where they are a
few hundred of its ~16,000 rows (``figures/table_interventions_training.md``: the expert flies 2-5 %
of the env steps early on, under 1 % late), so half of every batch (the demos') never sees a
correction near an obstacle, and the other half seldom does. HIL-SERL (Luo et al. 2024) adds each
intervention to the demo buffer as well as the online one. This trains the same pipeline (the
colour twin's demos, trunk, layouts, RLPD settings and budget, the 0.6 m trigger, the hold and the
penalty) with that one change: :data:`RULE`'s ``into_demos``, so the demos' half of each batch is
drawn from the 80 demos' rows and the expert's flown rows together
(``agents.high_level.interventions_train.mixed_batch``).

  data/runs/hl_rlpd_randomised_colours_interventions_in_demos[_seed<K>]/         the run (resumable)
  data/checkpoints/hl_rlpd_randomised_colours_interventions_in_demos[_seed<K>]/  the shipped policy

The run folder keeps its rule (``interventions.json``) and which online rows are the expert's
(``expert_rows.csv``); a resume with another rule is refused. Evaluation flies the policy alone, on
the plain env; ``table-interventions`` sets its seeds beside the other pipelines'.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from paper_repro.experiments import interventions_hl
from paper_repro.experiments.twin_variant import TwinVariant

RULE = dataclasses.replace(interventions_hl.RULE, into_demos=True)
VARIANT = TwinVariant("interventions_in_demos")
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
