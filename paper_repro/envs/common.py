"""Pieces shared by the LL and HL adapters: action checks and the LL observation."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from paper_repro.geometry import relative_pose, wrap_angle

LL_OBSERVATION_SIZE = 15  # eta (6), nu (6), linear acceleration (3)
GOAL_SIZE = 12  # [eta, nu]


class ComposerAdapter(gym.Env):
    """What both adapters share: a composer env in ``self._env``, seeding, render, close."""

    metadata = {"render_modes": ["rgb_array"]}

    def _check_render_mode(self, render_mode: str | None) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode {render_mode!r} is not allowed; allowed: None, 'rgb_array'")
        self.render_mode = render_mode

    @property
    def physics(self):
        return self._env.physics

    def _seed(self, seed: int | None) -> None:
        """Seed gymnasium's np_random (goals) and composer's random state (sensor noise)."""
        super().reset(seed=seed)
        if seed is not None:
            self._env.random_state.seed(seed)

    def render(self):
        """The forward camera (with fog) when ``render_mode="rgb_array"``."""
        if self.render_mode == "rgb_array":
            return self._env.task.read_camera(self._env.physics)
        return None

    def close(self):
        self._env.close()


def validate_action(action, space: spaces.Box) -> np.ndarray:
    """Check shape and finiteness (clear errors), then clip into the box."""
    array = np.asarray(action, dtype=np.float64)
    if array.shape != space.shape:
        raise ValueError(f"action has shape {array.shape}; expected {space.shape} within [{space.low}, {space.high}]")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"action {array.tolist()} contains NaN or inf; every entry must be a finite number")
    return np.clip(array, space.low, space.high)


def ll_spaces() -> spaces.Dict:
    """The LL observation space in SB3-HER's Dict layout."""
    box = lambda n: spaces.Box(-np.inf, np.inf, (n,), np.float32)  # noqa: E731
    return spaces.Dict(
        {"observation": box(LL_OBSERVATION_SIZE), "achieved_goal": box(GOAL_SIZE), "desired_goal": box(GOAL_SIZE)}
    )


def ll_observation(pose: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray,
                   anchor: np.ndarray, goal: np.ndarray) -> dict[str, np.ndarray]:
    """The paper's s_LL, relative to ``anchor`` (the episode start, or the HL step's pose).

    ``goal`` is [x, y, z, yaw] in the anchor's heading frame; the desired twist is zero.
    """
    eta = relative_pose(pose, anchor)
    achieved = np.concatenate([eta, velocity])
    desired = np.concatenate([goal[:3], [0.0, 0.0], goal[3:4], np.zeros(6)])
    return {
        "observation": np.concatenate([eta, velocity, acceleration]).astype(np.float32),
        "achieved_goal": achieved.astype(np.float32),
        "desired_goal": desired.astype(np.float32),
    }


def goal_errors(achieved_goal: np.ndarray, desired_goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position distance (m) and absolute yaw error (rad), batched over leading axes."""
    achieved_goal = np.asarray(achieved_goal, dtype=np.float64)
    desired_goal = np.asarray(desired_goal, dtype=np.float64)
    distance = np.linalg.norm(achieved_goal[..., :3] - desired_goal[..., :3], axis=-1)
    yaw_error = np.abs(wrap_angle(achieved_goal[..., 5] - desired_goal[..., 5]))
    return distance, yaw_error
