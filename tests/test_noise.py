"""Sensor noise: the paper's preset, sample statistics within 10 %, sonar noise model."""

import numpy as np
import pytest

import paper_repro  # noqa: F401
from paper_repro import scenario
from paper_repro.config import ConfigError, NoiseConfig, SimConfig, SonarConfig
from paper_repro.sim.noise import GaussianNoise, HoloOceanSonarNoise, SonarNoise, gaussian_corruptor
from paper_repro.sim.sonar import speckle_scale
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


# --------------------------------------------------------------------------- HoloOcean's sonar noise


def test_holoocean_range_shift_is_exponential_farther_and_dims_by_its_pdf():
    sigma = 0.025
    noise = HoloOceanSonarNoise(0.0, 0.0, sigma)
    distance, value = np.full(20_000, 5.0), np.full(20_000, 0.8)
    shifted, dimmed = noise.shift_returns(distance, value, np.random.RandomState(0))
    shift = shifted - distance
    assert shift.min() >= 0.0  # always farther
    assert shift.mean() == pytest.approx(sigma, rel=0.05)  # Exp with mean sigma
    assert np.allclose(dimmed, value * np.exp(-shift / sigma))  # HoloOcean's exponentialScaledPDF
    assert dimmed.mean() / 0.8 == pytest.approx(0.5, rel=0.05)  # E[exp(-X / sigma)] = 1/2


def test_holoocean_bin_noise_multiplies_around_a_half_then_adds_scaled_rayleigh():
    rng = np.random.RandomState(0)
    mean = np.full((200, 100), 0.4)
    has_return = np.zeros_like(mean, dtype=bool)
    has_return[:100] = True
    scale = np.full(mean.shape, 2.0)
    mult = HoloOceanSonarNoise(0.0, 0.1, 0.0).perturb_bins(mean, has_return, scale, rng)
    assert mult[:100].mean() == pytest.approx(0.5 * 0.4, rel=0.01)  # factor 0.5 + N(0, 0.1)
    assert mult[:100].std() == pytest.approx(0.1 * 0.4, rel=0.05)
    assert not mult[100:].any()  # empty bins stay empty without additive noise
    add = HoloOceanSonarNoise(0.05, 0.0, 0.0).perturb_bins(mean, has_return, scale, rng)
    empty = add[100:]
    assert empty.mean() == pytest.approx(2.0 * 0.05 * np.sqrt(np.pi / 2), rel=0.03)  # Rayleigh mean x scale
    assert empty.min() >= 0.0
    assert (add[:100] - 0.5 * 0.4).mean() == pytest.approx(empty.mean(), rel=0.05)  # on top of 0.5 x mean
    clean = HoloOceanSonarNoise(0.0, 0.0, 0.0).perturb_bins(mean, has_return, scale, rng)
    assert np.allclose(clean[:100], 0.2) and not clean[100:].any()  # the 0.5 stays with no noise


def test_holoocean_speckle_scale_grows_with_range_and_peaks_mid_azimuth():
    config = SonarConfig()
    scale = speckle_scale(config)
    res = config.range_resolution
    assert np.all(scale[0] == 0.0)  # i = 0: (0 * res / Rmax)^2
    j_mid = config.n_azimuth_bins // 2  # az = 0 deg at HoloOcean's j = Az / 2 / AzRes
    assert scale[-1, j_mid] == pytest.approx(((config.n_range_bins - 1) * res / config.max_range) ** 2 * 1.5)
    assert scale[-1, 0] == pytest.approx(((config.n_range_bins - 1) * res / config.max_range) ** 2, rel=1e-6)
    assert np.all(np.diff(scale[:, 0]) > 0)
    assert np.all(speckle_scale(SonarConfig(scale_noise=False)) == 1.0)


def test_noisy_holoocean_frames_are_seeded_and_keep_target_above_speckle():
    sim = SimConfig(noise=NoiseConfig.preset("paper"))
    frames = []
    for _ in range(2):
        env = make_environment(scenario.TRAINING, sim, seed=3)
        env.reset()
        frames.append(env.task.read_sonar(env.physics, env.random_state))
    assert np.array_equal(frames[0], frames[1])
    clean = env.task.auv.sonar_frame(env.physics)
    noisy = env.task.read_sonar(env.physics, env.random_state)
    assert not np.array_equal(noisy, frames[0])  # fresh noise each frame
    target = clean > 0.5 * clean.max()
    # The paper's range sigma (0.025 m) is a quarter of a bin: returns mostly stay in their bin, dimmed
    # by exp(-X / sigma) (mean 1/2), times a mean factor 1 (the clean image holds the 0.5 already),
    # plus the speckle's mean there.
    speckle = speckle_scale(sim.sonar)[target].mean() * 0.05 * np.sqrt(np.pi / 2)
    assert noisy[target].mean() == pytest.approx(0.5 * clean[target].mean() + speckle, rel=0.15)
    assert noisy.min() >= 0.0
