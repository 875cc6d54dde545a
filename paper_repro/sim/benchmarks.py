"""Simulator speed figures for ``make bench`` (single process, this machine).

The envs' step rates are in ``paper_repro.envs.benchmarks``: the simulator does not import the envs.
"""

from __future__ import annotations

import dataclasses

from paper_repro import config, scenario
from paper_repro.benchmarks import Curve, Row, rate


def sensor_rates() -> list[Row]:
    """Sonar frames/s alone and camera frames/s with fog, in the training scenario."""
    from paper_repro.sim.task import make_environment

    env = make_environment(scenario.TRAINING, seed=0)
    env.reset()
    task, physics = env.task, env.physics
    n_sonar = config.by_scale(smoke=50, paper=2000)
    n_camera = config.by_scale(smoke=20, paper=500)
    sonar = rate(lambda: task.auv.sonar_frame(physics), n_sonar)
    camera = rate(lambda: task.read_camera(physics), n_camera)
    noisy_env = make_environment(scenario.TRAINING, config.SimConfig(noise=config.NoiseConfig.preset("paper")), seed=0)
    noisy_env.reset()
    noisy = rate(lambda: noisy_env.task.read_sonar(noisy_env.physics, noisy_env.random_state), n_sonar)
    rays = task.auv.sonar.n_rays
    model = task.config.sonar.model
    return [
        Row(f"sonar frames/s ({rays} rays, 100x100, {model} model)", sonar, "frames/s", 1000),
        Row(f"sonar frames/s with the paper's noise ({model} model)", noisy, "frames/s", 1000),
        Row(f"camera frames/s (84x84 RGB+depth, fog {task.fog_density})", camera, "frames/s"),
    ]


def sonar_rays_curve() -> list[Curve]:
    """Sonar frames/s against the rays cast per frame (the fan's elevation rays varied, 100 x 100 image)."""
    from paper_repro.sim.task import make_environment

    elevation_rays = config.by_scale(smoke=(2, 8), paper=(2, 4, 8, 16, 32))
    frames = config.by_scale(smoke=10, paper=300)
    rays, rates = [], []
    for count in elevation_rays:
        sim = config.SimConfig(sonar=dataclasses.replace(config.SonarConfig(), elevation_rays=count))
        env = make_environment(scenario.TRAINING, sim, seed=0)
        env.reset()
        rays.append(env.task.auv.sonar.n_rays)
        rates.append(rate(lambda: env.task.auv.sonar_frame(env.physics), frames))
        env.close()
    default = config.SonarConfig().elevation_rays
    return [Curve("sonar_rays", "Sonar frames/s against rays per frame", "rays per frame (100 azimuth x elevation)",
                  "frames/s", (("sonar frame (ray casts + binning)", tuple(rays), tuple(rates)),),
                  f"Measured, one process, {frames} frames per point, training scenario at reset; "
                  f"the kit's sonar casts {100 * default} rays ({default} elevation rays).")]
