"""Imaging-sonar geometry: range and azimuth of returns, occlusion, max range, seafloor."""

import mujoco
import numpy as np
import pytest

import paper_repro  # noqa: F401
from paper_repro import scenario
from paper_repro.config import SonarConfig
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


def _image(model, data, config):
    sonar = ImagingSonar(config)
    vehicle = model.body("vehicle").id
    reflectivity = np.ones(model.ngeom)
    return sonar, sonar.render(model, data, np.zeros(3), np.eye(3), vehicle, reflectivity)


CONFIG = SonarConfig(tilt_deg=0.0, elevation_deg=10.0)


def test_wall_appears_at_its_range_and_azimuth_span():
    model, data = _world()
    sonar, image = _image(model, data, CONFIG)
    rows, cols = np.nonzero(image)
    assert rows.size > 0
    # Centre column: the wall is hit head-on at WALL_X.
    centre = sonar.azimuth_bin_of(0.0)
    strongest_row = int(np.argmax(image[:, centre]))
    assert sonar.bin_center_range(strongest_row) == pytest.approx(WALL_X, abs=CONFIG.range_resolution)
    # Facing the sonar: cos(incidence) ~ 1, times the absorption exp(-a r).
    assert image[strongest_row, centre] == pytest.approx(np.exp(-CONFIG.attenuation_per_m * WALL_X), rel=0.03)
    # Azimuth span: atan(half width / distance) either side of centre, to within one bin
    # (one ray per bin, at the bin's centre).
    half_span = np.arctan(WALL_HALF_WIDTH / WALL_X)
    assert abs(cols.min() - sonar.azimuth_bin_of(+half_span - 1e-3)) <= 1
    assert abs(cols.max() - sonar.azimuth_bin_of(-half_span + 1e-3)) <= 1
    assert cols.max() - cols.min() + 1 == pytest.approx(
        2 * np.degrees(half_span) / (CONFIG.azimuth_deg / CONFIG.n_azimuth_bins), abs=1.5)
    # The wall's edges are farther than its centre (the "smile" of a flat wall).
    edge_row = int(np.argmax(image[:, cols.min()]))
    assert sonar.bin_center_range(edge_row) > sonar.bin_center_range(strongest_row)


def test_nothing_is_returned_behind_an_occluder():
    hidden = '<geom name="hidden" type="box" size="0.2 0.3 0.3" pos="7.5 0 0"/>'
    model, data = _world(hidden)
    sonar, image = _image(model, data, CONFIG)
    hidden_rows = slice(int((7.2 - CONFIG.min_range) / CONFIG.range_resolution), CONFIG.n_range_bins)
    assert not np.any(image[hidden_rows])
    # Without the wall in front, the same box is seen.
    _, image = _image(*_world(hidden, with_wall=False), CONFIG)
    assert np.any(image[hidden_rows])


def test_nothing_beyond_max_range():
    short = SonarConfig(tilt_deg=0.0, elevation_deg=10.0, max_range=4.0)
    model, data = _world()
    _, image = _image(model, data, short)
    assert not np.any(image)


def test_intensity_falls_with_incidence():
    """A wall turned 60 degrees returns about cos(60) of a facing wall's intensity."""
    sonar, facing = _image(*_world(), CONFIG)
    _, turned = _image(*_world(wall_yaw_deg=60.0), CONFIG)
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
    first_return = sonar.bin_center_range(int(np.argmax(image[:, centre] > 0.3)))
    assert nearest - sonar.config.range_resolution <= first_return <= farthest
    # The seafloor: the fan is tilted down 10 deg, its lower edge reaches the floor at
    # about 1.9 / sin(20 deg) = 5.6 m, so columns away from obstacles see returns from there.
    side = sonar.azimuth_bin_of(np.deg2rad(-35))
    floor_rows = np.nonzero(image[:, side])[0]
    assert floor_rows.size > 0
    assert sonar.bin_center_range(floor_rows.min()) == pytest.approx(1.9 / np.sin(np.deg2rad(20)), abs=0.6)
