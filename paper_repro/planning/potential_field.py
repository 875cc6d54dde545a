"""A potential-field planner on the same inflated 2D map: the paper's "PF" rows.

The potential is an attractive well at the goal plus repulsive hills around every inflated
obstacle (``PotentialFieldConfig`` documents each term). The path is a gradient descent with
fixed-length steps from the start. Potential fields have local minima: on this map the start,
the cone and the goals behind it lie on one line, so the pull of the goal and the push of the
cone cancel in front of the cone. The planner detects that (no progress toward the goal over a
window of steps) and tries a seeded random walk to escape (Barraquand & Latombe's randomized
potential field planner); every escape is counted in the result, and a plan that is still stuck
after ``escapes`` tries, or runs out of steps, is reported as a failure with its reason, never
silently replaced by another planner's path.
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

import numpy as np

from paper_repro.config import PotentialFieldConfig
from paper_repro.planning.map2d import ObstacleMap, PlanningError, polyline_length

GOAL_FACTOR_SCALE = 1.0  # m: repulsion is scaled by rho^2 / (rho^2 + this^2), rho = distance to goal


@dataclasses.dataclass(frozen=True)
class PotentialFieldPlan:
    """The descent's path (start to goal when it succeeded) and how it went."""

    waypoints: np.ndarray  # (N, 2)
    success: bool
    reason: str  # "goal reached" | "local minimum ..." | "step budget ..."
    steps: int
    escapes: int  # random-walk escapes used
    seed: int

    @property
    def length(self) -> float:
        return polyline_length(self.waypoints)

    def as_record(self) -> dict:
        return {"waypoints": self.waypoints.round(4).tolist(), "length": self.length, "success": self.success,
                "reason": self.reason, "steps": self.steps, "escapes": self.escapes, "seed": self.seed}


class PotentialField:
    """The attractive + repulsive potential of one goal on one map (vectorised over points)."""

    def __init__(self, obstacle_map: ObstacleMap, goal: Sequence[float],
                 config: PotentialFieldConfig = PotentialFieldConfig()):
        self.map = obstacle_map
        self.goal = np.asarray(goal, dtype=np.float64)[:2]
        self.config = config
        names = list(dict.fromkeys(obstacle_map.names))
        self._groups = [[s for s, n in zip(obstacle_map.shapes, obstacle_map.names) if n == name] for name in names]

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """Potential at (N, 2) points (inf inside an inflated obstacle)."""
        cfg = self.config
        points = np.atleast_2d(np.asarray(points, dtype=np.float64))
        rho = np.linalg.norm(points - self.goal, axis=1)
        attractive = np.where(rho <= cfg.conic_radius, 0.5 * rho**2,
                              cfg.conic_radius * rho - 0.5 * cfg.conic_radius**2) * cfg.attractive_gain
        factor = rho**2 / (rho**2 + GOAL_FACTOR_SCALE**2)
        repulsive = np.zeros(len(points))
        for shapes in self._groups:  # one term per obstacle: its nearest inflated shape
            distance = np.min([shape.signed_distance(points) for shape in shapes], axis=0)
            inverse = 1.0 / np.maximum(distance, 1e-12)
            term = np.where(distance <= 0, np.inf, 0.5 * cfg.repulsive_gain * (inverse - 1.0 / cfg.influence) ** 2)
            repulsive += np.where(distance < cfg.influence, term, 0.0)
        return attractive + factor * repulsive

    def gradient(self, point: np.ndarray, h: float = 1e-5) -> np.ndarray:
        """Central-difference gradient at one point."""
        offsets = np.array([[h, 0.0], [-h, 0.0], [0.0, h], [0.0, -h]])
        values = self(np.asarray(point, dtype=np.float64)[None] + offsets)
        return np.array([values[0] - values[1], values[2] - values[3]]) / (2 * h)


def plan(obstacle_map: ObstacleMap, start: Sequence[float], goal: Sequence[float],
         config: PotentialFieldConfig = PotentialFieldConfig(), seed: int = 0) -> PotentialFieldPlan:
    """Descend the potential from ``start`` to ``goal``; escape local minima by random walks.

    Raises :class:`PlanningError` if start or goal is inside an inflated obstacle; a descent that
    fails (stuck or out of steps) is returned with ``success=False`` and its reason.
    """
    if abs(obstacle_map.inflate - config.inflate) > 1e-9:
        raise ValueError(f"the map is inflated by {obstacle_map.inflate} m but PotentialFieldConfig.inflate = "
                         f"{config.inflate}; build it with ObstacleMap.from_scenario(s, inflate={config.inflate})")
    position = obstacle_map.require_free(start, "start").copy()
    goal_xy = obstacle_map.require_free(goal, "goal")
    field = PotentialField(obstacle_map, goal_xy, config)
    rng = np.random.default_rng(seed)
    path = [position.copy()]
    distances = [float(np.linalg.norm(position - goal_xy))]
    escapes = 0
    steps = 0
    since_escape = 0
    while steps < config.max_steps:
        if distances[-1] <= config.goal_tolerance:
            path.append(goal_xy.copy())
            return PotentialFieldPlan(np.array(path), True, "goal reached", steps, escapes, int(seed))
        stalled = (since_escape >= config.stall_window and
                   distances[-1 - config.stall_window] - distances[-1] < config.stall_progress)
        if stalled:
            if escapes >= config.escapes:
                return PotentialFieldPlan(np.array(path), False,
                                          f"local minimum at ({position[0]:.2f}, {position[1]:.2f}) after "
                                          f"{escapes} random-walk escapes", steps, escapes, int(seed))
            escapes += 1
            since_escape = 0
            for _ in range(config.escape_steps):
                angle = rng.uniform(-np.pi, np.pi)
                candidate = position + config.step * np.array([np.cos(angle), np.sin(angle)])
                if _move_ok(obstacle_map, position, candidate):
                    position = candidate
                    path.append(position.copy())
                    distances.append(float(np.linalg.norm(position - goal_xy)))
                steps += 1
            continue
        gradient = field.gradient(position)
        norm = float(np.linalg.norm(gradient))
        if not np.isfinite(norm) or norm == 0.0:
            candidate = position  # a flat or singular spot counts as no progress
        else:
            candidate = position - config.step * gradient / norm
        if _move_ok(obstacle_map, position, candidate):
            position = candidate
        path.append(position.copy())
        distances.append(float(np.linalg.norm(position - goal_xy)))
        steps += 1
        since_escape += 1
    return PotentialFieldPlan(np.array(path), False, f"step budget of {config.max_steps} steps used up "
                              f"{distances[-1]:.2f} m from the goal", steps, escapes, int(seed))


def _move_ok(obstacle_map: ObstacleMap, a: np.ndarray, b: np.ndarray) -> bool:
    return obstacle_map.in_bounds(*b) and obstacle_map.segment_free(a[0], a[1], b[0], b[1])
