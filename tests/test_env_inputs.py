"""Issue 12: env inputs checked before they touch the simulator; outputs always finite; a physics
error or leaving the workspace ends the episode, and the next step needs a reset."""

from __future__ import annotations

import numpy as np
import pytest
from dm_control.rl.control import PhysicsError

import paper_repro  # noqa: F401  (headless GL before MuJoCo)
from paper_repro.config import ConfigError
from paper_repro.envs import common
from paper_repro.envs.high_level import HighLevelEnv
from test_envs import hl_env, ll_env  # noqa: F401 - the shared module-scoped env fixtures


@pytest.mark.parametrize(("env_name", "options", "message"), [
    ("hl", {"gaol": [5.0, 0.0, 2.0]}, r"unknown option\(s\) 'gaol'; allowed: 'goal', 'goal_area', 'start_pose'"),
    ("ll", {"gaol": [1.0, 0.0, 0.0, 0.0]}, r"unknown option\(s\) 'gaol'; allowed: 'goal'"),
    ("hl", {"goal": [1e300, 0.0, 2.0]}, "outside the workspace"),
    ("hl", {"goal": [float("nan"), 0.0, 2.0]}, "3 finite numbers"),
    ("hl", {"goal": ["5", "0", "2"]}, "must be real numbers, not text"),
    ("hl", {"goal": [True, False, True]}, "must be real numbers, not bools"),
    ("hl", {"start_pose": [0.0, 0.0, 265.0, 0.0]}, "outside the workspace"),
    ("hl", {"goal_area": 3}, "goal area's name"),
    ("hl", {"goal_area": "nowhere"}, "known:"),
    ("ll", {"goal": [1e300, 0.0, 0.0, 0.0]}, "outside the workspace"),
    ("ll", {"goal": [1.0, 0.0, float("inf"), 0.0]}, "4 finite numbers"),
    ("hl", {"start_pose": [0.0, 0.0, True, 0.0]}, "must be real numbers, not bools"),
    ("hl", {"goal": [5.0, 0.0, -1.0]}, r"below the seafloor \(z = 0\)"),
    ("ll", {"goal": [1.0, 0.0, 0.0, 100.0]}, r"its yaw 100 must be in \[-pi, pi\]"),
])
def test_bad_reset_options_are_errors_naming_what_is_allowed(ll_env, hl_env, env_name, options, message):
    env = hl_env if env_name == "hl" else ll_env
    with pytest.raises(ValueError, match=message):
        env.reset(seed=0, options=options)


@pytest.mark.parametrize(("start_pose", "touching"), [
    ([0.0, 0.0, -1.0, 0.0], "the seafloor"), ([0.0, 0.0, 0.1, 0.0], "the seafloor"),
    ([10.0, 7.0, 1.5, 0.0], "the obstacle 'cube'"), ([10.0, 0.0, 1.0, 0.5], "the obstacle 'cone'"),
])
def test_a_start_against_an_obstacle_or_the_seafloor_is_refused(hl_env, start_pose, touching):
    """MuJoCo's own contacts at the start pose decide: an episode that would end on its first step
    with a collision is an error naming what the hull touches, and the env needs a new reset."""
    with pytest.raises(ValueError, match=rf"puts the vehicle's hull against {touching}"):
        hl_env.reset(seed=0, options={"start_pose": start_pose})
    with pytest.raises(RuntimeError, match=r"the last reset failed .*call reset\(\) again"):
        hl_env.step(np.zeros(4, np.float32))
    hl_env.reset(seed=0, options={"start_pose": [0.0, 0.0, 2.0, 0.0]})  # open water: fine again
    assert not hl_env.step(np.zeros(4, np.float32))[4]["collision"]


def test_close_twice_is_fine_and_the_ll_env_takes_scenario_names():
    import gymnasium as gym

    for name in ("paper_repro/HighLevel-v0", "paper_repro/LowLevel-v0"):
        env = gym.make(name)
        env.reset(seed=0)
        env.close()
        env.close()
    env = gym.make("paper_repro/LowLevel-v0", scenario="training")
    assert {o.name for o in env.unwrapped._task.scenario.obstacles} == {"cube", "cone", "cylinder"}
    env.close()
    with pytest.raises(ValueError, match=r"scenario = 3 is not allowed: use a Scenario or a scenario's name"):
        gym.make("paper_repro/LowLevel-v0", scenario=3)
    with pytest.raises(ValueError, match=r"current = '0.2' is not allowed: use 3 numbers"):
        gym.make("paper_repro/HighLevel-v0", current="0.2")


def test_a_refused_reset_reseeds_nothing(ll_env):
    ll_env.reset(seed=3)
    before = ll_env.np_random.bit_generator.state, ll_env._env.random_state.get_state()[1].copy()
    with pytest.raises(ValueError):
        ll_env.reset(seed=99, options={"gaol": 1})
    assert ll_env.np_random.bit_generator.state == before[0]
    assert np.array_equal(ll_env._env.random_state.get_state()[1], before[1])


@pytest.mark.parametrize("seed", [2**32, 2**64 + 7, 10**40])
def test_seeds_of_any_size_are_taken_and_repeat(ll_env, seed):
    first, _ = ll_env.reset(seed=seed)
    again, _ = ll_env.reset(seed=seed)
    assert np.array_equal(first["desired_goal"], again["desired_goal"])
    other, _ = ll_env.reset(seed=seed + 1)
    assert not np.array_equal(first["desired_goal"], other["desired_goal"])


def test_small_seeds_keep_the_shipped_streams(ll_env):
    """Seeds below 2**32 seed the composer RandomState directly, as the shipped results were made."""
    ll_env.reset(seed=12345)
    reference = np.random.RandomState(12345).get_state()[1]
    ll_env.reset(seed=12345)  # the reset itself may draw: compare a fresh seeding instead
    ll_env._seed(12345)
    assert np.array_equal(ll_env._env.random_state.get_state()[1], reference)


@pytest.mark.parametrize("seed", [-1, True, 1.5, "7"])
def test_bad_seeds_are_refused(ll_env, seed):
    with pytest.raises(ValueError, match="non-negative integer"):
        ll_env.reset(seed=seed)


@pytest.mark.parametrize("action", [["1", "0", "0", "0"], [True, False, False, True], np.array(["a"] * 4)])
def test_actions_must_be_real_numbers(ll_env, hl_env, action):
    ll_env.reset(seed=0)
    hl_env.reset(seed=0)
    for env in (ll_env, hl_env):
        with pytest.raises(ValueError, match="action .* must be real numbers"):
            env.step(action)


def test_fog_density_true_is_not_fog_one():
    with pytest.raises(ConfigError, match="fog_density = True"):
        HighLevelEnv(controller="pd", fog_density=True)


def _step_into_a_physics_error(env, monkeypatch):
    """One step of ``env`` (just reset) during which MuJoCo reports a diverged state."""
    env.reset(seed=0)

    def diverge(action):
        raise PhysicsError("Physics state is invalid. Warning(s) raised: mjWARN_BADQACC")

    with monkeypatch.context() as patch:
        patch.setattr(env._env, "step", diverge)
        return env.step([1.0, 0.0, 0.0, 0.0])


def test_a_physics_error_ends_the_episode_and_the_next_step_needs_a_reset(hl_env, monkeypatch):
    obs, reward, terminated, truncated, info = _step_into_a_physics_error(hl_env, monkeypatch)
    assert terminated and not info["is_success"] and "mjWARN_BADQACC" in info["physics_error"]
    assert np.isfinite(reward) and reward < 0
    with pytest.raises(RuntimeError, match="physics error.*call reset"):
        hl_env.step([1.0, 0.0, 0.0, 0.0])
    hl_env.reset(seed=0)
    assert not hl_env.step([1.0, 0.0, 0.0, 0.0])[4]["physics_error"]


def test_a_step_before_the_first_reset_is_a_clear_error():
    env = HighLevelEnv(controller="pd")
    with pytest.raises(RuntimeError, match="call reset"):
        env.step([1.0, 0.0, 0.0, 0.0])
    env.close()


def test_leaving_the_workspace_ends_the_episode(hl_env, monkeypatch):
    hl_env.reset(seed=0, options={"goal": [20.0, 0.0, 2.0]})
    monkeypatch.setattr(common, "WORKSPACE_HALF_WIDTH_M", 0.01)  # any forward motion leaves it
    obs, reward, terminated, truncated, info = hl_env.step([1.9, 0.0, 0.0, 0.0])
    assert terminated and info["out_of_workspace"] and not info["is_success"]


def test_non_finite_observations_are_refused_by_name(monkeypatch):
    bad = {"state": np.array([0.0, np.nan], np.float32), "camera": np.zeros((2, 2, 3), np.uint8)}
    monkeypatch.setenv(common.CHECK_FINITE_ENV_VAR, "1")
    with pytest.raises(FloatingPointError, match=r"observation\['state'\] holds NaN"):
        common.check_finite(bad, 0.0)
    with pytest.raises(FloatingPointError, match="reward -inf"):
        common.check_finite({"state": np.zeros(2)}, float("-inf"))
    monkeypatch.setenv(common.CHECK_FINITE_ENV_VAR, "0")  # switchable, like VecCheckNan
    common.check_finite(bad, float("nan"))


def test_the_hl_env_checks_its_outputs(hl_env, monkeypatch):
    hl_env.reset(seed=0)
    monkeypatch.setattr(hl_env, "_errors", lambda: (float("inf"), 0.0))  # a reward that would be -inf
    with pytest.raises(FloatingPointError, match="reward"):
        hl_env.step([1.0, 0.0, 0.0, 0.0])


def test_ll_physics_error_ends_the_episode_and_the_next_step_needs_a_reset(ll_env, monkeypatch):
    obs, reward, terminated, truncated, info = _step_into_a_physics_error(ll_env, monkeypatch)
    assert terminated and not truncated and "mjWARN_BADQACC" in info["physics_error"]
    with pytest.raises(RuntimeError, match="physics error.*call reset"):
        ll_env.step([1.0, 0.0, 0.0, 0.0])
    ll_env.reset()  # a new run: the error does not carry over into a continued one
    assert not ll_env.step([1.0, 0.0, 0.0, 0.0])[4]["physics_error"]


def test_ll_step_before_the_first_reset_is_a_clear_error():
    from paper_repro.envs.low_level import LowLevelEnv

    env = LowLevelEnv()
    with pytest.raises(RuntimeError, match="call reset"):
        env.step([1.0, 0.0, 0.0, 0.0])
    env.close()


def test_ll_leaving_the_workspace_ends_the_episode(ll_env, monkeypatch):
    ll_env.reset(seed=0)
    monkeypatch.setattr(common, "WORKSPACE_Z_M", (3.99, 4.01))  # any heave leaves it
    for _ in range(10):
        obs, reward, terminated, truncated, info = ll_env.step([0.0, 0.0, 1.0, 0.0])
        if terminated:
            break
    assert terminated and info["out_of_workspace"] and not truncated
    with pytest.raises(RuntimeError, match="left the workspace"):
        ll_env.step([0.0, 0.0, 0.0, 0.0])
    monkeypatch.undo()
    ll_env.reset(seed=0)
