"""The HL env's subgoal frame (HighLevelEnvConfig.subgoal_reference): depth and heading held between
subgoals, within a band of the measured ones; kit v1's frame, the measured pose; who uses which."""

import dataclasses
import math

import numpy as np
import pytest

from paper_repro.agents.high_level import evaluate
from paper_repro.agents.high_level.policy import HLPolicy
from paper_repro.agents.high_level.train import DemoError, check_demo_frame
from paper_repro.agents.low_level import tracking
from paper_repro.config import ConfigError, DemoConfig, HighLevelEnvConfig
from paper_repro.demos.expert import ScriptedExpert
from paper_repro.envs.high_level import HighLevelEnv
from paper_repro.geometry import wrap_angle
from paper_repro.scenario import TRAINING

START = [0.0, 20.0, 2.0, 0.3]  # open water, a heading that is not 0


def _env(frame: str) -> HighLevelEnv:
    return HighLevelEnv(dataclasses.replace(HighLevelEnvConfig(), subgoal_reference=frame), controller="pd")


def _reset(env):
    return env.reset(seed=3, options={"start_pose": START, "goal": [25.0, 20.0, 2.0]})


def test_the_default_frame_is_held_and_bad_frames_are_refused():
    assert HighLevelEnvConfig().subgoal_reference == "held"
    with pytest.raises(ConfigError, match="subgoal_reference.*'held', 'pose'"):
        HighLevelEnvConfig(subgoal_reference="body")
    with pytest.raises(ConfigError, match="hold_band"):
        HighLevelEnvConfig(hold_band=(0.2, -0.1))


def test_held_frame_is_the_measured_position_at_the_last_targets_depth_and_heading():
    env = _env("held")
    _, info = _reset(env)
    np.testing.assert_allclose(info["subgoal_frame"], info["pose"], atol=1e-9)  # at reset: the start
    _, _, _, _, info = env.step(np.array([1.0, 0.0, 0.1, 0.1], np.float32))
    frame, pose = info["subgoal_frame"], info["pose"]
    assert abs(pose[2] - 2.1) < 0.2 and abs(wrap_angle(pose[5] - 0.4)) < 0.2  # PD got near: no clamp
    np.testing.assert_allclose(frame[:2], pose[:2], atol=1e-9)  # the measured position
    assert frame[2] == pytest.approx(2.1, abs=1e-6)  # the previous subgoal's depth
    assert frame[5] == pytest.approx(START[3] + 0.1, abs=1e-6)  # and heading, not the measured ones
    assert abs(pose[2] - frame[2]) > 1e-4 or abs(pose[5] - frame[5]) > 1e-4  # PD has not got exactly there
    env.close()


def test_held_frame_stays_within_the_band_of_the_measured_pose():
    env = _env("held")
    _reset(env)
    for _ in range(2):  # targets the vehicle cannot reach in 0.5 s: a half turn and 1.9 m up
        _, _, _, _, info = env.step(np.array([0.0, 0.0, 1.9, math.pi], np.float32))
    frame, pose = info["subgoal_frame"], info["pose"]
    band_z, band_yaw = env.config.hold_band
    assert frame[2] - pose[2] == pytest.approx(band_z, abs=1e-9)
    assert wrap_angle(frame[5] - pose[5]) == pytest.approx(band_yaw, abs=1e-9)
    env.close()


@pytest.mark.parametrize("dpsi", [2.9, 3.1, -3.1])
def test_a_turn_near_half_a_turn_keeps_turning_the_way_it_is_issued(dpsi):
    """The held heading plus a subgoal's turn must not pass half a turn, or the LL (which sees the
    goal's yaw wrapped) flies the other way round and the vehicle swings back and forth."""
    env = _env("held")
    try:
        _reset(env)
        yaws = [START[3]]
        for _ in range(8):
            yaws.append(env.step(np.array([0.0, 0.0, 0.0, dpsi], np.float32))[4]["pose"][5])
        turned = np.diff(np.unwrap(yaws)) * np.sign(dpsi)
        assert np.all(turned > 0.5), turned  # every HL step turns on, the way the subgoal says
    finally:
        env.close()


def test_pose_frame_is_the_measured_pose():
    env = _env("pose")
    _reset(env)
    _, _, _, _, info = env.step(np.array([1.0, 0.0, 0.1, 0.1], np.float32))
    np.testing.assert_allclose(info["subgoal_frame"], info["pose"], atol=1e-9)
    env.close()


def test_the_held_frame_keeps_the_shipped_ll_at_depth_and_heading():
    """Re-anchored at the measured pose the shipped LL sinks at speed (within its 0.2 m tolerance per
    subgoal, adding up); with the depth and heading held it does not, and the oblique command keeps
    its heading (issue 13's targets)."""
    results = {}
    for frame in ("held", "pose"):
        env = tracking.make_env("learned", subgoal_reference=frame)
        results[frame] = {name: tracking.run_command(env, tracking.command(name))
                          for name in ("forward 1.9", "oblique 1.9, 0.8")}
        env.close()
    assert results["pose"]["forward 1.9"]["max_depth_error_m"] > 0.5
    assert results["held"]["forward 1.9"]["max_depth_error_m"] < 0.2
    assert results["held"]["oblique 1.9, 0.8"]["max_abs_yaw_deg"] <= tracking.MAX_YAW_DEG
    assert results["pose"]["oblique 1.9, 0.8"]["max_abs_yaw_deg"] > tracking.MAX_YAW_DEG


def test_the_expert_acts_in_the_envs_subgoal_frame():
    expert = ScriptedExpert(TRAINING, DemoConfig().expert)
    pose = np.array([*TRAINING.start_position, 0.0, 0.0, 0.0])
    goal = np.array([*TRAINING.goal_area("near_cube").center, 0.0, 0.0, 0.0])
    frame = pose.copy()
    frame[2], frame[5] = pose[2] - 0.1, 0.15
    in_frame = expert.act(None, {"pose": pose, "goal": goal, "subgoal_frame": frame})
    expected = expert.action(frame, goal)  # its position is the true pose's (equal here)
    np.testing.assert_allclose(in_frame, expected)
    assert not np.allclose(in_frame, expert.action(pose, goal))
    np.testing.assert_allclose(expert.act(None, {"pose": pose, "goal": goal}), expert.action(pose, goal))


def test_training_refuses_demos_recorded_in_another_frame():
    check_demo_frame({"subgoal_references": ["held"], "path": "d"}, "held")
    with pytest.raises(DemoError, match="subgoal_reference 'pose'.*uses 'held'.*--overwrite"):
        check_demo_frame({"subgoal_references": ["pose"], "path": "d"}, "held")
    with pytest.raises(DemoError, match="'held' and 'pose'"):
        check_demo_frame({"subgoal_references": ["held", "pose"], "path": "d"}, "held")


class _Trained:
    """A stand-in for a loaded HL policy: its header says which frame it learned in."""

    def __init__(self, metadata):
        self.metadata = metadata

    subgoal_reference = HLPolicy.subgoal_reference
    env_config = HLPolicy.env_config

    def act(self, observation, info=None):
        return np.zeros(4, np.float32)


def test_a_policy_is_evaluated_in_the_frame_it_was_trained_in():
    old, new = _Trained({}), _Trained({"subgoal_reference": "held"})
    assert old.subgoal_reference == "pose" and new.subgoal_reference == "held"  # before the choice: v1's
    assert old.env_config(HighLevelEnvConfig(scenario="randomised")) == HighLevelEnvConfig(
        scenario="randomised", subgoal_reference="pose")
    env = _env("held")
    with pytest.raises(ValueError, match="subgoal_reference 'held'.*trained with 'pose'"):
        evaluate.evaluate(old, ["near_cube"], 1, seed=0, env=env, progress=False)
    records = evaluate.evaluate(new, ["near_cube"], 1, seed=0, env=env, progress=False)
    assert len(records) == 1
    env.close()


def test_the_hl_state_shows_the_subgoal_frame_and_is_zero_there_in_the_pose_frame():
    for frame_name in ("held", "pose"):
        env = _env(frame_name)
        _reset(env)
        for _ in range(2):
            obs, _, _, _, info = env.step(np.array([0.0, 0.0, 1.9, math.pi], np.float32))
        frame, pose, tail = info["subgoal_frame"], info["pose"], obs["state"][15:]
        assert tail[[0, 1, 3, 4]].tolist() == [0.0, 0.0, 0.0, 0.0]
        assert tail[2] == pytest.approx(frame[2] - pose[2], abs=1e-6)
        assert tail[5] == pytest.approx(wrap_angle(frame[5] - pose[5]), abs=1e-6)
        if frame_name == "pose":
            assert not np.any(tail)  # exactly kit v1's zeros: policies trained before see what they saw
        else:
            assert abs(tail[2]) > 0.1 and abs(tail[5]) > 0.1  # the clamped reference, visible
        env.close()
