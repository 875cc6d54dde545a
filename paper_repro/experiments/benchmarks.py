"""Scaling curves of the evaluations for ``make bench``: env steps/s against worker processes, and
an evaluation's wall-clock time against its episodes per area.

They live here because they run episodes through ``experiments.parallel``, the pool every
evaluation of ``make reproduce`` uses, so the curves measure what ``--workers`` buys.
"""

from __future__ import annotations

import time

import numpy as np

from paper_repro import config
from paper_repro.benchmarks import Curve, Row
from paper_repro.experiments import parallel


class EnvStepper:
    """One worker's HL env under the PD controller (camera, fog, sonar, 5 LL steps per step)."""

    def __init__(self):
        from paper_repro.envs.high_level import HighLevelEnv

        self.env = HighLevelEnv(controller="pd")

    def close(self) -> None:
        self.env.close()


def step_episode(worker: EnvStepper, spec: dict) -> int:
    """``spec["steps"]`` HL env steps towards one goal area from a seeded reset; the steps taken."""
    env = worker.env
    env.reset(seed=spec["seed"], options={"goal_area": "behind_cone"})
    action = np.array([1.0, 0.0, 0.0, 0.0], np.float32)
    for _ in range(spec["steps"]):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset(options={"goal_area": "behind_cone"})
    return spec["steps"]


def worker_counts(cores: int) -> tuple[int, ...]:
    """1, 2, one per core and twice as many as cores (what oversubscribing gives)."""
    return tuple(sorted({1, 2, cores, 2 * cores}))


def env_workers_curve() -> list[Curve]:
    """Aggregate HL env steps/s against worker processes, the same work per worker."""
    cores = parallel.default_workers()
    counts = config.by_scale(smoke=(1,), paper=worker_counts(cores))
    steps = config.by_scale(smoke=5, paper=60)
    episodes_per_worker = 2
    rates = []
    for workers in counts:
        specs = [{"seed": i, "steps": steps} for i in range(workers * episodes_per_worker)]
        run = lambda: parallel.run_episodes(step_episode, specs, EnvStepper, workers=workers,  # noqa: E731
                                            desc=f"env steps, {workers} workers", progress=False)
        run()  # starts the pool and builds each worker's env: paid once per evaluation, not per step
        start = time.perf_counter()
        total = sum(run())
        rates.append(total / (time.perf_counter() - start))
    return [Curve("env_workers", "HL env steps/s against worker processes", "worker processes", "env steps/s (all workers)",
                  (("HL env, PD controller", counts, tuple(rates)),),
                  f"Measured through experiments.parallel (spawned workers, kept), {episodes_per_worker} x {steps} "
                  f"steps per worker; pool start and env build not timed. This machine: {cores} cores.")]


def reproduce_curve() -> list[Row | Curve]:
    """``table-tests``' evaluation (the shipped HL policy, every area) timed at a few episode counts,
    and a straight line through them extrapolated to the paper's 20 episodes per area."""
    from paper_repro.experiments import success_tables

    areas = config.by_scale(smoke=success_tables.SEEN[:1], paper=success_tables.SEEN + success_tables.UNSEEN)
    counts = config.by_scale(smoke=(1, 2), paper=(1, 2, 3))
    workers = config.by_scale(smoke=1, paper=parallel.default_workers())
    paper_count = 20
    success_tables.evaluate_episodes({areas[0]: 1}, workers=workers)  # pool and worker setup, not timed
    seconds = []
    for count in counts:
        start = time.perf_counter()
        success_tables.evaluate_episodes({area: count for area in areas}, workers=workers)
        seconds.append(time.perf_counter() - start)
    slope, intercept = np.polyfit(np.asarray(counts, float), np.asarray(seconds, float), 1)
    line_x = tuple(range(1, paper_count + 1))
    line_y = tuple(float(intercept + slope * n) for n in line_x)
    extrapolated = line_y[-1]
    note = (f"Measured at {', '.join(map(str, counts))} episodes per area ({len(areas)} areas, {workers} workers); "
            f"the line t = {intercept:.1f} s + {slope:.1f} s x episodes is a fit, its value at {paper_count} "
            f"(the paper's count) extrapolated, not measured. Pool start and worker setup not timed.")
    return [Curve("reproduce_episodes", "table-tests evaluation time against episodes per area",
                  "episodes per area", "wall-clock s",
                  (("measured", counts, tuple(seconds)), ("line fit (extrapolated)", line_x, line_y)), note),
            Row(f"table-tests evaluation at {paper_count} episodes/area ({len(areas)} areas, {workers} workers), "
                f"extrapolated", extrapolated, "s")]
