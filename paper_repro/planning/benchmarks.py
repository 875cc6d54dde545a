"""Baseline speed figures for ``make bench``: RRT* planning time and the follower's run rate."""

from __future__ import annotations

import time

import numpy as np

from paper_repro import config, scenario
from paper_repro.benchmarks import Row
from paper_repro.config import FollowerConfig, RRTStarConfig


def rrt_star_plan_time() -> list[Row]:
    """Seconds per 5000-iteration OMPL RRT* plan, start -> each trajectory goal (mean over plans).

    The iteration count is the paper's, at both scales; smoke scale plans fewer times.
    """
    from paper_repro.planning import rrt_star
    from paper_repro.planning.map2d import ObstacleMap

    obstacle_map = ObstacleMap.from_scenario(scenario.TRAINING)
    rrt = RRTStarConfig(iterations=5000)
    seeds = range(1, config.by_scale(smoke=2, paper=4))
    times = []
    for goal in scenario.TRAJECTORY_GOALS.values():
        for seed in seeds:
            times.append(rrt_star.plan(obstacle_map, scenario.TRAINING.start_position, goal, rrt, seed).planning_time)
    return [Row(f"RRT* plan, 5000 iterations (mean of {len(times)})", float(np.mean(times)), "s/plan")]


def follower_rate() -> list[Row]:
    """Simulated seconds per wall-clock second of the PD waypoint follower on a straight 8 m path."""
    from paper_repro.planning.follower import WaypointFollower

    path = np.array([[0.0, 0.0], [8.0, -2.7]])
    with WaypointFollower(scenario.TRAINING, FollowerConfig()) as follower:
        follower.run(path, seed=0)  # warm-up
        began = time.perf_counter()
        simulated = 0.0
        for seed in range(config.by_scale(smoke=1, paper=5)):
            simulated += follower.run(path, seed=seed).duration
        elapsed = time.perf_counter() - began
    return [Row("PD waypoint follower (10 Hz, real-time factor)", simulated / elapsed, "x real time")]


def layout_figures() -> list[Row]:
    """Randomised layouts (issue 16): draw time, how many raw draws pass the rules and RRT*, and the
    HL env's reset with and without a layout change (the world rebuilt)."""
    from paper_repro.config import HighLevelEnvConfig
    from paper_repro.envs.high_level import HighLevelEnv
    from paper_repro.planning import layouts

    n = config.by_scale(smoke=10, paper=100)
    began = time.perf_counter()
    for seed in range(n):
        scenario.random_layout(seed)
    draw_s = (time.perf_counter() - began) / n
    raw = [scenario.draw_layout(np.random.default_rng(np.random.SeedSequence([seed, 0, 0])), seed, False)
           for seed in range(5 * n)]
    valid = [layout for layout in raw if layout is not None]
    began = time.perf_counter()
    solved = 0
    for layout in valid[:n]:
        try:
            layouts.rrt_lengths(layout)
            solved += 1
        except layouts.PlanningError:
            pass
    check_s = (time.perf_counter() - began) / max(1, len(valid[:n]))
    env = HighLevelEnv(config=HighLevelEnvConfig(scenario="randomised"), controller="pd")
    try:
        env.reset(seed=0, options={"layout_seed": 0})
        began = time.perf_counter()
        for seed in range(1, n + 1):
            env.reset(seed=seed, options={"layout_seed": seed})
        change_s = (time.perf_counter() - began) / n
        began = time.perf_counter()
        for seed in range(n):
            env.reset(seed=seed, options={"layout_seed": n})
        same_s = (time.perf_counter() - began) / n
    finally:
        env.close()
    return [Row("layout draw (random_layout)", 1000 * draw_s, "ms"),
            Row("raw draws passing the layout rules", 100 * len(valid) / len(raw), "%"),
            Row("rule-passing layouts RRT* solves", 100 * solved / max(1, len(valid[:n])), "%", 100),
            Row("RRT* check per layout (2 goal areas)", check_s, "s"),
            Row("HL reset with a layout change (world rebuilt)", 1000 * change_s, "ms"),
            Row("HL reset in the same layout", 1000 * same_s, "ms")]
