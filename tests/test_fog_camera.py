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


def _expected_fog(clear, distance, density, camera):
    """The fog formula per channel, written out: J exp(-beta_c d) + B (1 - exp(-beta_c d))."""
    t = np.exp(-density * np.asarray(camera.fog_channel_weights) * distance)
    return clear * t + 255 * np.asarray(camera.fog_rgb) * (1 - t)


def test_rendered_camera_with_fog(world):
    task, physics = world.task, world.physics
    camera = task.config.camera
    clear, distance = task.clear_image(physics)
    assert clear.shape == (84, 84, 3) and clear.dtype == np.uint8
    foggy = task.read_camera(physics)
    # Pixels that hit nothing are open water, the water colour with fog and without; the cone (about
    # 8 m ahead, image centre) is blended per channel with its true distance from the depth buffer.
    sky = ~np.isfinite(distance)
    assert sky.any()
    water = 255 * np.asarray(camera.fog_rgb)
    assert np.allclose(foggy[sky], water, atol=1.0) and np.allclose(clear[sky], water, atol=1.5)
    cy, cx = 45, 42
    d = distance[cy, cx]
    assert 6.0 < d < 9.5
    assert np.allclose(foggy[cy, cx], _expected_fog(clear[cy, cx].astype(float), d, 0.1, camera), atol=1.0)
    task.fog_density = 0.0
    assert np.array_equal(task.read_camera(physics), clear)
    task.fog_density = 0.1


def test_camera_has_holooceans_90_degree_horizontal_field_of_view(world):
    camera = world.task.config.camera
    assert camera.horizontal_fov_deg == pytest.approx(90.0)
    model = world.physics.model
    assert model.cam_fovy[model.camera("auv/front_camera").id] == pytest.approx(camera.fovy_deg)


def test_fog_has_no_jump_from_clear_water():
    """From clear water to the training fog the image moves smoothly: open water (no hit) keeps the water
    colour, objects fade a little per step of density."""
    camera = CameraConfig()
    rgb = np.random.default_rng(1).integers(0, 255, (16, 16, 3), dtype=np.uint8)
    rgb[:, :8] = np.rint(255 * np.asarray(camera.fog_rgb)).astype(np.uint8)  # open water, as rendered
    distance = np.where(np.arange(16)[None, :] < 8, np.inf, 6.0) * np.ones((16, 1))
    previous = rgb.astype(int)
    for density in np.linspace(0.001, 0.03, 30):
        image = fog.apply_camera_fog(rgb, distance, density, camera).astype(int)
        assert np.abs(image - previous).max() <= 8  # about 2 % of the range per 0.001 of density
        previous = image


def test_red_fades_fastest_and_contrast_falls_with_distance():
    """A white target against the water: its contrast per channel is exp(-beta_c d), red lowest."""
    camera = CameraConfig()
    white = np.full((1, 6, 3), 255, np.uint8)
    distances = np.array([[1.0, 2.0, 5.0, 10.0, 20.0, 40.0]])
    water = 255 * np.asarray(camera.fog_rgb)
    image = fog.apply_camera_fog(white, distances, 0.1, camera).astype(float)[0]
    contrast = (image - water) / (255 - water)
    expected = np.exp(-0.1 * np.outer(distances[0], camera.fog_channel_weights))
    assert np.allclose(contrast, expected, atol=0.01)
    assert np.all(np.diff(contrast, axis=0) < 0)  # falls with distance in every channel
    assert np.all(contrast[1:, 0] < contrast[1:, 1]) and np.all(contrast[1:, 1] < contrast[1:, 2])  # R < G < B
