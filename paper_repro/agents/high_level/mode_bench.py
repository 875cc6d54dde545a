"""Both HL training modes back to back on one short run, so their paces compare on the same
machine at the same moment: env steps/s and updates/s of the sequential trainer and of the
actor/learner split (issue 15).

Each mode trains a fresh run (``bench_modes_<mode>``, the scale's runs folder, never shipped)
with the paper's agent (cpu preset) and env but a short budget, and two evaluations, one
halfway and one at the end. Rates are taken between the two progress rows, so start-up
(spawning the actor, compiling) is left out and one evaluation is inside, as in training.
"""

from __future__ import annotations

from typing import Any

from paper_repro.config import HL_TRAIN_MODES, HighLevelEnvConfig, HLTrainConfig, RLPDConfig


def bench_config(mode: str, env_steps: int, learning_starts: int) -> HLTrainConfig:
    """A short run of the paper's agent and env in ``mode``: evaluations halfway and at the end."""
    return HLTrainConfig.for_scale(agent=RLPDConfig.preset("cpu"), env=HighLevelEnvConfig(), mode=mode,
                                   total_env_steps=env_steps, learning_starts=learning_starts,
                                   buffer_capacity=max(env_steps, learning_starts), eval_every=env_steps // 2,
                                   checkpoint_every=env_steps, eval_episodes_per_area=1,
                                   run_name=f"bench_modes_{mode}")


def compare(env_steps: int = 400, learning_starts: int = 50, modes: tuple[str, ...] = HL_TRAIN_MODES,
            demo_path: Any = None) -> list[dict[str, Any]]:
    """One row per mode: steady env steps/s and updates/s, the whole run's, and the load average."""
    from paper_repro.agents.high_level import train

    if env_steps < 2 * learning_starts:
        raise ValueError(f"env_steps = {env_steps} must be at least 2 * learning_starts = {2 * learning_starts}")
    results = []
    for mode in modes:
        config = bench_config(mode, env_steps, learning_starts)
        summary = train.train(config, demo_path=demo_path, fresh=True, progress=False, ship=False)
        first, last = train.read_progress(f"{summary['run']}/progress.csv")[-2:]
        seconds = last["wall_clock_s"] - first["wall_clock_s"]
        results.append({
            "mode": mode, "env_steps": summary["env_steps"], "updates": summary["updates"],
            "wall_clock_s": summary["wall_clock_s"],
            "steady_env_steps_per_s": (last["env_steps"] - first["env_steps"]) / seconds,
            "steady_updates_per_s": (last["updates"] - first["updates"]) / seconds,
            "run_env_steps_per_s": summary["env_steps"] / summary["wall_clock_s"],
            "run_updates_per_s": summary["updates"] / summary["wall_clock_s"],
            "loadavg": open("/proc/loadavg").read().split()[:3],
        })
    return results
