"""Imaging-sonar geometry and intensity, for both models: range and azimuth of returns, occlusion,
max range, incidence, seafloor band; HoloOcean's clean values and column order."""

import mujoco
import numpy as np
import pytest

import paper_repro  # noqa: F401
from paper_repro import scenario
from paper_repro.config import SonarConfig
from paper_repro.sim.noise import HoloOceanSonarNoise
from paper_repro.sim.sonar import ImagingSonar
from paper_repro.sim.task import make_environment

WALL_X = 5.0
WALL_HALF_WIDTH = 1.0


def _world(extra="", wall_yaw_deg=0.0, with_wall=True):
    wall = (f'<geom name="wall" type="box" size="0.05 {WALL_HALF_WIDTH} 3" pos="{WALL_X + 0.05} 0 0" '
            f'euler="0 0 {wall_yaw_deg}"/>')
    xml = f"""
    <mujoco>
      <compiler angle="degree"/>
      <worldbody>
        <body name="vehicle"><geom type="sphere" size="0.2"/></body>
        {wall if with_wall else ""}
        {extra}
      </worldbody>
    </mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def _image(model, data, config, reflectivity=1.0, noise=None, random_state=None):
    sonar = ImagingSonar(config)
    vehicle = model.body("vehicle").id
    reflectivity = np.full(model.ngeom, reflectivity)
    return sonar, sonar.render(model, data, np.zeros(3), np.eye(3), vehicle, reflectivity, noise, random_state)


CONFIG = SonarConfig(tilt_deg=0.0, elevation_deg=10.0)  # HoloOcean's model, the default
MODELS = {"holoocean": CONFIG, "kit": SonarConfig.for_model("kit", tilt_deg=0.0, elevation_deg=10.0)}


def _clean_value(config, reflectivity, cos_incidence, distance):
    """The noise-free intensity of a bin that one surface fills, by each model's formula."""
    if config.model == "holoocean":
        return 0.5 * reflectivity * cos_incidence  # 0.5 x mean(R^2 cos), no range attenuation
    return reflectivity * cos_incidence * np.exp(-config.attenuation_per_m * distance)


@pytest.mark.parametrize("model", MODELS)
def test_wall_appears_at_its_range_and_azimuth_span(model):
    config = MODELS[model]
    model_, data = _world()
    sonar, image = _image(model_, data, config)
    rows, cols = np.nonzero(image)
    assert rows.size > 0
    # Centre column: the wall is hit head-on at WALL_X.
    centre = sonar.azimuth_bin_of(0.0)
    strongest_row = int(np.argmax(image[:, centre]))
    assert sonar.bin_center_range(strongest_row) == pytest.approx(WALL_X, abs=config.range_resolution)
    # Facing the sonar: cos(incidence) ~ 1.
    assert image[strongest_row, centre] == pytest.approx(_clean_value(config, 1.0, 1.0, WALL_X), rel=0.03)
    # Azimuth span: atan(half width / distance) either side of centre, to within one bin
    # (one ray per bin, at the bin's centre).
    half_span = np.arctan(WALL_HALF_WIDTH / WALL_X)
    edges = sorted([sonar.azimuth_bin_of(+half_span - 1e-3), sonar.azimuth_bin_of(-half_span + 1e-3)])
    assert abs(cols.min() - edges[0]) <= 1 and abs(cols.max() - edges[1]) <= 1
    assert cols.max() - cols.min() + 1 == pytest.approx(
        2 * np.degrees(half_span) / (config.azimuth_deg / config.n_azimuth_bins), abs=1.5)
    # The wall's edges are farther than its centre (the "smile" of a flat wall).
    edge_row = int(np.argmax(image[:, cols.min()]))
    assert sonar.bin_center_range(edge_row) > sonar.bin_center_range(strongest_row)


@pytest.mark.parametrize("yaw_deg", [0.0, 30.0, 50.0])
def test_holoocean_clean_value_is_half_the_reflection_times_cosine(yaw_deg):
    """A wall of HoloOcean's default material (R^2 = 0.94) at 5 m, turned by yaw: 0.5 x 0.94 x cos(yaw)."""
    sonar, image = _image(*_world(wall_yaw_deg=yaw_deg), CONFIG, reflectivity=0.94)
    centre = sonar.azimuth_bin_of(0.0)
    assert image[:, centre].max() == pytest.approx(0.5 * 0.94 * np.cos(np.deg2rad(yaw_deg)), rel=0.03)


def test_holoocean_columns_run_from_starboard_to_port():
    """HoloOcean's column 0 is -Az/2, azimuth = atan2(-y_right, x): starboard first; the kit's model
    keeps the camera's left-to-right order."""
    port_box = '<geom name="port" type="box" size="0.3 0.3 0.3" pos="4 3 0"/>'
    for model, config in MODELS.items():
        sonar, image = _image(*_world(port_box, with_wall=False), config)
        cols = np.nonzero(image.any(axis=0))[0]
        expected = sonar.azimuth_bin_of(np.arctan2(3.0, 4.0))
        assert abs(np.median(cols) - expected) <= 2, model
        if model == "holoocean":
            assert cols.min() > config.n_azimuth_bins // 2  # port side: the high columns
        else:
            assert cols.max() < config.n_azimuth_bins // 2


def test_range_noise_keeps_returns_pushed_past_the_end_in_the_last_bin():
    """HoloOcean clamps a return shifted past RangeMax into the last bin instead of dropping it."""
    near_end = SonarConfig(tilt_deg=0.0, elevation_deg=10.0, max_range=WALL_X + 0.2)
    noise = HoloOceanSonarNoise(add_sigma=0.0, mult_sigma=0.0, range_sigma=2.0)
    sonar, clean = _image(*_world(), near_end)
    _, noisy = _image(*_world(), near_end, noise=noise, random_state=np.random.RandomState(0))
    columns = np.nonzero(clean.any(axis=0))[0]
    assert noisy[:, columns].any(axis=0).all()  # every column with a return still has one
    assert np.count_nonzero(noisy[-1, columns]) > 0.5 * len(columns)  # most now in the last bin


@pytest.mark.parametrize("model", MODELS)
def test_nothing_is_returned_behind_an_occluder(model):
    config = MODELS[model]
    hidden = '<geom name="hidden" type="box" size="0.2 0.3 0.3" pos="7.5 0 0"/>'
    model_, data = _world(hidden)
    sonar, image = _image(model_, data, config)
    hidden_rows = slice(int((7.2 - config.min_range) / config.range_resolution), config.n_range_bins)
    assert not np.any(image[hidden_rows])
    # Without the wall in front, the same box is seen.
    _, image = _image(*_world(hidden, with_wall=False), config)
    assert np.any(image[hidden_rows])


def test_nothing_beyond_max_range():
    short = SonarConfig(tilt_deg=0.0, elevation_deg=10.0, max_range=4.0)
    model, data = _world()
    _, image = _image(model, data, short)
    assert not np.any(image)


@pytest.mark.parametrize("model", MODELS)
def test_intensity_falls_with_incidence(model):
    """A wall turned 60 degrees returns about cos(60) of a facing wall's intensity."""
    sonar, facing = _image(*_world(), MODELS[model])
    _, turned = _image(*_world(wall_yaw_deg=60.0), MODELS[model])
    centre = sonar.azimuth_bin_of(0.0)
    ratio = turned[:, centre].max() / facing[:, centre].max()
    assert ratio == pytest.approx(np.cos(np.deg2rad(60)), abs=0.1)


def test_vehicle_sonar_sees_cone_ahead_and_seafloor():
    env = make_environment(scenario.TRAINING, seed=0)
    env.reset()
    task = env.task
    image = task.auv.sonar_frame(env.physics)
    sonar = task.auv.sonar
    assert image.shape == (100, 100) and image.dtype == np.float32
    # The cone (base radius 2, height 5, apex up) stands 10 m ahead. The down-tilted fan
    # meets it between its base (radius 2) and the sonar's height (about 1.9 m above the
    # seafloor, radius 2 * (1 - 1.9 / 5) = 1.24 m): the first strong return lies there.
    sonar_x = env.physics.named.data.site_xpos["auv/sonar"][0]
    nearest, farthest = (scenario.CONE.position[0] - sonar_x - r for r in (2.0, 1.24))
    centre = sonar.azimuth_bin_of(0.0)
    first_return = sonar.bin_center_range(int(np.argmax(image[:, centre] > 0.6 * image[:, centre].max())))
    assert nearest - sonar.config.range_resolution <= first_return <= farthest
    # The seafloor: the fan is tilted down 10 deg, its lower edge reaches the floor at
    # about 1.9 / sin(20 deg) = 5.6 m, so columns away from obstacles see returns from there.
    side = sonar.azimuth_bin_of(np.deg2rad(-35))
    floor_rows = np.nonzero(image[:, side])[0]
    assert floor_rows.size > 0
    assert sonar.bin_center_range(floor_rows.min()) == pytest.approx(1.9 / np.sin(np.deg2rad(20)), abs=0.6)
    # A continuous band from there to max range, not one arc per elevation ray.
    assert np.array_equal(floor_rows, np.arange(floor_rows.min(), sonar.config.n_range_bins))
    # The seafloor is HoloOcean's landscape (R^2 0.66), dimmer than an obstacle facing the sonar.
    assert image[floor_rows, side].max() < 0.5 * 0.66


@pytest.mark.parametrize("streaks", [-1, 1])
def test_azimuth_streaks_reshape_a_row_of_head_on_returns(streaks):
    """HoloOcean's AzimuthStreaks: a range row where enough returns meet a surface head-on is squared
    (-1, streak removed) or brightened to 1 - (1 - x)^2 (1, streak added); other rows stay."""
    import dataclasses

    sonar, clean = _image(*_world(), CONFIG)
    _, streaked = _image(*_world(), dataclasses.replace(CONFIG, azimuth_streaks=streaks))
    centre = sonar.azimuth_bin_of(0.0)
    row = int(np.argmax(clean[:, centre]))  # the wall, head-on
    expected = clean[row] ** 2 if streaks == -1 else 1.0 - (1.0 - clean[row]) ** 2
    assert np.allclose(streaked[row], expected, atol=1e-6)
    assert not np.allclose(streaked[row], clean[row])
    edge_row = int(np.argmax(clean[:, np.nonzero(clean.any(axis=0))[0].min()]))  # the wall's oblique edge
    if edge_row != row:
        assert np.allclose(streaked[edge_row], clean[edge_row])
