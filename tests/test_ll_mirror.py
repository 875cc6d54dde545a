"""The LL controller's mirror symmetry: the physics is symmetric about the body's x-z plane, the
sign vectors say how the observation and the action reflect, and the deployed controller is
exactly equivariant (so a symmetric command flies straight), where the actor as trained is not."""

from __future__ import annotations

import numpy as np
import pytest

from paper_repro.agents.low_level import tracking
from paper_repro.config import DYNAMICS_PRESETS
from paper_repro.control import learned, resolve_controller
from paper_repro.envs.low_level import LowLevelEnv

M_IN = learned.mirror_vector()
M_OUT = np.asarray(learned.ACTION_MIRROR, np.float64)


def flat(obs) -> np.ndarray:
    return np.concatenate([np.ravel(obs[k]) for k in learned.OBSERVATION_KEYS]).astype(np.float64)


def test_the_mirror_vectors_match_the_observation_layout():
    env = LowLevelEnv()
    obs, _ = env.reset(seed=0)
    assert M_IN.shape == flat(obs).shape  # one sign per observed number
    assert set(np.unique(M_IN)) == {-1.0, 1.0} and set(M_OUT) == {-1.0, 1.0}
    env.close()


@pytest.mark.parametrize("dynamics", DYNAMICS_PRESETS)
def test_the_vehicle_reflected_in_its_x_z_plane_flies_the_reflected_path(dynamics):
    """Reflected goal, reflected thrusts -> reflected observations, step for step: the physics of
    each vehicle preset has the symmetry the controller assumes, and the sign vectors are the right ones."""
    rng = np.random.default_rng(3)
    goal = np.array([1.2, 0.7, -0.4, 0.9])
    actions = rng.uniform(-1.0, 1.0, (40, 4))
    envs = LowLevelEnv(dynamics=dynamics), LowLevelEnv(dynamics=dynamics)
    first, _ = envs[0].reset(seed=1, options={"goal": goal.tolist()})
    second, _ = envs[1].reset(seed=1, options={"goal": (goal * [1, -1, 1, -1]).tolist()})
    moved = 0.0
    for action in actions:
        np.testing.assert_allclose(flat(second), M_IN * flat(first), atol=1e-6)
        first, *_ = envs[0].step(action)
        second, *_ = envs[1].step(action * M_OUT)
        moved = max(moved, abs(float(first["observation"][1])), abs(float(first["observation"][5])))
    assert moved > 0.05  # it did move sideways and turn, so the check above was not trivial
    for env in envs:
        env.close()


@pytest.fixture(scope="module")
def controllers():
    if not learned.shipped_checkpoint_exists():
        pytest.skip(f"no shipped LL policy; {learned.HOW_TO_GET_ONE}")
    return learned.load_controller(), learned.load_controller(mirror=False)


def test_the_deployed_controller_is_exactly_equivariant_and_the_trained_actor_is_not(controllers):
    mirrored, as_trained = controllers
    rng = np.random.default_rng(0)
    inputs = rng.normal(0.0, 1.0, (64, M_IN.size)).astype(np.float32)
    np.testing.assert_allclose(mirrored.act_batch(inputs * M_IN), mirrored.act_batch(inputs) * M_OUT, atol=1e-6)
    gap = np.abs(as_trained.act_batch(inputs * M_IN) - as_trained.act_batch(inputs) * M_OUT).max()
    assert gap > 1e-3  # the trained actor is only nearly symmetric: the symmetrisation changes something
    # act() and act_batch() agree, and the symmetrised action is the tanh of the averaged means
    env = LowLevelEnv()
    obs, _ = env.reset(seed=2)
    x = flat(obs).astype(np.float32)
    means = np.arctanh(np.clip(as_trained.act_batch(np.stack([x, x * M_IN])), -1 + 1e-7, 1 - 1e-7))
    np.testing.assert_allclose(mirrored.act(obs), np.tanh(0.5 * (means[0] + M_OUT * means[1])), atol=1e-4)
    np.testing.assert_allclose(mirrored.act(obs), mirrored.act_batch(x[None])[0], atol=1e-6)
    env.close()
    assert resolve_controller("learned").mirror and not resolve_controller("learned_as_trained").mirror


def test_a_symmetric_command_re_issued_at_2_hz_flies_straight_with_the_deployed_controller(controllers):
    """The issue's first command, through HighLevel-v0: no heading change, no drift."""
    env = tracking.make_env(controllers[0])
    result = tracking.run_command(env, tracking.command("forward 1.9"))
    env.close()
    assert result["max_abs_yaw_deg"] < 0.01 and result["max_cross_track_m"] < 0.001
    assert result["progress_m"] > 5.0


def test_a_policy_with_another_input_size_cannot_be_mirrored():
    hidden = [(np.zeros((8, 10)), np.zeros(8))]
    head = (np.zeros((4, 8)), np.zeros(4))
    with pytest.raises(learned.CheckpointError, match="cannot be mirrored"):
        learned.LearnedController(hidden, head)
    assert learned.LearnedController(hidden, head, mirror=False).act_batch(np.zeros((1, 10))).shape == (1, 4)
