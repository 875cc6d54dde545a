"""``paper_repro/LowLevel-v0``: the paper's LL MDP for SAC + HER.

Open water, a goal pose drawn uniformly in a 4x4x4 m cube around the start with a random
yaw, 10 Hz thrust commands [Tx, Ty, Tz, Tpsi], sparse reward: -1 every step, +1 on
reaching the goal (within 0.2 m and 0.2 rad), i.e. 0 on success. Episodes never
terminate on success (that would bias HER's relabelled goals); they are truncated at
``max_episode_steps``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from paper_repro.config import LowLevelEnvConfig
from paper_repro.envs.common import (ComposerAdapter, check_options, goal_errors, ll_observation, ll_spaces,
                                     pose_option, validate_action)
from paper_repro.scenario import OPEN_WATER, Scenario
from paper_repro.sim.task import make_environment


class LowLevelEnv(ComposerAdapter):
    """Goal-conditioned pose reaching with the 8-thruster vehicle."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    RESET_OPTIONS = ("goal",)  # any other key is an error naming these

    def __init__(self, config: LowLevelEnvConfig = LowLevelEnvConfig(), scenario: Scenario = OPEN_WATER,
                 render_mode: str | None = None):
        self._check_render_mode(render_mode)
        self.config = config
        self._env = make_environment(scenario, config.sim)
        self._task = self._env.task
        self.observation_space = ll_spaces()
        self.action_space = spaces.Box(-1.0, 1.0, (4,), np.float32)
        self._goal = np.zeros(4)
        self._anchor = self._task.start_pose.copy()
        self._steps = 0
        self._last = None

    @property
    def goal(self) -> np.ndarray:
        """The current goal [x, y, z, yaw] relative to the start."""
        return self._goal.copy()

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        options = check_options(options, self.RESET_OPTIONS, type(self).__name__)  # before any reseeding
        start = self._task.start_pose[:3]
        goal = pose_option(options, "goal", 4, "[x, y, z, yaw]", start, offset=start) if "goal" in options else None
        self._seed(seed)
        if goal is not None:
            self._goal = goal
        else:
            h = self.config.goal_half_extent
            self._goal = np.concatenate([self.np_random.uniform(-h, h, 3), self.np_random.uniform(-np.pi, np.pi, 1)])
        timestep = self._env.reset()
        self._anchor = self._task.start_pose.copy()
        self._steps = 0
        obs = self._observe(timestep.observation)
        return obs, self._info(obs)

    def step(self, action):
        command = validate_action(action, self.action_space)
        timestep = self._env.step(command)
        self._steps += 1
        obs = self._observe(timestep.observation)
        info = self._info(obs)
        reward = 0.0 if info["is_success"] else -1.0  # = compute_reward(...) for this one transition
        truncated = self._steps >= self.config.max_episode_steps
        return obs, reward, False, truncated, info

    def compute_reward(self, achieved_goal, desired_goal, info) -> np.ndarray | float:
        """Vectorised sparse reward: 0 where the goal is reached, -1 elsewhere."""
        return self.is_success(achieved_goal, desired_goal).astype(np.float64) - 1.0

    def is_success(self, achieved_goal, desired_goal) -> np.ndarray:
        distance, yaw_error = goal_errors(achieved_goal, desired_goal)
        return (distance < self.config.success_distance) & (yaw_error < self.config.success_yaw)

    def _observe(self, raw: dict) -> dict[str, np.ndarray]:
        self._last = raw
        velocity = np.concatenate([raw["auv/body_velocity"], raw["auv/angular_velocity"]])
        return ll_observation(raw["auv/pose"], velocity, raw["auv/linear_acceleration"], self._anchor, self._goal)

    def _info(self, obs) -> dict[str, Any]:
        distance, yaw_error = goal_errors(obs["achieved_goal"], obs["desired_goal"])
        success = distance < self.config.success_distance and yaw_error < self.config.success_yaw
        return {
            "is_success": bool(success),
            "position_error": float(distance),
            "yaw_error": float(yaw_error),
            "collision": self._task.collided,
            "pose": self._task.auv.world_pose(self._env.physics),
        }

