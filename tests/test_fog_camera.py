"""Fog (Beer-Lambert with backscatter) and the rendered camera."""

import numpy as np
import pytest

import paper_repro  # noqa: F401
from paper_repro import scenario
from paper_repro.config import CameraConfig, SimConfig
from paper_repro.sim import fog
from paper_repro.sim.task import make_environment

FOG_RGB = (0.1, 0.3, 0.4)


def test_fog_follows_beer_lambert_with_backscatter():
    rgb = np.full((1, 5, 3), 200, np.uint8)
    distance = np.array([[0.0, 1.0, 5.0, 20.0, np.inf]])
    out = fog.apply_fog(rgb, distance, 0.1, FOG_RGB).astype(float)
    t = np.exp(-0.1 * distance)[0]
    expected = 200 * t[:, None] + 255 * np.asarray(FOG_RGB) * (1 - t[:, None])
    assert np.allclose(out[0], expected, atol=0.6)
    # Monotone toward the fog colour as distance grows; infinitely far = the fog colour.
    gap = np.abs(out[0] - 255 * np.asarray(FOG_RGB)).sum(axis=1)
    assert np.all(np.diff(gap) < 0)
    assert np.allclose(out[0, -1], 255 * np.asarray(FOG_RGB), atol=0.6)


def test_zero_density_is_the_clear_image():
    rgb = np.random.default_rng(0).integers(0, 255, (8, 8, 3), dtype=np.uint8)
    assert np.array_equal(fog.apply_fog(rgb, np.full((8, 8), 7.0), 0.0, FOG_RGB), rgb)


def test_denser_fog_hides_more():
    rgb = np.zeros((1, 1, 3), np.uint8)
    light, dense = (fog.apply_fog(rgb, np.array([[10.0]]), d, FOG_RGB) for d in (0.03, 0.1))
    assert dense.sum() > light.sum()


def test_ray_length_factor_is_one_on_axis_and_grows_outward():
    factor = fog.ray_length_factor(84, 84, 70.0)
    assert factor.min() == pytest.approx(1.0, abs=1e-3)
    corner = np.sqrt(1 + 2 * np.tan(np.deg2rad(35)) ** 2)  # the corner ray, both axes at the edge
    assert factor.max() == pytest.approx(corner, rel=0.03)


@pytest.fixture(scope="module")
def world():
    env = make_environment(scenario.TRAINING, SimConfig(camera=CameraConfig(fog_density=0.1)), seed=0)
    env.reset()
    return env


def test_rendered_camera_with_fog(world):
    task, physics = world.task, world.physics
    clear, distance = task.clear_image(physics)
    assert clear.shape == (84, 84, 3) and clear.dtype == np.uint8
    foggy = task.read_camera(physics)
    fog_colour = 255 * np.asarray(task.config.camera.fog_rgb)
    # Pixels that hit nothing (open water) show the fog colour; the cone (about 8 m ahead,
    # image centre) is blended by exp(-0.1 d) with its true distance from the depth buffer.
    sky = ~np.isfinite(distance)
    assert sky.any() and np.allclose(foggy[sky], fog_colour, atol=1.0)
    cy, cx = 45, 42
    d = distance[cy, cx]
    assert 6.0 < d < 9.5
    t = np.exp(-0.1 * d)
    assert np.allclose(foggy[cy, cx], clear[cy, cx] * t + fog_colour * (1 - t), atol=1.0)
    task.fog_density = 0.0
    assert np.array_equal(task.read_camera(physics), clear)
    task.fog_density = 0.1
