"""The planners' 2D obstacle map: a scenario's footprints inflated by a safety margin.

The paper gives its planners "a 2D map of the environment with rectangles and circles for
obstacles", inflated by 1 m "to account for robot size and for safety since the path follower
does not follow the path perfectly". :class:`ObstacleMap` is that map, built from
``Scenario.footprint(inflate)``, with the checks every planner needs:

* point clearance (vectorised, from the shapes' signed distances) and a fast scalar
  ``is_free`` for OMPL's per-state callback;
* an EXACT segment test (``segment_free``): a segment is free when it misses every inflated
  shape, computed analytically (circle: distance from the centre to the segment; rectangle:
  Liang-Barsky clipping in the rectangle's frame). No sampling resolution, so a motion can
  never cut an obstacle's corner between two checked states;
* the visibility-graph shortest path (``shortest_path``), the optimum RRT* converges to,
  for tests and reports.

Free space is open: a point with clearance exactly 0 (on an inflated boundary) is not free.
"""

from __future__ import annotations

import dataclasses
import heapq
import math
from typing import Sequence

import numpy as np

from paper_repro.scenario import Circle, Rectangle, Scenario, Shape2D, obstacle_footprint

DEFAULT_INFLATE = 1.0  # m: the paper's inflation of every obstacle
DEFAULT_MARGIN = 3.0  # m: free border around start, goals and obstacles in the planning bounds


class PlanningError(ValueError):
    """A planning query is impossible: start/goal in an obstacle, outside the map, no path."""


@dataclasses.dataclass(frozen=True)
class ObstacleMap:
    """Inflated footprints (one obstacle name per shape) inside rectangular planning bounds."""

    shapes: tuple[Shape2D, ...]
    names: tuple[str, ...]
    bounds: tuple[float, float, float, float]  # x_min, x_max, y_min, y_max
    inflate: float = DEFAULT_INFLATE

    def __post_init__(self) -> None:
        if len(self.shapes) != len(self.names):
            raise ValueError(f"ObstacleMap has {len(self.shapes)} shapes but {len(self.names)} names")
        x_min, x_max, y_min, y_max = self.bounds
        if not (x_min < x_max and y_min < y_max):
            raise ValueError(f"ObstacleMap.bounds = {self.bounds} must be (x_min < x_max, y_min < y_max)")
        # Plain-float copies for the scalar checks (OMPL calls them ~10^5 times per plan).
        circles, rectangles = [], []
        for shape, name in zip(self.shapes, self.names):
            if isinstance(shape, Circle):
                circles.append((float(shape.center[0]), float(shape.center[1]), float(shape.radius), name))
            else:
                c, s = math.cos(shape.yaw), math.sin(shape.yaw)
                rectangles.append((float(shape.center[0]), float(shape.center[1]), c, s,
                                   float(shape.half_extents[0]), float(shape.half_extents[1]), name))
        object.__setattr__(self, "_circles", tuple(circles))
        object.__setattr__(self, "_rectangles", tuple(rectangles))

    # ------------------------------------------------------------------ construction

    @classmethod
    def from_scenario(cls, scenario: Scenario, inflate: float = DEFAULT_INFLATE,
                      margin: float = DEFAULT_MARGIN) -> "ObstacleMap":
        """The scenario's footprints inflated by ``inflate``; bounds enclose everything + ``margin``."""
        if not (math.isfinite(inflate) and inflate >= 0):
            raise ValueError(f"inflate = {inflate!r} must be a finite number >= 0 (metres)")
        if not (math.isfinite(margin) and margin > 0):
            raise ValueError(f"margin = {margin!r} must be a finite number > 0 (metres)")
        shapes: list[Shape2D] = []
        names: list[str] = []
        for obstacle in scenario.obstacles:
            for shape in obstacle_footprint(obstacle):
                shapes.append(shape.inflated(inflate))
                names.append(obstacle.name)
        xs = [scenario.start_position[0]] + [a.center[0] for a in scenario.goal_areas]
        ys = [scenario.start_position[1]] + [a.center[1] for a in scenario.goal_areas]
        for shape in shapes:
            extent = shape.radius if isinstance(shape, Circle) else math.hypot(*shape.half_extents)
            xs += [shape.center[0] - extent, shape.center[0] + extent]
            ys += [shape.center[1] - extent, shape.center[1] + extent]
        bounds = (min(xs) - margin, max(xs) + margin, min(ys) - margin, max(ys) + margin)
        return cls(tuple(shapes), tuple(names), bounds, float(inflate))

    # ------------------------------------------------------------------ points

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """Signed distance from (N, 2) points to the nearest inflated shape (negative inside)."""
        points = np.atleast_2d(np.asarray(points, dtype=np.float64))
        if not self.shapes:
            return np.full(len(points), np.inf)
        return np.min([shape.signed_distance(points) for shape in self.shapes], axis=0)

    def in_bounds(self, x: float, y: float) -> bool:
        x_min, x_max, y_min, y_max = self.bounds
        return x_min <= x <= x_max and y_min <= y <= y_max

    def is_free(self, x: float, y: float) -> bool:
        """Whether the point is strictly outside every inflated shape (scalar, fast)."""
        for cx, cy, r, _ in self._circles:
            if (x - cx) ** 2 + (y - cy) ** 2 <= r * r:
                return False
        for cx, cy, c, s, hx, hy, _ in self._rectangles:
            dx, dy = x - cx, y - cy
            if abs(c * dx + s * dy) <= hx and abs(-s * dx + c * dy) <= hy:
                return False
        return True

    def blocking(self, point: Sequence[float]) -> tuple[str, float] | None:
        """(obstacle name, clearance) of the inflated shape containing ``point``, or None."""
        point = np.asarray(point, dtype=np.float64)[:2]
        worst: tuple[str, float] | None = None
        for shape, name in zip(self.shapes, self.names):
            distance = float(shape.signed_distance(point[None])[0])
            if distance <= 0 and (worst is None or distance < worst[1]):
                worst = (name, distance)
        return worst

    def require_free(self, point: Sequence[float], what: str) -> np.ndarray:
        """Return ``point[:2]`` or raise :class:`PlanningError` naming the point and the obstacle."""
        xy = np.asarray(point, dtype=np.float64).reshape(-1)[:2]
        if xy.shape != (2,) or not np.all(np.isfinite(xy)):
            raise PlanningError(f"{what} {list(np.ravel(point))!r} must be finite [x, y] (or [x, y, z]) in metres")
        if not self.in_bounds(*xy):
            raise PlanningError(f"{what} ({xy[0]:.2f}, {xy[1]:.2f}) is outside the planning bounds "
                                f"x in [{self.bounds[0]:.2f}, {self.bounds[1]:.2f}], "
                                f"y in [{self.bounds[2]:.2f}, {self.bounds[3]:.2f}]")
        hit = self.blocking(xy)
        if hit is not None:
            name, distance = hit
            raise PlanningError(
                f"{what} ({xy[0]:.2f}, {xy[1]:.2f}) is inside obstacle {name!r} inflated by {self.inflate:g} m "
                f"({-distance:.2f} m deep); move it to where the map's clearance is > 0")
        return xy

    # ------------------------------------------------------------------ segments

    def segment_free(self, ax: float, ay: float, bx: float, by: float) -> bool:
        """Exact test: the closed segment a-b misses every inflated shape (scalar, fast)."""
        dx, dy = bx - ax, by - ay
        length2 = dx * dx + dy * dy
        for cx, cy, r, _ in self._circles:
            if length2 > 0.0:
                t = ((cx - ax) * dx + (cy - ay) * dy) / length2
                t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
            else:
                t = 0.0
            px, py = ax + t * dx - cx, ay + t * dy - cy
            if px * px + py * py <= r * r:
                return False
        for cx, cy, c, s, hx, hy, _ in self._rectangles:
            # Segment in the rectangle's frame, then Liang-Barsky clipping against |u|<=hx, |v|<=hy.
            u0, v0 = c * (ax - cx) + s * (ay - cy), -s * (ax - cx) + c * (ay - cy)
            du, dv = c * dx + s * dy, -s * dx + c * dy
            t_in, t_out = 0.0, 1.0
            hit = True
            for p, q in ((-du, u0 + hx), (du, hx - u0), (-dv, v0 + hy), (dv, hy - v0)):
                if p == 0.0:
                    if q < 0.0:
                        hit = False
                        break
                    continue
                t = q / p
                if p < 0.0:
                    t_in = max(t_in, t)
                else:
                    t_out = min(t_out, t)
                if t_in > t_out:
                    hit = False
                    break
            if hit:
                return False
        return True

    def segments_free(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Vectorised :meth:`segment_free` for (N, 2) start and end points (for graphs, tests)."""
        a = np.atleast_2d(np.asarray(a, dtype=np.float64))
        b = np.atleast_2d(np.asarray(b, dtype=np.float64))
        d = b - a
        length2 = np.einsum("ij,ij->i", d, d)
        free = np.ones(len(a), dtype=bool)
        for cx, cy, r, _ in self._circles:
            center = np.array([cx, cy])
            t = np.where(length2 > 0, np.einsum("ij,ij->i", center - a, d) / np.where(length2 > 0, length2, 1), 0.0)
            closest = a + np.clip(t, 0.0, 1.0)[:, None] * d - center
            free &= np.einsum("ij,ij->i", closest, closest) > r * r
        for cx, cy, c, s, hx, hy, _ in self._rectangles:
            u0 = c * (a[:, 0] - cx) + s * (a[:, 1] - cy)
            v0 = -s * (a[:, 0] - cx) + c * (a[:, 1] - cy)
            du, dv = c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]
            t_in, t_out = np.zeros(len(a)), np.ones(len(a))
            miss = np.zeros(len(a), dtype=bool)
            for p, q in ((-du, u0 + hx), (du, hx - u0), (-dv, v0 + hy), (dv, hy - v0)):
                parallel = p == 0.0
                miss |= parallel & (q < 0.0)
                with np.errstate(divide="ignore", invalid="ignore"):
                    t = np.where(parallel, 0.0, q / np.where(parallel, 1.0, p))
                t_in = np.where(~parallel & (p < 0), np.maximum(t_in, t), t_in)
                t_out = np.where(~parallel & (p > 0), np.minimum(t_out, t), t_out)
            miss |= t_in > t_out
            free &= miss
        return free

    def path_free(self, points: np.ndarray) -> bool:
        """Whether every vertex and every segment of a polyline (N, 2) is in free space."""
        points = np.asarray(points, dtype=np.float64)[:, :2]
        if len(points) == 1:
            return self.is_free(*points[0])
        return bool(np.all(self.segments_free(points[:-1], points[1:])))

    # ------------------------------------------------------------------ optimum

    def shortest_path(self, start: Sequence[float], goal: Sequence[float],
                      circle_vertices: int = 360) -> tuple[np.ndarray, float]:
        """The visibility-graph shortest free path and its length (m).

        Circles are replaced by circumscribed regular polygons of ``circle_vertices`` corners
        (their edges lie outside the circle, so the path is free), rectangle corners are pushed
        out by a hair; the result is an upper bound on the true optimum that converges to it
        (360 corners: within about 1e-4 m on this map).
        """
        start_xy = self.require_free(start, "start")
        goal_xy = self.require_free(goal, "goal")
        epsilon = 1e-7
        nodes = [start_xy, goal_xy]
        for cx, cy, r, _ in self._circles:
            radius = (r + epsilon) / math.cos(math.pi / circle_vertices)
            angles = np.arange(circle_vertices) * 2 * math.pi / circle_vertices
            nodes.extend(np.stack([cx + radius * np.cos(angles), cy + radius * np.sin(angles)], axis=1))
        for cx, cy, c, s, hx, hy, _ in self._rectangles:
            for su, sv in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
                u, v = su * (hx + epsilon), sv * (hy + epsilon)
                nodes.append(np.array([cx + c * u - s * v, cy + s * u + c * v]))
        points = np.array(nodes)
        keep = np.array([True, True] + [self.is_free(*p) and self.in_bounds(*p) for p in points[2:]])
        points = points[keep]
        n = len(points)
        i, j = np.triu_indices(n, k=1)
        visible = self.segments_free(points[i], points[j])
        i, j = i[visible], j[visible]
        weights = np.linalg.norm(points[i] - points[j], axis=1)
        adjacency: list[list[tuple[int, float]]] = [[] for _ in range(n)]
        for a, b, w in zip(i.tolist(), j.tolist(), weights.tolist()):
            adjacency[a].append((b, w))
            adjacency[b].append((a, w))
        distance = np.full(n, np.inf)
        previous = np.full(n, -1)
        distance[0] = 0.0
        queue = [(0.0, 0)]
        while queue:
            d, node = heapq.heappop(queue)
            if node == 1:
                break
            if d > distance[node]:
                continue
            for other, w in adjacency[node]:
                if d + w < distance[other]:
                    distance[other] = d + w
                    previous[other] = node
                    heapq.heappush(queue, (d + w, other))
        if not math.isfinite(distance[1]):
            raise PlanningError(f"no free path from start {start_xy.tolist()} to goal {goal_xy.tolist()}")
        route = [1]
        while route[-1] != 0:
            route.append(int(previous[route[-1]]))
        return points[route[::-1]], float(distance[1])


def polyline_length(points: np.ndarray) -> float:
    """Sum of the distances between consecutive points of an (N, D) polyline."""
    points = np.asarray(points, dtype=np.float64)
    if len(points) < 2:
        return 0.0
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))


def densify(points: np.ndarray, spacing: float) -> np.ndarray:
    """Insert points along each segment so that no two consecutive points are over ``spacing`` apart."""
    if not (math.isfinite(spacing) and spacing > 0):
        raise ValueError(f"spacing = {spacing!r} must be a finite number > 0 (metres)")
    points = np.asarray(points, dtype=np.float64)
    out = [points[0]]
    for a, b in zip(points[:-1], points[1:]):
        pieces = max(1, int(math.ceil(np.linalg.norm(b - a) / spacing)))
        for k in range(1, pieces + 1):
            out.append(a + (b - a) * (k / pieces))
    return np.array(out)
