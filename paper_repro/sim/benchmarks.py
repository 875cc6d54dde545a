"""Simulator speed figures for ``make bench`` (single process, this machine)."""

from __future__ import annotations

import time

import numpy as np

from paper_repro import config, scenario
from paper_repro.benchmarks import Row


def _rate(function, count: int, warmup: int = 3) -> float:
    for _ in range(warmup):
        function()
    start = time.perf_counter()
    for _ in range(count):
        function()
    return count / (time.perf_counter() - start)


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
    return [Row("LL env steps/s (10 Hz step, 5 substeps)", _rate(step, n), "steps/s", 1500)]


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
    return [Row("HL env steps/s (camera+sonar+5 PD LL steps)", _rate(step, n), "steps/s", 50)]


def sensor_rates() -> list[Row]:
    """Sonar frames/s alone and camera frames/s with fog, in the training scenario."""
    from paper_repro.sim.task import make_environment

    env = make_environment(scenario.TRAINING, seed=0)
    env.reset()
    task, physics = env.task, env.physics
    n_sonar = config.by_scale(smoke=50, paper=2000)
    n_camera = config.by_scale(smoke=20, paper=500)
    sonar = _rate(lambda: task.auv.sonar_frame(physics), n_sonar)
    camera = _rate(lambda: task.read_camera(physics), n_camera)
    noisy_env = make_environment(scenario.TRAINING, config.SimConfig(noise=config.NoiseConfig.preset("paper")), seed=0)
    noisy_env.reset()
    noisy = _rate(lambda: noisy_env.task.read_sonar(noisy_env.physics, noisy_env.random_state), n_sonar)
    rays = task.auv.sonar.n_rays
    model = task.config.sonar.model
    return [
        Row(f"sonar frames/s ({rays} rays, 100x100, {model} model)", sonar, "frames/s", 1000),
        Row(f"sonar frames/s with the paper's noise ({model} model)", noisy, "frames/s", 1000),
        Row(f"camera frames/s (84x84 RGB+depth, fog {task.fog_density})", camera, "frames/s"),
    ]
