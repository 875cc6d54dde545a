"""The vehicle's physics: buoyancy, righting moment, thruster mixing and signs, damping."""

import numpy as np
import pytest

import paper_repro  # noqa: F401  (headless GL before mujoco)
from paper_repro import scenario
from paper_repro.control.mixing import MIXING_MATRIX, mix
from paper_repro.geometry import wrap_angle
from paper_repro.sim import hydrodynamics, vehicle
from paper_repro.sim.task import make_environment


@pytest.fixture(scope="module")
def env():
    return make_environment(scenario.OPEN_WATER, seed=0)


def _reset(env, pose=(0, 0, 4, 0, 0, 0)):
    env.task.start_pose = np.asarray(pose, dtype=float)
    return env.reset()


def _run(env, command, steps):
    timestep = None
    for _ in range(steps):
        timestep = env.step(np.asarray(command, dtype=float))
    return timestep


def test_neutrally_buoyant_at_rest(env):
    _reset(env)
    timestep = _run(env, np.zeros(4), 100)  # 10 s
    drift = np.linalg.norm(timestep.observation["auv/pose"][:3] - [0, 0, 4])
    assert drift < 0.05


def test_without_buoyancy_it_sinks(env, monkeypatch):
    """The buoyancy term is what holds it up: remove it and the vehicle sinks."""
    monkeypatch.setattr(hydrodynamics, "_BUOYANCY", 0.0)
    _reset(env)
    timestep = _run(env, np.zeros(4), 30)
    assert timestep.observation["auv/pose"][2] < 4.0 - 0.5


def test_roll_rights_itself(env):
    """The centre of buoyancy above the centre of mass makes a 20 degree roll decay."""
    _reset(env, (0, 0, 4, np.deg2rad(20), 0, 0))
    rolls = np.array([_run(env, np.zeros(4), 1).observation["auv/pose"][3] for _ in range(100)])
    first, last = np.abs(rolls[:20]).max(), np.abs(rolls[-20:]).max()
    assert last < 0.3 * first
    assert np.abs(rolls[-20:]).max() < np.deg2rad(5)
    assert np.any(np.sign(rolls[:-1]) != np.sign(rolls[1:]))  # it swings back through level


@pytest.mark.parametrize("axis", [3, 4], ids=["roll", "pitch"])
def test_a_20_degree_tilt_settles_within_10_s(env, axis):
    """Linear rotational damping (HoloOcean's 0.75 1/s) settles a 20 deg roll or pitch under 0.5 deg in 10 s."""
    pose = np.array([0, 0, 4, 0, 0, 0], dtype=float)
    pose[axis] = np.deg2rad(20)
    _reset(env, pose)
    angles = np.array([_run(env, np.zeros(4), 1).observation["auv/pose"][axis] for _ in range(100)])
    assert np.abs(angles[-5:]).max() < np.deg2rad(0.5)


def test_without_linear_rotational_damping_a_roll_keeps_ringing(env, monkeypatch):
    """The identified BlueROV2 coefficients alone leave the roll ringing after 10 s (why the term is there)."""
    lin, quad = hydrodynamics._COEFFICIENTS["fossen"]
    lin = lin[:3] + list(vehicle.LINEAR_DAMPING[3:] - vehicle.ANGULAR_DAMPING_RATE * vehicle._ROTATIONAL_INERTIA)
    monkeypatch.setitem(hydrodynamics._COEFFICIENTS, "fossen", (lin, quad))
    _reset(env, (0, 0, 4, np.deg2rad(20), 0, 0))
    rolls = np.array([_run(env, np.zeros(4), 1).observation["auv/pose"][3] for _ in range(100)])
    assert np.abs(rolls[-5:]).max() > np.deg2rad(0.5)


@pytest.mark.parametrize(
    "axis, index",
    [(0, 0), (1, 1), (2, 2), (3, 5)],
    ids=["+Tx forward", "+Ty left", "+Tz up", "+Tpsi counter-clockwise"],
)
def test_each_command_moves_the_flu_positive_way(env, axis, index):
    _reset(env)
    command = np.zeros(4)
    command[axis] = 0.5
    pose = _run(env, command, 5).observation["auv/pose"]  # 0.5 s
    delta = pose - np.array([0, 0, 4, 0, 0, 0])
    delta[3:] = wrap_angle(delta[3:])
    assert delta[index] > 0.05
    others = np.delete(np.abs(delta), index)
    assert others.max() < 0.1 * delta[index]


def test_full_surge_reaches_the_damping_limited_speed(env):
    _reset(env)
    speeds = [_run(env, [1.0, 0, 0, 0], 1).observation["auv/body_velocity"][0] for _ in range(200)]
    thrust = 4 * vehicle.MAX_THRUST / np.sqrt(2)
    expected = vehicle.steady_speed(thrust, vehicle.LINEAR_DAMPING[0], vehicle.QUADRATIC_DAMPING[0])
    assert abs(speeds[-1] - speeds[-20]) < 1e-3  # steady
    assert speeds[-1] == pytest.approx(expected, rel=0.02)
    assert 0.5 < speeds[-1] < 1.5  # m/s: a hovering AUV of this class


def test_paper_mixing_equation():
    tx, ty, tz, tpsi = 0.1, 0.2, 0.3, 0.05
    t = mix([tx, ty, tz, tpsi])
    assert np.allclose(t[:4], tz)
    assert np.allclose(t[4:], [tx - tpsi + ty, tx - tpsi - ty, tx + tpsi - ty, tx + tpsi + ty])
    assert np.all(np.abs(mix([1, 1, 1, 1])) <= 1.0)  # clipped per thruster


def _wrench_per_command(paper_to_physical):
    routing = np.zeros((8, 8))
    for paper_index, physical in enumerate(paper_to_physical):
        routing[physical, paper_index] = 1.0
    return vehicle.thrust_wrench_matrix() @ routing @ MIXING_MATRIX


def test_paper_mixing_gives_pure_surge_sway_heave_yaw():
    wrench = _wrench_per_command(vehicle.PAPER_TO_PHYSICAL)  # rows Fx Fy Fz Mx My Mz
    expected_axes = {0: 0, 1: 1, 2: 2, 3: 5}
    for command, axis in expected_axes.items():
        column = wrench[:, command]
        assert column[axis] > 0
        assert np.allclose(np.delete(column, axis), 0.0, atol=1e-9)


def test_holoocean_order_would_lose_sway():
    """Read in HoloOcean's own thruster order, the paper's equation has rank 2 in the plane."""
    wrench = _wrench_per_command(tuple(range(8)))
    planar = wrench[[0, 1, 5]][:, [0, 1, 3]]
    assert np.linalg.matrix_rank(planar) == 2


def test_damping_opposes_motion():
    for axis in range(6):
        nu = np.zeros(6)
        nu[axis] = 0.7
        wrench = hydrodynamics.damping_wrench(nu)
        assert wrench[axis] < 0 and np.allclose(np.delete(wrench, axis), 0)


def test_hot_loop_force_matches_the_model():
    """The substep's generalized force = Fossen damping + buoyancy and its righting moment."""
    rng = np.random.default_rng(0)
    yaw, roll = 0.7, 0.3
    rotation = np.array(
        [[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]]
    ) @ np.array([[1, 0, 0], [0, np.cos(roll), -np.sin(roll)], [0, np.sin(roll), np.cos(roll)]])
    v_world, w_body = rng.normal(size=3), rng.normal(size=3)
    force = np.array(hydrodynamics.generalized_force(rotation, v_world, w_body))
    damping = hydrodynamics.damping_wrench(np.concatenate([rotation.T @ v_world, w_body]))
    buoyancy = hydrodynamics.buoyancy_force_world()
    assert np.allclose(force[:3], rotation @ damping[:3] + buoyancy)
    righting = np.cross(vehicle.CENTER_OF_BUOYANCY, rotation.T @ buoyancy)
    assert np.allclose(force[3:], damping[3:] + righting)
    assert righting[0] < 0  # a positive roll is pushed back


@pytest.mark.parametrize("dynamics", ["fossen", "holoocean"])
def test_dynamics_presets_reach_their_model_terminal_speed(dynamics):
    """Full surge settles where thrust balances the preset's damping (HoloOcean: F = -m v, ~7 m/s)."""
    from paper_repro.config import SimConfig

    preset = vehicle.dynamics(dynamics)
    env = make_environment(scenario.OPEN_WATER, SimConfig(dynamics=dynamics), seed=0)
    _reset(env)
    _run(env, [1.0, 0.0, 0.0, 0.0], 200)  # 20 s
    speed = env.task.auv.body_velocity(env.physics)[0]
    force = float((vehicle.thrust_wrench_matrix() @ np.r_[np.zeros(4), np.ones(4)])[0]) * vehicle.MAX_THRUST
    expected = vehicle.steady_speed(force, preset.linear_damping[0], preset.quadratic_damping[0])
    assert speed == pytest.approx(expected, rel=0.03)
    env.close()


def test_holoocean_preset_is_much_faster_and_has_no_added_mass():
    assert np.all(vehicle.HOLOOCEAN.added_mass == 0) and np.all(vehicle.HOLOOCEAN.quadratic_damping == 0)
    assert np.allclose(vehicle.HOLOOCEAN.linear_damping[:3], vehicle.MASS)  # PhysX LinearDamping 1.0 1/s
    with pytest.raises(ValueError, match="allowed"):
        vehicle.dynamics("lagrangian")


@pytest.mark.parametrize("env_id", ["paper_repro/LowLevel-v0", "paper_repro/HighLevel-v0"])
def test_both_envs_take_dynamics_as_a_keyword(env_id):
    import gymnasium as gym

    kwargs = {"controller": "pd"} if "High" in env_id else {}
    env = gym.make(env_id, dynamics="holoocean", **kwargs).unwrapped
    assert env.config.sim.dynamics == "holoocean" and env._task.auv.dynamics == "holoocean"
    env.close()
    from paper_repro.config import ConfigError

    with pytest.raises(ConfigError, match="dynamics"):
        gym.make(env_id, dynamics="warp", **kwargs)


# ------------------------------------------------------------------------------------ currents


@pytest.mark.parametrize("dynamics", ["fossen", "holoocean"])
def test_a_current_carries_an_idle_vehicle_along_at_its_speed(dynamics):
    """Damping acts on the velocity relative to the water: without thrust the vehicle ends up moving
    with the current, and a vehicle moving with it feels no drag."""
    from paper_repro.config import SimConfig

    current = (0.0, 0.3, 0.0)
    env = make_environment(scenario.OPEN_WATER, SimConfig(dynamics=dynamics, current=current), seed=0)
    _reset(env)
    _run(env, np.zeros(4), 300)  # 30 s, several damping time constants
    velocity = env.task.auv.rotation(env.physics) @ env.task.auv.body_velocity(env.physics)[:3]
    assert np.allclose(velocity, current, atol=0.01)
    rotation = np.eye(3)
    force = hydrodynamics.generalized_force(rotation, np.array(current), np.zeros(3), dynamics, current)
    still = hydrodynamics.generalized_force(rotation, np.array(current), np.zeros(3), dynamics)
    assert np.allclose(force[:2], 0.0) and still[1] < 0  # in still water the same motion is damped
    env.close()


@pytest.mark.parametrize("env_id", ["paper_repro/LowLevel-v0", "paper_repro/HighLevel-v0"])
def test_both_envs_take_a_current_and_name_a_bad_one(env_id):
    import gymnasium as gym

    from paper_repro.config import ConfigError

    kwargs = {"controller": "pd"} if "High" in env_id else {}
    env = gym.make(env_id, current=(0.0, 0.5, 0.0), **kwargs).unwrapped
    assert env.config.sim.current == (0.0, 0.5, 0.0) and env._task.auv.current == (0.0, 0.5, 0.0)
    env.close()
    with pytest.raises(ConfigError, match=r"current = \(0.0, 7.0, 0.0\).*within"):
        gym.make(env_id, current=(0.0, 7.0, 0.0), **kwargs)
    with pytest.raises(ConfigError, match="current"):
        gym.make(env_id, current=(0.5, 0.0), **kwargs)


@pytest.mark.parametrize("dynamics", ["fossen", "holoocean"])
def test_vehicle_table_response_matches_the_presets(dynamics):
    from paper_repro.experiments import table_vehicles

    preset = vehicle.dynamics(dynamics)
    surge = table_vehicles.step_response(dynamics, "surge")
    force = float((vehicle.thrust_wrench_matrix() @ np.r_[np.zeros(4), np.ones(4)])[0]) * vehicle.MAX_THRUST
    assert surge["terminal"] == pytest.approx(
        vehicle.steady_speed(force, preset.linear_damping[0], preset.quadratic_damping[0]), rel=0.03)
    assert 0.0 < surge["rise_time_s"] < table_vehicles.RESPONSE_SECONDS
    settle = table_vehicles.roll_settling_time(dynamics)
    assert settle is not None and settle < 10.0  # a 20 deg roll under 0.5 deg within 10 s


def test_vehicle_table_rows_say_what_was_not_measured():
    from paper_repro.experiments import success_tables, table_vehicles

    response = {axis: {"terminal": 1.0, "rise_time_s": 0.2} for axis in table_vehicles.AXES}
    response["yaw"] = {"terminal": None, "rise_time_s": None, "unstable_after_s": 8.0, "last_speed": 31.0}
    areas = {a: {"successes": 3, "episodes": 4, "mean_path_length_m": 9.5 if a != "behind_cube" else None}
             for a in success_tables.SEEN + success_tables.UNSEEN}
    records = {"default": "fossen", "presets": {
        "fossen": {"response": response, "roll_settling_s": 5.0, "ll": None, "hl": {"areas": areas}},
        "holoocean": {"response": response, "roll_settling_s": None, "ll": None, "hl": None}}}
    rows = {row[0]: row[1:] for row in table_vehicles.rows(records)}
    assert rows["terminal yaw speed (rad/s)"][0].startswith("unstable after 8.0 s")
    assert rows["roll 20 deg settles under 0.5 deg (s)"] == [5.0, "> 20"]
    assert rows["LL 20-goal test from rest (reached)"] == ["no LL shipped"] * 2
    assert rows["HL reached, near_cube (seen)"] == ["3/4", "no HL trained (make train-hl-vehicle)"]
    assert rows["HL mean path length to near_cube (m)"][0] == 9.5


def test_the_vehicle_tables_course_error_row_signs_it_and_dashes_records_made_before_it():
    from paper_repro.experiments import table_vehicles

    response = {axis: {"terminal": 1.0, "rise_time_s": 0.2} for axis in table_vehicles.AXES}

    def ll(learned_course):
        run = {"max_abs_yaw_deg": 1.0, "progress_m": 6.0, "max_cross_track_m": 0.5}
        commands = {c: dict(run) for c in ("forward 1.9", "forward 1.0", "oblique 1.9, 0.8")}
        tracking = {"learned": commands, "pd": {c: {**r, "course_error_deg": -0.04} for c, r in commands.items()}}
        if learned_course is not None:
            tracking["learned"] = {c: {**r, "course_error_deg": learned_course} for c, r in commands.items()}
        return {"protocol": {"successes": 20, "episodes": 20}, "first_perfect_step": 5000, "tracking": tracking}

    records = {"default": "fossen", "presets": {
        "fossen": {"response": response, "roll_settling_s": 5.0, "ll": ll(6.96), "hl": None},
        "holoocean": {"response": response, "roll_settling_s": 5.0, "ll": ll(None), "hl": None}}}
    rows = {row[0]: row[1:] for row in table_vehicles.rows(records)}
    assert rows["'oblique 1.9, 0.8': course error (deg), learned / PD"] == ["+7.0 / -0.0", "— / -0.0"]
