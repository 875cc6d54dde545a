"""``train-hl-smooth``: the paper's HL pipeline with CAPS' smoothness term, shipped beside the paper's policy.

Issue 13 found that the shipped HL's heading subgoal flips sign from one HL step to the next, and
that the learned paths weave about the expert's route (``agents/high_level/rlpd.py`` says why).
This trains the same HL (the same demos, trunk, seed and budget as ``train-hl``) with the
smoothness term in the actor's loss, and ships the result beside the paper's policy, which the
paper's tables keep using; ``table-smoothness`` sets the two side by side:

  data/runs/hl_rlpd_smooth<W>/            the run (resumable like train-hl's; W: the weight), from the
                                          paper's demos (``make demos``)
  data/checkpoints/hl_rlpd_smooth/        the shipped policy (ship-hl's atomic swap); ``--seed K``
                                          trains the same with RLPD seed K (same demos), into
                                          ``..._seed<K>/``, a row of its own in table-smoothness
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from paper_repro import paths
from paper_repro.config import HLTrainConfig
from paper_repro.experiments.randomised_hl import MAX_SEEDS, seed_suffix

SMOOTHNESS = 1.0  # the weight of the shipped variant (of the two tried, 0.3 and 1, the steadier)
SHIPPED_NAME = "hl_rlpd_smooth"


def shipped_dir(seed: int = 0) -> Path:
    """Where the smoothness variant of RLPD seed ``seed`` is shipped (for reading: ``paths.shipped``)."""
    return paths.shipped(f"checkpoints/{shipped_name(seed)}")


def shipped_name(seed: int = 0) -> str:
    return SHIPPED_NAME + seed_suffix(seed)


def other_seeds() -> dict[int, Path]:
    """The variant's policies of RLPD seeds K >= 1 (``--seed K``) shipped beside seed 0: {K: folder}."""
    found = {k: shipped_dir(k) for k in range(1, MAX_SEEDS + 1)}
    return {k: folder for k, folder in found.items() if (folder / "policy.npz").exists()}


def config(weight: float = SMOOTHNESS, seed: int = 0) -> HLTrainConfig:
    """``train-hl``'s config with the smoothness term at ``weight`` (and RLPD seed ``seed``: train-hl's
    is 0), in a run of its own."""
    base = HLTrainConfig.for_scale()
    run_name = f"{base.run_name}_smooth{weight:g}{seed_suffix(seed)}"
    return dataclasses.replace(base, agent=dataclasses.replace(base.agent, smoothness=weight), seed=seed,
                               run_name=run_name)


def run(fresh: bool = False, seed: int = 0) -> dict[str, Any]:
    """HL training with the term on the paper's demos (``make demos``), then shipping; the summary."""
    from paper_repro.agents.high_level import ship as ship_lib
    from paper_repro.agents.high_level.train import train

    chosen = config(seed=seed)
    summary = train(chosen, fresh=fresh, ship=False)
    target = paths.checkpoints_dir() / shipped_name(seed)
    ship_lib.ship(paths.run_dir(chosen.run_name), target=target)
    print(f"train-hl-smooth: smoothness {chosen.agent.smoothness:g}, seed {seed}, {summary['env_steps']} env steps, "
          f"{summary['wall_clock_s'] / 60:.1f} min; shipped to {target}")
    return summary
