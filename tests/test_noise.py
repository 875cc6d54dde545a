"""Sensor noise: the paper's preset, sample statistics within 10 %, sonar noise model."""

import numpy as np
import pytest

import paper_repro  # noqa: F401
from paper_repro import scenario
from paper_repro.config import ConfigError, NoiseConfig, SimConfig
from paper_repro.sim.noise import GaussianNoise, SonarNoise, gaussian_corruptor
from paper_repro.sim.task import make_environment


def test_paper_preset_matches_the_paper_table():
    paper = NoiseConfig.preset("paper")
    assert (paper.position, paper.rotation) == (0.1, 1e-4)
    assert (paper.linear_acceleration, paper.angular_velocity, paper.velocity) == (0.012, 1e-4, 0.05)
    assert (paper.sonar_add, paper.sonar_mult, paper.sonar_range) == (0.05, 0.1, 0.025)
    assert NoiseConfig.preset("paper", velocity=0.2).velocity == 0.2
    assert not NoiseConfig.preset("paper_no_sonar").has_sonar_noise
    with pytest.raises(ConfigError, match="allowed: none, paper"):
        NoiseConfig.preset("loud")
    with pytest.raises(ConfigError, match="NoiseConfig.velocity = -1"):
        NoiseConfig(velocity=-1)


def test_no_noise_means_no_corruptor():
    assert gaussian_corruptor(0.0) is None
    assert gaussian_corruptor([0.0, 0.0]) is None


def test_gaussian_noise_statistics():
    noise = GaussianNoise([0.1, 0.1, 0.1, 1e-4, 1e-4, 1e-4])
    rng = np.random.RandomState(0)
    samples = np.array([noise(np.zeros(6), rng) for _ in range(4000)])
    assert np.allclose(samples.std(axis=0), noise.sigma, rtol=0.1)
    assert np.allclose(samples.mean(axis=0), 0.0, atol=3 * noise.sigma / np.sqrt(4000) + 1e-12)


def test_env_observations_carry_the_preset_noise():
    """Through the composer observables: observed minus true pose and velocity."""
    env = make_environment(scenario.OPEN_WATER, SimConfig(noise=NoiseConfig.preset("paper")), seed=1)
    env.reset()
    pose_err, vel_err, acc = [], [], []
    for _ in range(600):
        obs = env.step(np.zeros(4)).observation
        pose_err.append(obs["auv/pose"] - env.task.auv.world_pose(env.physics))
        vel_err.append(obs["auv/body_velocity"] - env.task.auv.body_velocity(env.physics)[:3])
        acc.append(obs["auv/linear_acceleration"])  # true value is ~0 at rest
    assert np.allclose(np.std(pose_err, axis=0)[:3], 0.1, rtol=0.1)
    assert np.allclose(np.std(pose_err, axis=0)[3:], 1e-4, rtol=0.1)
    assert np.allclose(np.std(vel_err, axis=0), 0.05, rtol=0.1)
    assert np.allclose(np.std(acc, axis=0), 0.012, rtol=0.1)


def test_sonar_multiplicative_and_additive_statistics():
    rng = np.random.RandomState(0)
    image = np.full((100, 100), 0.5, np.float32)
    mult = SonarNoise(0.0, 0.1, 0.0, 0.1)(image, rng)
    assert np.std(mult / 0.5 - 1.0) == pytest.approx(0.1, rel=0.1)
    add = SonarNoise(0.05, 0.0, 0.0, 0.1)(np.zeros((100, 100), np.float32), rng)
    rayleigh_scale = np.sqrt(np.mean(add.astype(np.float64) ** 2) / 2.0)
    assert rayleigh_scale == pytest.approx(0.05, rel=0.1)
    assert add.min() >= 0.0  # Rayleigh speckle is never negative


def test_sonar_range_noise_pushes_returns_farther():
    rng = np.random.RandomState(0)
    resolution = 0.0025  # fine bins, so the exponential shift (mean 0.025 m) is resolved
    image = np.zeros((400, 200), np.float32)
    image[100, :] = 0.8
    shifts = []
    for _ in range(20):
        out = SonarNoise(0.0, 0.0, 0.025, resolution)(image, rng)
        rows, _ = np.nonzero(out)
        shifts.append((rows - 100) * resolution)
    shifts = np.concatenate(shifts)
    assert shifts.min() >= 0.0  # always farther
    assert shifts.mean() == pytest.approx(0.025, rel=0.1)
