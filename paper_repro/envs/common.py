"""Pieces shared by the LL and HL adapters: input checks, seeding, the workspace, the LL observation.

Inputs are checked before they touch the simulator, with errors that name the input and what is
allowed: ``reset`` options (unknown keys are errors; bools and strings are not numbers; goals and
start poses finite and inside the workspace), actions (real numbers of the box's shape), seeds
(any non-negative integer, via ``numpy.random.SeedSequence``). Outputs are checked too, like SB3's
``VecCheckNan``: observations and rewards must be finite (``PAPER_REPRO_CHECK_FINITE=0`` turns
the check off; it is on by default and in the tests).
"""

from __future__ import annotations

import os
from typing import Any, Iterable, Mapping

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from paper_repro.geometry import relative_pose, wrap_angle

LL_OBSERVATION_SIZE = 15  # eta (6), nu (6), linear acceleration (3)
GOAL_SIZE = 12  # [eta, nu]

# The workspace: a box around the scenario's start (world frame, metres). Every goal and start
# pose must lie in it; a vehicle leaving it (e.g. rising far above the scene) ends the episode.
WORKSPACE_HALF_WIDTH_M = 60.0  # |x - x_start| and |y - y_start|; the farthest goal area is 25 m away
WORKSPACE_Z_M = (-5.0, 40.0)  # world z (the seafloor is z = 0; the training depth is 2 m above it)
CHECK_FINITE_ENV_VAR = "PAPER_REPRO_CHECK_FINITE"
MAX_SEED_FOR_LEGACY = 2**32  # seeds below this seed the composer RandomState directly, as before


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
        """Seed gymnasium's np_random (goals) and composer's random state (sensor noise).

        Any non-negative integer: checked first, so a bad seed reseeds nothing. Seeds below 2**32
        seed the composer RandomState directly (the shipped results were made so); larger ones
        through ``SeedSequence`` words, which ``RandomState`` accepts at any size.
        """
        if seed is None:
            super().reset(seed=None)
            return
        if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed {seed!r} is not allowed: use a non-negative integer (any size) or None")
        seed = int(seed)
        noise_seed = seed if seed < MAX_SEED_FOR_LEGACY else np.random.SeedSequence(seed).generate_state(4)
        super().reset(seed=seed)
        self._env.random_state.seed(noise_seed)

    def render(self):
        """The forward camera (with fog) when ``render_mode="rgb_array"``."""
        if self.render_mode == "rgb_array":
            return self._env.task.read_camera(self._env.physics)
        return None

    def close(self):
        """Free the simulation; a second call does nothing (gymnasium allows close() more than once)."""
        if not getattr(self, "_closed", False):
            self._closed = True
            self._env.close()


def with_water(sim, dynamics: str | None = None, current: Iterable[float] | None = None):
    """A SimConfig with the envs' ``dynamics=`` and ``current=`` keywords applied (None keeps the
    config's); SimConfig checks both and names a bad value."""
    import dataclasses

    if dynamics is not None:
        sim = dataclasses.replace(sim, dynamics=dynamics)
    if isinstance(current, (str, bytes)):
        raise ValueError(f"current = {current!r} is not allowed: use 3 numbers [x, y, z] (m/s, world frame) or None")
    if current is not None:
        values = tuple(current) if isinstance(current, (list, tuple, np.ndarray)) else current
        sim = dataclasses.replace(sim, current=values)
    return sim


def real_array(value: Any, what: str) -> np.ndarray:
    """``value`` as float64, refusing what only looks numeric: bools, strings, None, objects."""
    raw = np.asarray(value)
    mixed_bool = isinstance(value, (list, tuple)) and any(isinstance(v, (bool, np.bool_)) for v in value)
    if raw.dtype.kind not in "iuf" or mixed_bool:  # [0, 0, True, 0] becomes an int array: look at the items
        kind = "bools" if raw.dtype.kind == "b" or mixed_bool else "text or objects"
        raise ValueError(f"{what} = {value!r} must be real numbers, not {kind}")
    return raw.astype(np.float64)


def check_options(options: Mapping[str, Any] | None, allowed: Iterable[str], env: str) -> dict[str, Any]:
    """The ``reset`` options as a dict; an unknown key (a typo such as ``"gaol"``) is an error."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"{env}.reset options must be a dict, not {type(options).__name__}")
    allowed = tuple(allowed)
    unknown = sorted(str(k) for k in options if k not in allowed)
    if unknown:
        raise ValueError(f"{env}.reset: unknown option(s) {', '.join(map(repr, unknown))}; "
                         f"allowed: {', '.join(map(repr, allowed))}")
    return dict(options)


def in_workspace(position: np.ndarray, start: Iterable[float]) -> bool:
    """Whether a world position lies in the workspace box around ``start``."""
    x0, y0, _ = tuple(start)
    x, y, z = (float(v) for v in position[:3])
    return (abs(x - x0) <= WORKSPACE_HALF_WIDTH_M and abs(y - y0) <= WORKSPACE_HALF_WIDTH_M
            and WORKSPACE_Z_M[0] <= z <= WORKSPACE_Z_M[1])


def pose_option(options: Mapping[str, Any], key: str, length: int, layout: str, start: Iterable[float],
                offset: Iterable[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """``options[key]``: ``length`` finite real numbers whose position (+ ``offset``: the start, for
    goals given relative to it) lies in the workspace."""
    value = real_array(options[key], f"options[{key!r}]")
    if value.shape != (length,) or not np.all(np.isfinite(value)):
        raise ValueError(f"options[{key!r}] = {options[key]!r} must be {length} finite numbers {layout}")
    if not in_workspace(value[:3] + np.asarray(tuple(offset)), start):
        raise ValueError(f"options[{key!r}] = {options[key]!r} is outside the workspace: within "
                         f"{WORKSPACE_HALF_WIDTH_M:g} m of the start in x and y, world z in {list(WORKSPACE_Z_M)}")
    return value


def check_finite_enabled() -> bool:
    return os.environ.get(CHECK_FINITE_ENV_VAR, "1").strip() not in ("0", "false", "no", "off")


def check_finite(observation: Mapping[str, np.ndarray], reward: float | None = None) -> None:
    """Like SB3's ``VecCheckNan``: refuse a NaN/inf observation entry or reward, naming it."""
    if not check_finite_enabled():
        return
    for key, value in observation.items():
        array = np.asarray(value)
        if array.dtype.kind == "f" and not np.all(np.isfinite(array)):
            raise FloatingPointError(f"observation[{key!r}] holds NaN/inf: the simulation diverged "
                                     f"(set {CHECK_FINITE_ENV_VAR}=0 to skip this check)")
    if reward is not None and not np.isfinite(reward):
        raise FloatingPointError(f"reward {reward} is not finite (set {CHECK_FINITE_ENV_VAR}=0 to skip this check)")


def validate_action(action, space: spaces.Box) -> np.ndarray:
    """Check type, shape and finiteness (clear errors), then clip into the box."""
    array = real_array(action, "action")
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
