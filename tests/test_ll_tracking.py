"""The LL trained for its real job: episodes as the HL uses the LL, the tracking protocol, the expert's routes."""

import math

import numpy as np
import pytest

from paper_repro.agents.low_level import tracking
from paper_repro.config import LowLevelEnvConfig, LowLevelTrainConfig
from paper_repro.envs.low_level import LowLevelEnv

HL_USE = LowLevelEnvConfig(moving_start_probability=1.0, reissue_probability=1.0, repeat_probability=0.0)


@pytest.fixture(scope="module")
def hl_use_env():
    env = LowLevelEnv(HL_USE)
    yield env
    env.close()


def _speed(obs):
    return float(np.linalg.norm(obs["observation"][6:9]))


def test_paper_episodes_start_at_rest_and_hold_one_goal():
    env = LowLevelEnv()
    obs, _ = env.reset(seed=5)
    assert np.allclose(obs["observation"][6:12], 0.0, atol=1e-9)
    goal = env.goal_in_anchor
    steps, truncated = 0, False
    while not truncated:
        obs, _, terminated, truncated, _ = env.step(np.zeros(4))
        assert not terminated
        steps += 1
        assert np.allclose(env.goal_in_anchor, goal)
    assert steps == env.config.max_episode_steps
    env.close()


def test_hl_use_starts_moving_within_the_limits(hl_use_env):
    limits = np.asarray(HL_USE.start_velocity_limits)
    speeds = []
    for seed in range(6):
        obs, _ = hl_use_env.reset(seed=seed)
        nu = obs["observation"][6:12]
        assert np.all(np.abs(nu) <= limits + 1e-6)
        speeds.append(_speed(obs))
    assert min(speeds) > 0.01  # every run moves


def test_reissued_subgoals_are_episodes_that_continue_the_run(hl_use_env):
    env = hl_use_env
    env.reset(seed=11)
    for _ in range(HL_USE.reissue_interval - 1):
        *_, truncated, _ = env.step(np.array([1.0, 0.0, 0.0, 0.0]))
        assert not truncated
    before_obs, _, _, truncated, before = env.step(np.array([1.0, 0.0, 0.0, 0.0]))
    assert truncated  # the subgoal's episode ends at the re-anchor
    world_before, velocity_before = before["pose"].copy(), before_obs["observation"][6:12].copy()
    obs, info = env.reset()  # what a vector env's auto-reset calls: the run goes on
    assert np.allclose(info["pose"], world_before)  # no physics reset
    assert np.allclose(obs["observation"][6:12], velocity_before)  # the velocity carries over
    assert np.allclose(obs["observation"][:3], 0.0, atol=1e-9)  # anchored at the current pose
    assert abs(obs["observation"][5]) < 1e-9


def test_a_run_ends_after_max_episode_steps_and_then_resets_the_world(hl_use_env):
    env = hl_use_env
    env.reset(seed=3)
    total = 0
    while True:
        *_, truncated, _ = env.step(np.zeros(4))
        total += 1
        if truncated and env._run_steps >= HL_USE.max_episode_steps:
            break
        if truncated:
            env.reset()
    assert total == HL_USE.max_episode_steps
    obs, info = env.reset()
    start = env.scenario_start
    assert np.allclose(info["pose"][:3], start[:3], atol=1e-6)  # a new run from the start


def test_run_modes_are_seeded():
    cfg = LowLevelTrainConfig().env
    a, b = LowLevelEnv(cfg), LowLevelEnv(cfg)
    for seed in (1, 2, 3):
        oa, _ = a.reset(seed=seed)
        ob, _ = b.reset(seed=seed)
        assert a._reissue == b._reissue
        assert np.array_equal(oa["observation"], ob["observation"])
    a.close(), b.close()


def test_evaluation_env_is_the_papers():
    assert LowLevelTrainConfig().env.moving_start_probability > 0
    rest = LowLevelTrainConfig().env.from_rest()
    assert rest.moving_start_probability == 0 and rest.reissue_probability == 0


def test_bad_training_probabilities_are_clear_errors():
    from paper_repro.config import ConfigError

    with pytest.raises(ConfigError, match="reissue_probability"):
        LowLevelEnvConfig(reissue_probability=1.5)
    with pytest.raises(ConfigError, match="start_velocity_limits"):
        LowLevelEnvConfig(start_velocity_limits=(1.0, -1.0, 0, 0, 0, 0))


# ------------------------------------------------------------------ tracking protocol


def test_line_metrics_of_a_straight_run_and_of_a_spin():
    start = np.array([0.0, 0.0, 2.0, 0.0])
    t = np.linspace(0.0, 1.0, 30)
    straight = np.column_stack([5 * t, 0 * t, 2 + 0 * t, 0 * t, 0 * t, 0 * t])
    m = tracking.line_metrics(straight, start, 0.0)
    assert m["max_abs_yaw_deg"] == 0.0 and m["max_cross_track_m"] == 0.0
    assert m["progress_m"] == pytest.approx(5.0) and m["path_over_displacement"] == pytest.approx(1.0)
    spin = straight.copy()
    spin[:, 5] = np.angle(np.exp(1j * 2.2 * math.pi * t))  # wrapped yaw of 1.1 turns
    assert tracking.line_metrics(spin, start, 0.0)["max_abs_yaw_deg"] == pytest.approx(396.0, abs=1.0)
    sideways = straight.copy()
    sideways[:, 1] = 0.5 * np.sin(math.pi * t)
    m = tracking.line_metrics(sideways, start, 0.0)
    assert m["max_cross_track_m"] == pytest.approx(0.5, abs=0.01) and m["path_over_displacement"] > 1.0
    assert m["course_error_deg"] == pytest.approx(0.0, abs=1e-6)  # it curves, but ends on the line
    assert tracking.line_metrics(straight, start, 0.0)["course_error_deg"] == 0.0
    steep = straight.copy()
    steep[:, 1] = 5 * t * math.tan(math.radians(7.0))  # straight, 7 deg to the left of the line
    m = tracking.line_metrics(steep, start, 0.0)
    assert m["course_error_deg"] == pytest.approx(7.0) and m["path_over_displacement"] == pytest.approx(1.0)
    assert tracking.line_metrics(steep, start, math.radians(10.0))["course_error_deg"] == pytest.approx(-3.0)


def test_pd_tracks_the_reissued_commands():
    env = tracking.make_env("pd")
    try:
        for name in ("forward 1.9", "forward 1.0", "oblique 1.9, 0.8"):
            r = tracking.run_command(env, tracking.command(name))
            assert r["max_abs_yaw_deg"] < 1.0
            assert r["progress_m"] > 3.0
            assert r["path_over_displacement"] < 1.02
            assert tracking.meets_targets(r, r)
            assert tracking.within_lateral_drift(r)  # PD stays within the 0.3 m of the commanded line
    finally:
        env.close()


def test_spinning_fails_the_targets():
    reference = {"progress_m": 6.9, "path_over_displacement": 1.0, "max_abs_yaw_deg": 0.0, "collided": False}
    spinning = {**reference, "max_abs_yaw_deg": 396.0, "progress_m": 0.3, "path_over_displacement": 17.5}
    assert not tracking.meets_targets(spinning, reference)
    assert not tracking.meets_targets({**reference, "progress_m": 6.0}, reference)  # < 90 % of PD's


def test_drifting_off_the_commanded_line_fails_the_drift_bound():
    assert tracking.within_lateral_drift({"max_cross_track_m": 0.3})  # the bound itself is allowed
    assert not tracking.within_lateral_drift({"max_cross_track_m": 0.81})


def test_a_start_yaw_off_the_first_poses_branch_is_the_same_heading():
    """A start yaw of 2 pi (or -2 pi) is a start yaw of 0: no turn reads 0 deg, not 360."""
    t = np.linspace(0.0, 1.0, 30)
    straight = np.column_stack([5 * t, 0 * t, 2 + 0 * t, 0 * t, 0 * t, 0 * t])
    for yaw in (2 * math.pi, -2 * math.pi, 4 * math.pi):
        assert tracking.line_metrics(straight, np.array([0.0, 0.0, 2.0, yaw]), 0.0)["max_abs_yaw_deg"] == \
            pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize(("fields", "message"), [
    ({"subgoals": ()}, "subgoals is empty"),
    ({"subgoals": ((1.0, 0.0, 0.0),)}, r"subgoal \(1.0, 0.0, 0.0\) is not allowed; each is 4 finite numbers"),
    ({"subgoals": ((1.0, 0.0, 0.0, float("nan")),)}, "each is 4 finite numbers"),
    ({"subgoals": ((1.0, 0.0, True, 0.0),)}, "each is 4 finite numbers"),
    ({"subgoals": ((1.0, 0.0, 0.0, 0.0),), "hl_steps": 0}, r"hl_steps = 0 is not allowed"),
])
def test_bad_commands_are_clear_errors(fields, message):
    with pytest.raises(ValueError, match=message):
        tracking.Command("bad", **fields)


def test_bad_starts_are_clear_errors():
    env = tracking.make_env("pd")
    try:
        with pytest.raises(ValueError, match=r"start = \(0, 20, 2\) is not allowed: use 4 finite numbers"):
            tracking.run_command(env, tracking.command("forward 1.9"), start=(0, 20, 2))
        with pytest.raises(ValueError, match=r"puts its goal 30 m along the command's bearing, at \[65.0, 20.0, 2.0\]"):
            tracking.run_command(env, tracking.command("forward 1.9"), start=(35.0, 20.0, 2.0, 0.0))
    finally:
        env.close()


def test_unknown_command_is_a_clear_error():
    with pytest.raises(ValueError, match="allowed"):
        tracking.command("backflip")


def test_carrot_subgoal_points_along_the_route():
    from paper_repro.demos.route import Route

    route = Route(np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]))
    action = tracking.carrot_subgoal(route, np.array([2.0, 0.0, 2.0, 0.0, 0.0, 0.0]), 2.0, 1.9, 1.9)
    assert action[0] == pytest.approx(1.9, abs=1e-5) and abs(action[1]) < 1e-6 and abs(action[3]) < 1e-6
    turned = tracking.carrot_subgoal(route, np.array([9.5, 0.0, 2.0, 0.0, 0.0, 0.0]), 9.5, 1.9, 1.9)
    assert turned[1] > 0 and turned[3] == pytest.approx(math.pi / 2, abs=1e-3)  # around the corner, to the left


# ------------------------------------------------------------------ the expert's routes


def test_expert_routes_are_the_shortest_at_their_clearance():
    from paper_repro.demos.route import ShortestPlanner
    from paper_repro.planning.map2d import ObstacleMap
    from paper_repro.scenario import TRAINING, TRAJECTORY_GOALS

    planner = ShortestPlanner(TRAINING, clearance=1.0)
    grid_free = ObstacleMap.from_scenario(TRAINING, inflate=1.0)
    for goal in TRAJECTORY_GOALS.values():
        route = planner.plan(TRAINING.start_position[:2], goal[:2])
        _, optimum = grid_free.shortest_path(TRAINING.start_position[:2], goal[:2])
        assert route.length == pytest.approx(optimum, rel=2e-3)
        dense = np.array([route.point_at(s) for s in np.linspace(0, route.length, 400)])
        assert np.min(TRAINING.clearance(dense)) > 1.0 - 1e-3


def test_expert_route_lowers_its_clearance_only_near_a_hugging_goal():
    from paper_repro.demos.route import NoRouteError, ShortestPlanner
    from paper_repro.scenario import TRAINING

    planner = ShortestPlanner(TRAINING, clearance=1.0)
    area = TRAINING.goal_area("near_cube")
    goal = np.asarray(area.center[:2])
    gap = float(TRAINING.clearance(goal[None])[0])
    route = planner.plan(TRAINING.start_position[:2], goal)
    dense = np.array([route.point_at(s) for s in np.linspace(0, route.length, 400)])
    assert np.min(TRAINING.clearance(dense)) >= min(1.0, gap - 0.05) - 1e-3
    inside = np.asarray(TRAINING.obstacles[0].position, dtype=float)  # the centre of an obstacle
    with pytest.raises(NoRouteError, match="at least"):
        planner.plan(TRAINING.start_position[:2], inside)


def test_a_held_goal_stays_put_in_the_world_across_re_anchors():
    from paper_repro.geometry import compose_pose

    env = LowLevelEnv(LowLevelEnvConfig(reissue_probability=1.0, repeat_probability=0.0, hold_probability=1.0))
    env.reset(seed=2, options={"goal": [1.5, -0.5, 0.3, 0.7]})
    world = compose_pose(env._anchor, env.goal_in_anchor)
    for _ in range(3):
        for _ in range(env.config.reissue_interval):
            env.step(np.array([0.5, 0.2, 0.0, 0.1]))
        env.reset()
        assert np.allclose(compose_pose(env._anchor, env.goal_in_anchor)[[0, 1, 2, 5]], world[[0, 1, 2, 5]], atol=1e-6)
    env.close()


def test_the_20_goal_protocol_always_runs_from_rest():
    from paper_repro.agents.low_level import evaluation
    from paper_repro.control import PDController

    train_env = LowLevelTrainConfig().env
    goals = evaluation.protocol_goals(2, 20_260)
    records = evaluation.evaluate(PDController().act, goals, env_config=train_env, keep_path=True)
    for r in records:  # every episode starts at the start, at rest, and holds one goal for 100 steps
        assert np.allclose(r.path[0][:3], 0.0, atol=0.05) and len(r.path) == 100
    env = LowLevelEnv(train_env)
    with pytest.raises(ValueError, match="from rest"):
        evaluation.evaluate(PDController().act, goals, env=env)
    env.close()
