"""Gymnasium adapters: API compliance, seeding, bad actions, rewards, collisions, success."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import paper_repro  # noqa: F401  (registers the envs)
from paper_repro.config import ConfigError, HighLevelEnvConfig, LowLevelEnvConfig
from paper_repro.envs.high_level import HighLevelEnv
from paper_repro.envs.low_level import LowLevelEnv


@pytest.fixture(scope="module")
def ll_env():
    return LowLevelEnv()


@pytest.fixture(scope="module")
def hl_env():
    return HighLevelEnv(controller="pd")


def _rollout(env, seed, actions):
    obs, _ = env.reset(seed=seed)
    trace = [obs]
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        trace.append((obs, reward))
        if terminated or truncated:
            break
    return trace


def _equal(a, b):
    if isinstance(a, dict):
        return all(_equal(a[k], b[k]) for k in a)
    if isinstance(a, tuple):
        return all(_equal(x, y) for x, y in zip(a, b))
    return np.array_equal(np.asarray(a), np.asarray(b))


def test_both_envs_are_registered():
    assert "paper_repro/LowLevel-v0" in gym.registry and "paper_repro/HighLevel-v0" in gym.registry
    env = gym.make("paper_repro/LowLevel-v0")
    assert env.observation_space["observation"].shape == (15,)
    env.close()


def test_low_level_passes_env_checker(ll_env):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the checker warns about unbounded Box spaces
        check_env(ll_env, skip_render_check=True)


def test_high_level_passes_env_checker(hl_env):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(hl_env, skip_render_check=True)


def test_low_level_observation_layout(ll_env):
    obs, info = ll_env.reset(seed=3)
    assert obs["observation"].shape == (15,) and obs["achieved_goal"].shape == (12,)
    goal = ll_env.goal_in_anchor
    assert np.all(np.abs(goal[:3]) <= 2.0) and abs(goal[3]) <= np.pi
    assert np.allclose(obs["desired_goal"][[0, 1, 2, 5]], goal, atol=1e-6)
    assert np.allclose(obs["desired_goal"][6:], 0.0)  # desired twist is zero
    assert np.allclose(obs["achieved_goal"][:3], 0.0, atol=1e-6)  # at the start


def test_seeding_repeats_episodes_exactly(ll_env, hl_env):
    rng = np.random.default_rng(0)
    ll_actions = rng.uniform(-1, 1, (30, 4)).astype(np.float32)
    assert all(_equal(a, b) for a, b in zip(_rollout(ll_env, 7, ll_actions), _rollout(ll_env, 7, ll_actions)))
    other = _rollout(ll_env, 8, ll_actions)
    assert not np.array_equal(other[0]["desired_goal"], _rollout(ll_env, 7, ll_actions)[0]["desired_goal"])
    hl_actions = [np.array([1.5, 0.2, 0.0, 0.1], np.float32)] * 4
    first, second = _rollout(hl_env, 5, hl_actions), _rollout(hl_env, 5, hl_actions)
    assert all(_equal(a, b) for a, b in zip(first, second))


def test_seeding_repeats_noise_too():
    env = HighLevelEnv(controller="pd", noise="paper")
    actions = [np.array([1.0, 0.0, 0.0, 0.0], np.float32)] * 3
    first, second = _rollout(env, 11, actions), _rollout(env, 11, actions)
    assert all(_equal(a, b) for a, b in zip(first, second))
    clean = HighLevelEnv(controller="pd")
    noisy_state = first[-1][0]["state"]
    clean_state = _rollout(clean, 11, actions)[-1][0]["state"]
    assert not np.allclose(noisy_state, clean_state)
    assert not np.array_equal(first[-1][0]["sonar"], _rollout(clean, 11, actions)[-1][0]["sonar"])


@pytest.mark.parametrize("bad, message", [
    (np.zeros(3), "shape"), (np.array([0.0, np.nan, 0.0, 0.0]), "NaN"), (np.array([0, 0, np.inf, 0]), "NaN or inf")])
def test_bad_actions_are_rejected(ll_env, hl_env, bad, message):
    ll_env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        ll_env.step(bad)
    hl_env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        hl_env.step(bad)


def test_out_of_range_actions_are_clipped(hl_env):
    hl_env.reset(seed=0)
    _, _, _, _, info = hl_env.step(np.array([9.0, -9.0, 0.0, 7.0]))
    assert np.allclose(info["subgoal"], [1.9, -1.9, 0.0, np.pi], atol=1e-6)


def test_sparse_reward_is_vectorised(ll_env):
    achieved = np.zeros((3, 12))
    desired = np.zeros((3, 12))
    desired[1, 0] = 0.5  # 0.5 m away
    desired[2, 5] = 0.5  # 0.5 rad off
    reward = ll_env.compute_reward(achieved, desired, [{}] * 3)
    assert reward.shape == (3,) and list(reward) == [0.0, -1.0, -1.0]


def test_low_level_goal_is_reachable_and_rewarded(ll_env):
    from paper_repro.control import PDController

    obs, _ = ll_env.reset(options={"goal": [1.0, -1.0, 0.5, 1.0]})
    pd = PDController()
    rewards = []
    for _ in range(100):
        obs, reward, terminated, truncated, info = ll_env.step(pd.act(obs))
        rewards.append(reward)
        assert not terminated
    assert truncated and info["is_success"] and rewards[-1] == 0.0 and rewards[0] == -1.0


def test_collision_ends_the_episode_with_a_penalty(hl_env):
    hl_env.reset(seed=0, options={"goal_area": "behind_cone"})
    info, reward, terminated = {}, 0.0, False
    for _ in range(40):  # straight ahead into the cone
        _, reward, terminated, _, info = hl_env.step(np.array([1.9, 0.0, 0.0, 0.0]))
        if terminated:
            break
    assert terminated and info["collision"] and info["collision_with"] == "cone"
    cfg = hl_env.config
    assert reward < -cfg.reward_scale * cfg.collision_penalty * 0.9


def test_reaching_the_goal_area_succeeds(hl_env):
    obs, info = hl_env.reset(seed=0, options={"goal": [3.0, 0.5, 2.0]})
    for _ in range(20):
        g = obs["state"][9:12]
        action = np.array([*np.clip(g, -1.9, 1.9), np.arctan2(g[1], g[0])], np.float32)
        obs, reward, terminated, truncated, info = hl_env.step(action)
        if terminated:
            break
    assert terminated and info["is_success"] and not info["collision"]
    assert info["distance"] < hl_env.config.success_radius
    assert info["ll_poses"].shape == (hl_env.config.ll_steps_per_hl_step, 6)  # 10 Hz poses within the step
    assert np.allclose(info["ll_poses"][-1], info["pose"])


def test_state_holds_goal_relative_to_body(hl_env):
    obs, info = hl_env.reset(seed=0, options={"goal": [5.0, 2.0, 2.5]})
    state = obs["state"]
    assert state.shape == (21,)
    assert np.allclose(state[9:12], [5.0, 2.0, 0.5], atol=1e-5)  # start at (0, 0, 2), yaw 0
    assert np.isclose(state[14], np.arctan2(2.0, 5.0), atol=1e-5)  # goal heading = bearing
    assert np.allclose(state[15:], 0.0)


def test_hl_observation_images(hl_env):
    obs, _ = hl_env.reset(seed=0)
    assert obs["camera"].dtype == np.uint8 and obs["camera"].shape == (84, 84, 3)
    assert obs["sonar"].shape == (100, 100, 3)
    assert np.array_equal(obs["sonar"][..., 0], obs["sonar"][..., 2])  # reset: the first frame thrice
    obs, *_ = hl_env.step(np.array([1.9, 0, 0, 0], np.float32))
    obs, *_ = hl_env.step(np.array([1.9, 0, 0, 0], np.float32))
    assert not np.array_equal(obs["sonar"][..., 0], obs["sonar"][..., 2])  # a moving stack


def test_bad_configuration_is_a_clear_error():
    with pytest.raises(ConfigError, match="LowLevelEnvConfig.success_distance = 0"):
        LowLevelEnvConfig(success_distance=0)
    with pytest.raises(ConfigError, match=r"HighLevelEnvConfig.goal_areas = \(\) is not allowed: must be a non-empty"):
        HighLevelEnvConfig(goal_areas=())
    with pytest.raises(ValueError, match="goal area 'nowhere'"):
        HighLevelEnv(HighLevelEnvConfig(goal_areas=("nowhere",)), controller="pd")
    with pytest.raises(ValueError, match="controller 'magic'"):
        HighLevelEnv(controller="magic")
