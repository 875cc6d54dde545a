"""The LL tracking protocol: a LL controller under the HL's use, through ``paper_repro/HighLevel-v0``.

The paper's 20-goal test starts every episode from rest and holds one goal for 10 s. The HL
policy uses the LL differently: every 0.5 s it re-issues a body-frame subgoal from wherever the
vehicle is, at whatever speed it has. This protocol measures exactly that use, for any
controller, on the same commands (the PD controller is the reference):

* **Commands** (:data:`COMMANDS`): sequences of subgoals [dx, dy, dz, dpsi] re-issued every HL
  step (2 Hz) for ``hl_steps`` steps from :data:`TRACKING_START` (open water beside the training
  scene), with no heading change, so the ideal path is the straight line from the start along
  the mean commanded direction. Reported: the largest heading excursion, the progress along
  that line, the largest cross-track drift, the path length and path length / displacement, and
  the largest depth error against the commanded depth (the start's plus the dz issued so far).
* **RRT\\* paths** (:func:`track_path`): the subgoal each HL step is the point ``lookahead`` m
  ahead on an RRT* path, in the body frame, with the heading turned along the path, as a
  carrot-following HL would command. Reported: mean and largest cross-track error from the
  path, mean heading error against the path tangent, the largest depth change (the carrot keeps
  the depth), the path flown and the time to the end.

Positions are the true (noise-free) 10 Hz poses of ``info["ll_poses"]``; lengths are 2D, as in
the trajectory-length table.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Sequence

import numpy as np

from paper_repro.geometry import wrap_angle, yaw_rotation

TRACKING_START = (0.0, 20.0, 2.0, 0.0)  # x, y, z, yaw: open water 8 m beside the training scene's obstacles


@dataclasses.dataclass(frozen=True)
class Command:
    """A subgoal sequence re-issued at 2 Hz (cycled if shorter than ``hl_steps``); no heading change."""

    name: str
    subgoals: tuple[tuple[float, float, float, float], ...]
    hl_steps: int = 16  # 8 s
    description: str = ""

    def __post_init__(self) -> None:
        if not self.subgoals:
            raise ValueError(f"command {self.name!r}: subgoals is empty; give at least one [dx, dy, dz, dpsi]")
        for subgoal in self.subgoals:
            values = np.asarray(subgoal, dtype=np.float64) if _numeric(subgoal) else None
            if values is None or values.shape != (4,) or not np.all(np.isfinite(values)):
                raise ValueError(f"command {self.name!r}: subgoal {subgoal!r} is not allowed; each is 4 finite numbers "
                                 "[dx, dy, dz, dpsi]")
        if isinstance(self.hl_steps, bool) or not isinstance(self.hl_steps, (int, np.integer)) or self.hl_steps < 1:
            raise ValueError(f"command {self.name!r}: hl_steps = {self.hl_steps!r} is not allowed; use a whole "
                             "number >= 1")

    def subgoal(self, step: int) -> np.ndarray:
        return np.asarray(self.subgoals[step % len(self.subgoals)], dtype=np.float64)

    def direction(self) -> float:
        """The mean commanded direction (rad, in the start's heading frame): the ideal path's bearing."""
        mean = np.mean([self.subgoal(k)[:2] for k in range(self.hl_steps)], axis=0)
        return float(math.atan2(mean[1], mean[0]))


def _numeric(values) -> bool:
    """A flat sequence of real numbers (no bools, no strings)."""
    return isinstance(values, (tuple, list, np.ndarray)) and all(
        isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_)) for v in values)


COMMANDS = (
    Command("forward 1.9", ((1.9, 0.0, 0.0, 0.0),), description="the subgoal bound straight ahead"),
    Command("forward 1.0", ((1.0, 0.0, 0.0, 0.0),), description="a short subgoal straight ahead"),
    Command("oblique 1.9, 0.8", ((1.9, 0.8, 0.0, 0.0),), description="ahead and to the left, heading kept"),
    Command("zigzag", ((1.5, 0.6, 0.0, 0.0), (1.5, -0.6, 0.0, 0.0)), description="lateral sign flips every step"),
    Command("speed change", ((1.9, 0.0, 0.0, 0.0),) * 4 + ((0.6, 0.0, 0.0, 0.0),) * 4,
            description="fast for 2 s, slow for 2 s"),
    Command("depth change", ((1.5, 0.0, 0.4, 0.0),) * 3 + ((1.5, 0.0, -0.4, 0.0),) * 3,
            description="up for 1.5 s, down for 1.5 s"),
)
COMMAND_NAMES = tuple(c.name for c in COMMANDS)


def command(name: str) -> Command:
    for c in COMMANDS:
        if c.name == name:
            return c
    raise ValueError(f"tracking command {name!r} is not known; allowed: {', '.join(COMMAND_NAMES)}")


def make_env(controller: Any, max_episode_steps: int = 400, dynamics: str | None = None,
             subgoal_reference: str | None = None):
    """The HL env with a LL controller (``subgoal_reference``: the env's frame, None: its default);
    the goal is set far away so no episode ends on success."""
    from paper_repro.config import HighLevelEnvConfig
    from paper_repro.envs.high_level import HighLevelEnv

    config = dataclasses.replace(HighLevelEnvConfig(), max_episode_steps=max_episode_steps)
    if subgoal_reference is not None:
        config = dataclasses.replace(config, subgoal_reference=subgoal_reference)
    return HighLevelEnv(config, controller=controller, dynamics=dynamics)


def _far_goal(start: np.ndarray, bearing: float) -> list[float]:
    return [start[0] + 30.0 * math.cos(bearing), start[1] + 30.0 * math.sin(bearing), start[2]]  # beyond 8 s of travel


def run_command(env, cmd: Command, start: Sequence[float] = TRACKING_START, seed: int = 0) -> dict[str, Any]:
    """Fly one command; the poses (10 Hz) and the straight-line metrics."""
    if not _numeric(start) or len(start) != 4 or not np.all(np.isfinite(np.asarray(start, dtype=np.float64))):
        raise ValueError(f"start = {start!r} is not allowed: use 4 finite numbers [x, y, z, yaw]")
    start = np.asarray(start, dtype=np.float64)
    bearing = start[3] + cmd.direction()
    goal = _far_goal(start, bearing)
    try:
        _, info = env.reset(seed=seed, options={"start_pose": start.tolist(), "goal": goal})
    except ValueError as error:
        raise ValueError(f"start = {start.tolist()} is not allowed for command {cmd.name!r}: the run puts its goal "
                         f"30 m along the command's bearing, at {np.round(goal, 2).tolist()}, and the env says: "
                         f"{error}") from None
    poses, depths = [np.asarray(info["pose"])], [start[2]]  # depths: the commanded depth at each pose
    commanded_dz = 0.0
    for k in range(cmd.hl_steps):
        _, _, terminated, truncated, info = env.step(cmd.subgoal(k).astype(np.float32))
        commanded_dz += cmd.subgoal(k)[2]
        poses.extend(np.asarray(p) for p in info["ll_poses"])
        depths.extend([start[2] + commanded_dz] * len(info["ll_poses"]))
        if terminated or truncated:
            break
    poses = np.array(poses)
    return {"command": cmd.name, "collided": bool(info["collision"]), **line_metrics(poses, start, bearing),
            "max_depth_error_m": float(np.max(np.abs(poses[:, 2] - np.array(depths)))), "poses": poses}


def line_metrics(poses: np.ndarray, start: np.ndarray, bearing: float) -> dict[str, float]:
    """Heading excursion, progress, cross-track drift, course and straightness against the ideal line.

    The course error separates the two ways to drift off the line: a straight run at the wrong
    angle (path / displacement ~1, course error = the drift's angle) and a curving one."""
    xy = poses[:, :2] - start[:2]
    along = np.array([math.cos(bearing), math.sin(bearing)])
    across = np.array([-along[1], along[0]])
    length = float(np.sum(np.linalg.norm(np.diff(poses[:, :2], axis=0), axis=1)))
    displacement = float(np.linalg.norm(xy[-1]))
    # The start yaw on the first pose's branch: a start yaw of 2 pi is one of 0.
    start_yaw = start[3] if abs(start[3] - poses[0, 5]) <= math.pi else poses[0, 5] + wrap_angle(start[3] - poses[0, 5])
    return {
        # Unwrapped: a vehicle that spins round once reads 360 deg, not 0.
        "max_abs_yaw_deg": float(np.degrees(np.max(np.abs(np.unwrap(poses[:, 5]) - start_yaw)))),
        "progress_m": float(xy[-1] @ along),
        "max_cross_track_m": float(np.max(np.abs(xy @ across))),
        # The net course flown against the ideal line's bearing, signed: + is to its left.
        "course_error_deg": float(np.degrees(math.atan2(xy[-1] @ across, xy[-1] @ along))) if displacement > 1e-6
        else math.nan,
        "path_length_m": length,
        "path_over_displacement": length / displacement if displacement > 1e-6 else math.inf,
    }


def carrot_subgoal(route, pose: np.ndarray, progress: float, lookahead: float, max_subgoal: float):
    """The HL action toward the route point ``lookahead`` m past ``progress``: (dx, dy) in the
    heading frame within the bound, dz 0, dpsi along the route there."""
    yaw = float(pose[5])
    local = yaw_rotation(yaw).T @ (route.point_at(progress + lookahead) - pose[:2])
    norm = float(np.linalg.norm(local))
    if norm > max_subgoal:
        local *= max_subgoal / norm
    ahead = route.point_at(progress + lookahead + 0.5) - route.point_at(progress + lookahead - 0.5)
    dpsi = float(wrap_angle(math.atan2(ahead[1], ahead[0]) - yaw)) if np.linalg.norm(ahead) > 1e-6 else 0.0
    return np.array([local[0], local[1], 0.0, dpsi], dtype=np.float32)


def track_path(env, waypoints: np.ndarray, lookahead: float = 1.9, end_tolerance: float = 0.5,
               max_hl_steps: int | None = None, seed: int = 0) -> dict[str, Any]:
    """Follow a 2D path by re-issuing carrot subgoals; cross-track and heading error against it."""
    from paper_repro.demos.route import Route

    route = Route(np.asarray(waypoints, dtype=np.float64)[:, :2])
    start_xy = route.points[0]
    first = route.point_at(1.0) - start_xy
    z = float(env.scenario.start_position[2])
    start = [float(start_xy[0]), float(start_xy[1]), z, float(math.atan2(first[1], first[0]))]
    goal = route.points[-1]
    _, info = env.reset(seed=seed, options={"start_pose": start, "goal": [float(goal[0]), float(goal[1]), z]})
    max_hl_steps = max_hl_steps or int(math.ceil(4.0 * route.length)) + 10  # 4 HL steps (2 s) per metre
    poses, progress, reached = [np.asarray(info["pose"])], 0.0, False
    for _ in range(max_hl_steps):
        pose = poses[-1]
        progress = route.project(pose[:2], progress, progress + 2.0)
        if np.linalg.norm(pose[:2] - goal) < end_tolerance:
            reached = True
            break
        _, _, _, truncated, info = env.step(carrot_subgoal(route, pose, progress, lookahead, env.config.max_subgoal))
        poses.extend(np.asarray(p) for p in info["ll_poses"])
        if info["collision"] or truncated:
            break
    poses = np.array(poses)
    cross, heading = [], []
    for p in poses:
        s = route.project(p[:2])
        cross.append(float(np.linalg.norm(route.point_at(s) - p[:2])))
        tangent = route.point_at(s + 0.25) - route.point_at(s - 0.25)
        heading.append(abs(float(wrap_angle(p[5] - math.atan2(tangent[1], tangent[0])))))
    return {
        "reached": reached, "collided": bool(info["collision"]), "collision_with": info.get("collision_with"),
        "planned_length_m": route.length,
        "path_length_m": float(np.sum(np.linalg.norm(np.diff(poses[:, :2], axis=0), axis=1))),
        "duration_s": 0.1 * (len(poses) - 1), "mean_cross_track_m": float(np.mean(cross)),
        "max_cross_track_m": float(np.max(cross)), "mean_heading_error_deg": float(np.degrees(np.mean(heading))),
        "max_heading_error_deg": float(np.degrees(np.max(heading))),
        "max_depth_error_m": float(np.max(np.abs(poses[:, 2] - z))), "poses": poses,
    }


# ---------------------------------------------------------------- validation during training

# What "tracks like a controller" means, for a command with no heading change (issue 13's targets).
MAX_YAW_DEG = 5.0
MAX_PATH_OVER_DISPLACEMENT = 1.02
MIN_PROGRESS_VS_PD = 0.9
MAX_LATERAL_DRIFT_M = 0.3  # issue 13: the largest distance from the commanded line (the tracking table's verdict)


def validation_commands(n: int, seed: int) -> tuple[Command, ...]:
    """``n`` random constant commands (forward 0.3-1.9 m, lateral +-1 m, vertical +-0.3 m, no turn),
    for model selection during LL training: never the commands the tracking table reports."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        dx, dy, dz = rng.uniform(0.3, 1.9), rng.uniform(-1.0, 1.0), rng.uniform(-0.3, 0.3)
        out.append(Command(f"validation {k}", ((float(dx), float(dy), float(dz), 0.0),)))
    return tuple(out)


def meets_targets(result: dict[str, float], reference: dict[str, float]) -> bool:
    """Heading held, a straight path and at least 90 % of the reference controller's progress."""
    return (result["max_abs_yaw_deg"] <= MAX_YAW_DEG
            and result["path_over_displacement"] <= max(MAX_PATH_OVER_DISPLACEMENT,
                                                        reference["path_over_displacement"] + 0.01)
            and result["progress_m"] >= MIN_PROGRESS_VS_PD * reference["progress_m"]
            and not result["collided"])


def within_lateral_drift(result: dict[str, float]) -> bool:
    """The issue's drift bound, which the tracking table's verdict adds to :func:`meets_targets`.
    Training's validation (``TrackingValidator``) leaves it out: the shipped LL was chosen without it,
    and a new criterion there would change which checkpoint a run ships."""
    return result["max_cross_track_m"] <= MAX_LATERAL_DRIFT_M


class TrackingValidator:
    """Runs the validation commands with a controller and compares them with PD's runs of the same."""

    def __init__(self, n: int, seed: int, dynamics: str | None = None):
        self.commands = validation_commands(n, seed)
        self.env = make_env("pd", dynamics=dynamics) if n else None
        self.reference = [run_command(self.env, c) for c in self.commands]

    def __call__(self, controller) -> dict[str, float]:
        if not self.commands:
            return {}
        self.env.controller = controller
        runs = [run_command(self.env, c) for c in self.commands]
        ok = [meets_targets(r, ref) for r, ref in zip(runs, self.reference)]
        return {
            "track_ok_rate": float(np.mean(ok)),
            "track_max_yaw_deg": float(max(r["max_abs_yaw_deg"] for r in runs)),
            "track_max_path_ratio": float(max(r["path_over_displacement"] for r in runs)),
            "track_min_progress_vs_pd": float(min(r["progress_m"] / max(ref["progress_m"], 1e-6)
                                                  for r, ref in zip(runs, self.reference))),
        }

    def close(self) -> None:
        if self.env is not None:
            self.env.close()
