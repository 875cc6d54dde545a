"""Deterministic 2D route planners over the scenario's footprint map, for the scripted expert.

:class:`ShortestPlanner` (the default) gives the exact shortest route that keeps a fixed
clearance from every footprint: the visibility graph of the footprints inflated by it
(``planning.map2d.ObstacleMap.shortest_path``), the optimum RRT* converges to. With the
clearance of the RRT* baseline's map (1 m), the expert's demos and the baseline fly the same
corridor, so the learned paths can be compared with RRT*'s like for like.

:class:`GridPlanner` (``ExpertConfig.route_planner="grid"``) is the earlier, more cautious
route: it trades length for room. Why a grid and not RRT*: the expert must be repeatable (same goal, same route) and cheap
(one plan per episode, 80+ episodes), and it should keep a comfortable distance from the
obstacles where there is room while still squeezing into the goal areas' gaps. So: A* on an
8-connected grid whose cells are blocked within ``hard_clearance`` of a footprint and cost
extra within ``preferred_clearance``, then a shortcut pass that straightens the grid's
zig-zag without bringing the route closer to an obstacle than the grid route already came.
The map is the obstacles' bases (``Scenario.footprint``), the conservative 2D map the paper's
planner had too; routes are flown at travel depth, beside the obstacles, never over them.
"""

from __future__ import annotations

import dataclasses
import heapq
import math

import numpy as np

from paper_repro.planning.map2d import ObstacleMap, PlanningError
from paper_repro.scenario import Scenario

_NEIGHBOURS = tuple((di, dj) for di in (-1, 0, 1) for dj in (-1, 0, 1) if (di, dj) != (0, 0))


class NoRouteError(RuntimeError):
    """No collision-free route exists at the requested clearance."""


@dataclasses.dataclass(frozen=True)
class Route:
    """A polyline route in the world x-y plane with arc-length helpers."""

    points: np.ndarray  # (N, 2), first = start, last = goal

    def __post_init__(self) -> None:
        points = np.asarray(self.points, dtype=np.float64).reshape(-1, 2)
        if len(points) < 2:
            points = np.vstack([points, points[-1:]])
        object.__setattr__(self, "points", points)
        segments = np.diff(points, axis=0)
        object.__setattr__(self, "_lengths", np.linalg.norm(segments, axis=1))
        object.__setattr__(self, "_cumulative", np.concatenate([[0.0], np.cumsum(self._lengths)]))

    @property
    def length(self) -> float:
        return float(self._cumulative[-1])

    def point_at(self, s: float) -> np.ndarray:
        """The point at arc length ``s`` (clamped to the route)."""
        s = float(np.clip(s, 0.0, self.length))
        i = int(np.searchsorted(self._cumulative, s, side="right") - 1)
        i = min(max(i, 0), len(self._lengths) - 1)
        if self._lengths[i] == 0.0:
            return self.points[i].copy()
        t = (s - self._cumulative[i]) / self._lengths[i]
        return self.points[i] + t * (self.points[i + 1] - self.points[i])

    def project(self, xy: np.ndarray, s_min: float = 0.0, s_max: float = math.inf) -> float:
        """Arc length of the route point closest to ``xy`` within [s_min, s_max].

        The expert passes its last progress as ``s_min`` (progress never goes back) and a
        short window ahead as ``s_max`` (it never skips a bend of the route).
        """
        xy = np.asarray(xy, dtype=np.float64)
        s_max = min(s_max, self.length)
        s_min = min(max(s_min, 0.0), s_max)
        best_s, best_d = s_min, np.inf
        for i, length in enumerate(self._lengths):
            lo, hi = self._cumulative[i], self._cumulative[i + 1]
            if hi < s_min or lo > s_max:
                continue
            if length == 0.0:
                s = lo
            else:
                a, b = self.points[i], self.points[i + 1]
                t = float(np.dot(xy - a, b - a) / length**2)
                s = float(np.clip(lo + t * length, max(lo, s_min), min(hi, s_max)))
            d = float(np.linalg.norm(self.point_at(s) - xy))
            if d < best_d - 1e-12:
                best_s, best_d = s, d
        return float(best_s)


def _end_clearance(scenario: Scenario, start: np.ndarray, goal: np.ndarray, wanted: float) -> float:
    """The clearance to plan at: ``wanted``, lowered just enough to reach a start or goal nearer an
    obstacle than that (a goal area hugging an obstacle), never below 60 % of it."""
    end_clearance = float(np.min(scenario.clearance(np.stack([start, goal]))))
    clearance = min(wanted, end_clearance - 0.05)
    if clearance < 0.6 * wanted:
        raise NoRouteError(f"start {start.tolist()} or goal {goal.tolist()} is only {end_clearance:.2f} m from "
                           f"an obstacle footprint; at least {0.6 * wanted + 0.05:.2f} m is needed")
    return clearance


@dataclasses.dataclass(frozen=True)
class ShortestPlanner:
    """The shortest route keeping ``clearance`` from every footprint (exact, via the visibility graph)."""

    scenario: Scenario
    clearance: float = 1.0  # m from a footprint (the hull's half-diagonal is ~0.43 m)
    circle_vertices: int = 64  # polygon corners per round footprint: within ~0.1 % of the optimum

    def plan(self, start_xy, goal_xy) -> Route:
        """The route from ``start_xy`` to ``goal_xy``; :class:`NoRouteError` if there is none."""
        start, goal = np.asarray(start_xy, float)[:2], np.asarray(goal_xy, float)[:2]
        clearance = _end_clearance(self.scenario, start, goal, self.clearance)
        obstacle_map = ObstacleMap.from_scenario(self.scenario, inflate=clearance)
        try:
            points, _ = obstacle_map.shortest_path(start, goal, circle_vertices=self.circle_vertices)
        except PlanningError as error:
            raise NoRouteError(str(error)) from error
        return Route(points)


@dataclasses.dataclass(frozen=True)
class GridPlanner:
    """A* over the footprint map with a clearance cost, then shortcutting. See the module docstring."""

    scenario: Scenario
    resolution: float = 0.2  # m per grid cell
    hard_clearance: float = 0.6  # m: cells nearer a footprint are blocked (hull half-diagonal ~0.43 m)
    preferred_clearance: float = 1.5  # m: closer than this costs extra
    clearance_weight: float = 4.0  # extra cost per metre travelled per metre of missing clearance
    margin: float = 4.0  # m of free space around start, goal and obstacles in the grid

    def clearance(self, xy: np.ndarray) -> np.ndarray:
        return self.scenario.clearance(np.asarray(xy, dtype=np.float64).reshape(-1, 2))

    def plan(self, start_xy, goal_xy) -> Route:
        """The route from ``start_xy`` to ``goal_xy``; :class:`NoRouteError` if the goal is unreachable."""
        start, goal = np.asarray(start_xy, float)[:2], np.asarray(goal_xy, float)[:2]
        hard = _end_clearance(self.scenario, start, goal, self.hard_clearance)
        grid_xy, clearance, origin = self._grid(start, goal)
        blocked = clearance < hard
        penalty = self.clearance_weight * np.maximum(0.0, self.preferred_clearance - clearance)
        cells = self._astar(self._cell(start, origin), self._cell(goal, origin), blocked, penalty)
        raw = np.vstack([start, grid_xy[tuple(np.array(cells[1:-1]).T)] if len(cells) > 2 else np.empty((0, 2)), goal])
        return Route(self._shortcut(raw, hard))

    # ------------------------------------------------------------------ internals

    def _grid(self, start: np.ndarray, goal: np.ndarray):
        pts = [start, goal]
        for shape in self.scenario.footprint():
            center = np.asarray(shape.center)
            extent = getattr(shape, "radius", None) or float(np.linalg.norm(shape.half_extents))
            pts += [center - extent, center + extent]
        pts = np.array(pts)
        low = np.floor((pts.min(axis=0) - self.margin) / self.resolution) * self.resolution
        high = pts.max(axis=0) + self.margin
        nx = int(math.ceil((high[0] - low[0]) / self.resolution)) + 1
        ny = int(math.ceil((high[1] - low[1]) / self.resolution)) + 1
        xs, ys = low[0] + self.resolution * np.arange(nx), low[1] + self.resolution * np.arange(ny)
        grid_xy = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)
        clearance = self.clearance(grid_xy.reshape(-1, 2)).reshape(nx, ny)
        return grid_xy, clearance, low

    def _cell(self, xy: np.ndarray, origin: np.ndarray) -> tuple[int, int]:
        i, j = np.round((xy - origin) / self.resolution).astype(int)
        return int(i), int(j)

    def _astar(self, start, goal, blocked: np.ndarray, penalty: np.ndarray) -> list[tuple[int, int]]:
        nx, ny = blocked.shape
        blocked = blocked.copy()
        blocked[start] = blocked[goal] = False  # the endpoints were checked with the exact clearance
        g = np.full(blocked.shape, np.inf)
        parent: dict[tuple[int, int], tuple[int, int]] = {}
        g[start] = 0.0
        heuristic = lambda c: math.hypot(c[0] - goal[0], c[1] - goal[1])  # noqa: E731 - admissible
        frontier = [(heuristic(start), 0, start)]
        counter = 0  # FIFO tie-break keeps the search deterministic
        while frontier:
            _, _, cell = heapq.heappop(frontier)
            if cell == goal:
                break
            for di, dj in _NEIGHBOURS:
                nxt = (cell[0] + di, cell[1] + dj)
                if not (0 <= nxt[0] < nx and 0 <= nxt[1] < ny) or blocked[nxt]:
                    continue
                step = math.hypot(di, dj)
                cost = g[cell] + step * (1.0 + 0.5 * (penalty[cell] + penalty[nxt]))
                if cost < g[nxt] - 1e-12:
                    g[nxt] = cost
                    parent[nxt] = cell
                    counter += 1
                    heapq.heappush(frontier, (cost + heuristic(nxt), counter, nxt))
        if not np.isfinite(g[goal]):
            raise NoRouteError(f"no route between grid cells {start} and {goal} at clearance "
                               f">= {self.hard_clearance} m")
        cells = [goal]
        while cells[-1] != start:
            cells.append(parent[cells[-1]])
        return cells[::-1]

    def _segment_clearance(self, a: np.ndarray, b: np.ndarray) -> float:
        n = max(2, int(math.ceil(np.linalg.norm(b - a) / (0.5 * self.resolution))) + 1)
        t = np.linspace(0.0, 1.0, n)[:, None]
        return float(np.min(self.clearance(a + t * (b - a))))

    def _shortcut(self, raw: np.ndarray, hard: float) -> np.ndarray:
        """Greedy line-of-sight shortcuts that keep at least the clearance the grid route had there."""
        point_clearance = self.clearance(raw)
        out = [raw[0]]
        i = 0
        while i < len(raw) - 1:
            j = len(raw) - 1
            while j > i + 1:
                needed = min(self.preferred_clearance, float(np.min(point_clearance[i:j + 1])))
                needed = max(needed, hard) - 1e-3
                if self._segment_clearance(raw[i], raw[j]) >= needed:
                    break
                j -= 1
            out.append(raw[j])
            i = j
        return np.array(out)
