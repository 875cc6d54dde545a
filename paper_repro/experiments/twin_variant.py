"""A variant of the colour twin's HL pipeline: one training change, everything else the twin's.

``train-hl-clearance`` and ``train-hl-interventions`` each train the colour twin
(``train-hl-randomised --colours``: its demos, trunk, layouts, RLPD settings and budget) with one
change, so their tables can set their seeds beside the twin's. This holds what they share: the run
and shipped names (the twin's plus ``_<change>``), the train config, the trained seeds, and the
twin's demos and trunk (recorded or pretrained when missing, into the twin's folders, so either
command resumes them).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from paper_repro import paths
from paper_repro.config import HLTrainConfig
from paper_repro.experiments import randomised_hl

SCENES = randomised_hl.scenes(0, colours=True)  # the colour twin's layouts, demos and trunk


@dataclasses.dataclass(frozen=True)
class TwinVariant:
    """The colour twin trained with one change, named by ``change`` ("clearance", "interventions")."""

    change: str

    @property
    def name(self) -> str:
        return f"{SCENES}_{self.change}"

    def shipped_name(self, seed: int = 0) -> str:
        from paper_repro.agents.high_level import policy as policy_lib

        return f"{policy_lib.SHIPPED_DIR}_{self.name}{randomised_hl.seed_suffix(seed)}"

    def shipped_dir(self, seed: int = 0) -> Path:
        """The shipped policy of RLPD seed ``seed`` (this scale's, else the checkout's)."""
        return paths.shipped(f"checkpoints/{self.shipped_name(seed)}")

    def seed_folders(self) -> dict[int, Path]:
        """{RLPD seed: folder} of the trained seeds, in seed order."""
        found = {seed: self.shipped_dir(seed) for seed in range(randomised_hl.MAX_SEEDS + 1)}
        return {seed: folder for seed, folder in found.items() if (folder / "policy.npz").exists()}

    def train_config(self, seed: int = 0, **overrides: Any) -> HLTrainConfig:
        """The colour twin's train config with RLPD seed ``seed``, in a run folder of its own."""
        twin = randomised_hl.train_config(0, seed=seed, colours=True, **overrides)
        base = HLTrainConfig.for_scale(seed=seed, **overrides)
        return dataclasses.replace(twin, run_name=f"{base.run_name}_{self.name}{randomised_hl.seed_suffix(seed)}")


def demo_config():
    """The twin's demo config (its expert is the one that recorded the demos)."""
    return randomised_hl.demo_config(0, colours=True)


def twin_sources(demo_env=None, allow_random_trunk: bool = False, progress: bool = True) -> tuple[Path, Path]:
    """(the twin's demos, its trunk), made when missing; ``allow_random_trunk`` skips pretraining (tests)."""
    from paper_repro.agents.high_level import pretrain

    # The twin's demos, resumed (never re-recorded here: they are the twin's too); randomised_hl's recorder
    # is used as it is, since making it public would change a file of table-colours' import closure.
    demos = randomised_hl._record(demo_config(), paths.demos_dir() / f"expert_demos_{SCENES}", False, demo_env,
                                  progress)
    trunk = pretrain.randomised_output_path(SCENES)
    if not allow_random_trunk and not trunk.exists():
        pretrain.train(pretrain.config_for_scenes(SCENES), output=trunk, progress=progress)
    return demos, trunk
