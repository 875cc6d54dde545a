"""Environment speed figures for ``make bench``: LL and HL Gymnasium steps per second."""

from __future__ import annotations

import numpy as np

from paper_repro import config
from paper_repro.benchmarks import Row, rate


def low_level_env_rate() -> list[Row]:
    """LL env steps/s with random thrust (Gymnasium step incl. 5 physics substeps, hydrodynamics)."""
    from paper_repro.envs.low_level import LowLevelEnv

    env = LowLevelEnv()
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (256, 4)).astype(np.float32)
    counter = iter(range(10**9))

    def step():
        i = next(counter)
        _, _, _, truncated, _ = env.step(actions[i % 256])
        if truncated:
            env.reset()

    n = config.by_scale(smoke=200, paper=5000)
    return [Row("LL env steps/s (10 Hz step, 5 substeps)", rate(step, n), "steps/s", 1500)]


def high_level_env_rate() -> list[Row]:
    """HL env steps/s: camera + fog, sonar, 5 LL steps under the PD controller."""
    from paper_repro.envs.high_level import HighLevelEnv

    env = HighLevelEnv(controller="pd")
    env.reset(seed=0, options={"goal_area": "behind_cone"})
    action = np.array([1.0, 0.0, 0.0, 0.0], np.float32)

    def step():
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset(options={"goal_area": "behind_cone"})

    n = config.by_scale(smoke=20, paper=400)
    return [Row("HL env steps/s (camera+sonar+5 PD LL steps)", rate(step, n), "steps/s", 50)]
