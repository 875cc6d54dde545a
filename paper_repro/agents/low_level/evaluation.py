"""The paper's low-level evaluation protocol: 20 goals, success within 20 cm and 11 degrees.

Goals are drawn from a fixed seed, uniformly in the 4x4x4 m cube around the start with a
uniform random yaw, exactly like the training goals. One episode per goal runs the full
10 s (100 steps) from rest at the start; a goal counts as reached when the vehicle *holds*
it at the end of the episode (final pose within the thresholds). The paper only says
"reached"; holding at the end is the stricter reading and the one a controller needs, so it
is the headline figure. Whether the goal was within the thresholds at *any* step is recorded
too (``success_any_step``) and is never lower.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from paper_repro.config import LowLevelEnvConfig
from paper_repro.envs.common import goal_errors

PROTOCOL_EPISODES = 20  # the paper's 20 tests


def protocol_goals(n: int = PROTOCOL_EPISODES, seed: int = 20_260, half_extent: float = 2.0) -> np.ndarray:
    """(n, 4) goals [x, y, z, yaw] relative to the start: position uniform in [-h, h]^3, yaw in [-pi, pi)."""
    if not isinstance(n, int) or n < 1:
        raise ValueError(f"n = {n!r} goals is not allowed: must be a positive integer")
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-half_extent, half_extent, (n, 3)), rng.uniform(-math.pi, math.pi, n)])


@dataclasses.dataclass(frozen=True)
class EpisodeRecord:
    """One evaluation episode: the goal, where the vehicle ended and how far off it was."""

    goal_index: int
    goal: tuple[float, float, float, float]  # x, y, z (m), yaw (rad), relative to the start
    final_pose: tuple[float, float, float, float]  # the same, at the episode's end
    final_position_error_m: float
    final_yaw_error_deg: float
    success: bool  # final pose within the thresholds (the headline figure)
    success_any_step: bool  # within the thresholds at some step
    first_success_step: int | None  # first step within the thresholds (None: never)
    min_position_error_m: float
    collision: bool
    path: tuple[tuple[float, float, float, float], ...] = ()  # per-step pose, if requested

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def run_episode(env, act: Callable[[Mapping[str, np.ndarray]], np.ndarray], goal: np.ndarray, goal_index: int = 0,
                success_distance_m: float = 0.2, success_yaw_deg: float = 11.0,
                keep_path: bool = False, seed: int | None = None) -> EpisodeRecord:
    """Drive one full episode toward ``goal`` with ``act`` (no early stop) and record the outcome.

    ``seed`` reseeds the env first, so an episode never depends on what the env did before."""
    obs, _ = env.reset(seed=seed, options={"goal": np.asarray(goal, dtype=np.float64)})
    yaw_limit = math.radians(success_yaw_deg)
    path, first, min_distance, collided = [], None, math.inf, False
    for step in range(1, env.config.max_episode_steps + 1):
        obs, _, terminated, truncated, info = env.step(act(obs))
        distance, yaw_error = goal_errors(obs["achieved_goal"], obs["desired_goal"])
        min_distance = min(min_distance, float(distance))
        collided = collided or bool(info.get("collision", False))
        if first is None and distance <= success_distance_m and yaw_error <= yaw_limit:
            first = step
        if keep_path:
            eta = obs["achieved_goal"]
            path.append((float(eta[0]), float(eta[1]), float(eta[2]), float(eta[5])))
        if terminated or truncated:
            break
    eta = obs["achieved_goal"].astype(np.float64)
    distance, yaw_error = goal_errors(eta, obs["desired_goal"])
    success = bool(distance <= success_distance_m and yaw_error <= yaw_limit)
    return EpisodeRecord(
        goal_index=goal_index,
        goal=tuple(float(v) for v in goal),
        final_pose=(float(eta[0]), float(eta[1]), float(eta[2]), float(eta[5])),
        final_position_error_m=float(distance),
        final_yaw_error_deg=float(math.degrees(yaw_error)),
        success=success,
        success_any_step=first is not None,
        first_success_step=first,
        min_position_error_m=min_distance,
        collision=collided,
        path=tuple(path),
    )


def evaluate(act: Callable[[Mapping[str, np.ndarray]], np.ndarray], goals: np.ndarray, env=None,
             env_config: LowLevelEnvConfig = LowLevelEnvConfig(), success_distance_m: float = 0.2,
             success_yaw_deg: float = 11.0, keep_path: bool = False, seed: int = 0) -> list[EpisodeRecord]:
    """One episode per goal with the controller function ``act``; episode i is reset with ``seed + i``;
    the env is made if not given, always with the paper's episodes (from rest, goal held:
    ``env_config.from_rest()``), whatever episodes the config trains on."""
    own_env = env is None
    if own_env:
        from paper_repro.envs.low_level import LowLevelEnv

        env = LowLevelEnv(env_config.from_rest())
    elif env.config.moving_start_probability > 0 or env.config.reissue_probability > 0:
        raise ValueError("evaluate() runs the paper's protocol from rest; pass an env made with "
                         "config.from_rest(), not a training env with moving starts or re-anchored goals")
    try:
        return [run_episode(env, act, goal, i, success_distance_m, success_yaw_deg, keep_path, seed + i)
                for i, goal in enumerate(np.asarray(goals, dtype=np.float64))]
    finally:
        if own_env:
            env.close()


def summarize(records: Sequence[EpisodeRecord]) -> dict[str, float | int]:
    """Successes out of n and the final-error statistics the table reports."""
    if not records:
        raise ValueError("no evaluation records to summarize")
    position = np.array([r.final_position_error_m for r in records])
    yaw = np.array([r.final_yaw_error_deg for r in records])
    return {
        "episodes": len(records),
        "successes": int(sum(r.success for r in records)),
        "successes_any_step": int(sum(r.success_any_step for r in records)),
        "success_rate": float(np.mean([r.success for r in records])),
        "success_any_step_rate": float(np.mean([r.success_any_step for r in records])),
        "mean_final_position_error_m": float(position.mean()),
        "max_final_position_error_m": float(position.max()),
        "mean_final_yaw_error_deg": float(yaw.mean()),
        "max_final_yaw_error_deg": float(yaw.max()),
        "collisions": int(sum(r.collision for r in records)),
    }
