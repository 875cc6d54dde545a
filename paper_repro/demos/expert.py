"""The scripted expert: privileged route following that produces HL actions like a human's.

The paper's 80 demonstrations were flown by a person; the kit's expert replaces the person
so ``make demos`` is automatic and repeatable. It cheats in the way a demonstrator may: it
knows the map (the scenario's obstacle footprints) and the true pose (``info["pose"]``).
At reset it plans a route at travel depth beside the obstacles (``route.ShortestPlanner``: the
shortest route 1 m clear of every footprint, the RRT* baseline's corridor);
every HL step it emits the HL action [dx, dy, dz, dpsi] in the vehicle's heading frame:

* (dx, dy): the carrot, the route point ``lookahead`` m past the vehicle's progress along
  the route, scaled into the 1.9 m action bound, and shortened while a large turn or depth
  change is under way (turn first, then go; ``ExpertConfig.yaw_tolerance`` and friends);
* dz: toward the goal's depth (routes are flat; the goal areas are at travel depth);
* dpsi: toward the route point ``heading_lookahead`` m ahead, so the camera and sonar look
  along the direction of travel, as a human operator would turn to see where they go.

The expert is deterministic: the same pose and goal give the same action.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from paper_repro.config import ExpertConfig
from paper_repro.demos.route import GridPlanner, Route, ShortestPlanner
from paper_repro.geometry import wrap_angle
from paper_repro.scenario import Scenario, get_scenario

MAX_SUBGOAL = 1.9  # m, the HL action bound (HighLevelEnvConfig.max_subgoal)


class ScriptedExpert:
    """``reset(pose, goal)`` plans; ``act(obs, info)`` (or ``action(pose, goal)``) returns the HL action."""

    def __init__(self, scenario: Scenario | str = "training", config: ExpertConfig = ExpertConfig(),
                 max_subgoal: float = MAX_SUBGOAL):
        self.scenario = get_scenario(scenario) if isinstance(scenario, str) else scenario
        self.config = config
        self.max_subgoal = float(max_subgoal)
        if config.route_planner == "shortest":
            self.planner = ShortestPlanner(self.scenario, clearance=config.clearance)
        else:
            self.planner = GridPlanner(self.scenario, resolution=config.grid_resolution,
                                       hard_clearance=config.hard_clearance,
                                       preferred_clearance=config.preferred_clearance,
                                       clearance_weight=config.clearance_weight)
        self.route: Route | None = None
        self._goal: np.ndarray | None = None
        self._progress = 0.0

    def reset(self, pose: np.ndarray, goal: np.ndarray) -> Route:
        """Plan the route from ``pose`` ([x, y, z, ...]) to ``goal`` ([x, y, z, ...]) at travel depth."""
        pose, goal = _as_vector(pose, "pose"), _as_vector(goal, "goal")
        self.route = self.planner.plan(pose[:2], goal[:2])
        self._goal = goal[:3].copy()
        self._progress = 0.0
        return self.route

    def act(self, observation: Any = None, info: Mapping[str, Any] | None = None) -> np.ndarray:
        """Policy interface for the recorder: the action from ``info["pose"]`` and ``info["goal"]``.

        The observation is not used (the expert is privileged); a new goal replans. The action is
        relative to the env's subgoal frame (``info["subgoal_frame"]``: the held depth and heading),
        so the expert reads its depth and heading from there and its position from the true pose.
        """
        if info is None or "pose" not in info or "goal" not in info:
            raise ValueError("ScriptedExpert.act needs the HL env's info with 'pose' and 'goal' "
                             f"(got keys {sorted(info) if info else None})")
        pose = np.array(info["pose"], dtype=np.float64)
        frame = info.get("subgoal_frame")
        if frame is not None:
            pose[2], pose[5] = frame[2], frame[5]
        return self.action(pose, info["goal"])

    def action(self, pose: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """The HL action [dx, dy, dz, dpsi] (float32) for the true world ``pose`` and ``goal``."""
        pose, goal = _as_vector(pose, "pose"), _as_vector(goal, "goal")
        if self.route is None or self._goal is None or not np.allclose(goal[:3], self._goal, atol=1e-9):
            self.reset(pose, goal)
        cfg, route = self.config, self.route
        xy, yaw = pose[:2], float(pose[5]) if len(pose) >= 6 else 0.0
        self._progress = route.project(xy, self._progress, self._progress + cfg.progress_window)

        carrot = route.point_at(self._progress + cfg.lookahead)
        offset = _to_heading_frame(carrot - xy, yaw)
        norm = float(np.linalg.norm(offset))
        if norm > self.max_subgoal:  # off the route: keep the direction, respect the bound
            offset *= self.max_subgoal / norm

        look = route.point_at(self._progress + cfg.heading_lookahead) - xy
        if np.linalg.norm(look) > cfg.min_heading_distance:
            dpsi = float(wrap_angle(np.arctan2(look[1], look[0]) - yaw))
        else:
            dpsi = 0.0
        dz = float(np.clip(goal[2] - pose[2], -self.max_subgoal, self.max_subgoal))
        offset *= self.carrot_fraction(dpsi, dz)
        action = np.array([offset[0], offset[1], dz, dpsi], dtype=np.float64)
        bound = np.array([self.max_subgoal] * 3 + [np.pi])
        return np.clip(action, -bound, bound).astype(np.float32)

    def carrot_fraction(self, dpsi: float, dz: float) -> float:
        """How much of the carrot to send: all of it when heading and depth are near right, down to
        ``min_carrot`` while a large turn or depth change is under way (turn first, then go)."""
        cfg = self.config
        yaw_excess = max(0.0, abs(dpsi) - cfg.yaw_tolerance) / cfg.yaw_slowdown
        depth_excess = max(0.0, abs(dz) - cfg.depth_tolerance) / cfg.depth_slowdown
        return float(np.clip(1.0 - max(yaw_excess, depth_excess), cfg.min_carrot, 1.0))

    @property
    def progress(self) -> float:
        """Arc length (m) of the vehicle's progress along the current route."""
        return self._progress


def _to_heading_frame(vector_xy: np.ndarray, yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([c * vector_xy[0] + s * vector_xy[1], -s * vector_xy[0] + c * vector_xy[1]])


def _as_vector(value: Any, name: str) -> np.ndarray:
    array = np.asarray(value, dtype=np.float64).reshape(-1)
    if array.size < 3 or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} = {value!r} must be at least 3 finite numbers [x, y, z, ...]")
    return array
