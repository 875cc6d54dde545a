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
