"""Top-down pictures of the world with OpenCV: obstacles, start, goal areas and paths.

One generic drawer for every top-down figure of the kit (demo trajectories, the RRT*
baseline, the seen / unseen test trajectories), so they all share one look and one
world-to-pixel transform. World frame is Forward-Left-Up; the picture shows world +x to
the right and world +y up (the start on the left, the obstacles ahead of it), metres
converted at ``pixels_per_metre``. Colours are OpenCV BGR tuples.

Typical use::

    canvas = TopDown.around(scenario, margin=2.0)
    canvas.draw_scenario(scenario, inflate=1.0)
    canvas.draw_polyline(path_xy, (200, 60, 20))
    canvas.save(paths.figures_dir() / "my_figure.png")
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Iterable, Sequence

import cv2
import numpy as np

from paper_repro import atomic
from paper_repro.scenario import Circle, GoalArea, Rectangle, Scenario, Shape2D, obstacle_footprint

WHITE = (255, 255, 255)
BLACK = (0, 0, 0)
GRID = (235, 235, 235)
OBSTACLE_FILL = (170, 170, 170)
OBSTACLE_EDGE = (80, 80, 80)
INFLATED_EDGE = (150, 150, 150)
START = (40, 160, 40)  # green dot, as the paper's scenario figure
GOAL_AREA = (60, 60, 220)  # red boxes around red dots
UNSEEN_AREA = (200, 110, 200)

# Distinct BGR colours for many polylines (cycled).
PALETTE = ((180, 119, 31), (14, 127, 255), (44, 160, 44), (40, 39, 214), (189, 103, 148),
           (75, 86, 140), (194, 119, 227), (127, 127, 127), (34, 189, 188), (207, 190, 23))


class TopDown:
    """A white canvas covering the world box [x_min, x_max] x [y_min, y_max] (metres)."""

    def __init__(self, bounds: tuple[float, float, float, float], pixels_per_metre: float = 30.0):
        x_min, x_max, y_min, y_max = map(float, bounds)
        if not (x_max > x_min and y_max > y_min):
            raise ValueError(f"bounds {bounds!r} must be (x_min, x_max, y_min, y_max) with x_max > x_min "
                             "and y_max > y_min")
        if not pixels_per_metre > 0:
            raise ValueError(f"pixels_per_metre = {pixels_per_metre!r} must be > 0")
        self.bounds = (x_min, x_max, y_min, y_max)
        self.scale = float(pixels_per_metre)
        self.width = int(math.ceil((x_max - x_min) * self.scale))
        self.height = int(math.ceil((y_max - y_min) * self.scale))
        self.image = np.full((self.height, self.width, 3), 255, np.uint8)

    @classmethod
    def around(cls, scenario: Scenario, points: np.ndarray | None = None, margin: float = 2.0,
               pixels_per_metre: float = 30.0, include_unseen: bool = True) -> "TopDown":
        """A canvas fitting the scenario's obstacles, start, goal areas and optional extra points."""
        xy = [np.asarray(scenario.start_position[:2])[None]]
        for obstacle in scenario.obstacles:
            for shape in obstacle_footprint(obstacle):
                xy.append(_shape_outline(shape))
        for area in scenario.goal_areas:
            if area.seen or include_unseen:
                c, h = np.asarray(area.center[:2]), np.asarray(area.half_extents[:2])
                xy.append(np.array([c - h, c + h]))
        if points is not None and len(points):
            xy.append(np.asarray(points, float).reshape(-1, 2))
        allxy = np.concatenate(xy)
        low, high = allxy.min(axis=0) - margin, allxy.max(axis=0) + margin
        return cls((low[0], high[0], low[1], high[1]), pixels_per_metre)

    # ------------------------------------------------------------------ transform

    def to_pixels(self, points: np.ndarray) -> np.ndarray:
        """World (..., 2) [x, y] to integer pixel (..., 2) [column, row]."""
        points = np.asarray(points, float)
        x_min, _, _, y_max = self.bounds
        column = (points[..., 0] - x_min) * self.scale
        row = (y_max - points[..., 1]) * self.scale
        return np.round(np.stack([column, row], axis=-1)).astype(np.int32)

    def to_world(self, pixels: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`to_pixels` (pixel centres to world [x, y])."""
        pixels = np.asarray(pixels, float)
        x_min, _, _, y_max = self.bounds
        return np.stack([x_min + pixels[..., 0] / self.scale, y_max - pixels[..., 1] / self.scale], axis=-1)

    # ------------------------------------------------------------------ drawing

    def draw_grid(self, spacing: float = 1.0, color=GRID) -> "TopDown":
        """Light metre grid lines (every ``spacing`` m)."""
        x_min, x_max, y_min, y_max = self.bounds
        for x in np.arange(math.ceil(x_min / spacing) * spacing, x_max, spacing):
            c = self.to_pixels([x, 0.0])[0]
            cv2.line(self.image, (int(c), 0), (int(c), self.height - 1), color, 1)
        for y in np.arange(math.ceil(y_min / spacing) * spacing, y_max, spacing):
            r = self.to_pixels([0.0, y])[1]
            cv2.line(self.image, (0, int(r)), (self.width - 1, int(r)), color, 1)
        return self

    def draw_shape(self, shape: Shape2D, color=OBSTACLE_EDGE, thickness: int = 2,
                   fill=None, dashed: bool = False) -> "TopDown":
        """A footprint rectangle or circle: filled with ``fill`` (if given), outlined in ``color``."""
        world = _shape_outline(shape)
        outline = self.to_pixels(world)
        if fill is not None:
            cv2.fillPoly(self.image, [outline], fill, cv2.LINE_AA)
        if dashed:  # dashes of ~0.25 m along the closed outline
            dashes = self.to_pixels(_resample_closed(world, 0.25))
            closed = np.concatenate([dashes, dashes[:1]])
            for i in range(0, len(closed) - 1, 2):
                cv2.line(self.image, tuple(map(int, closed[i])), tuple(map(int, closed[i + 1])), color,
                         thickness, cv2.LINE_AA)
        else:
            cv2.polylines(self.image, [outline], True, color, thickness, cv2.LINE_AA)
        return self

    def draw_scenario(self, scenario: Scenario, inflate: float = 0.0, goal_areas: bool = True,
                      include_unseen: bool = False, labels: bool = True, obstacles: bool = True) -> "TopDown":
        """Obstacle footprints (filled), their ``inflate``-m outlines (dashed), start and goal areas.

        ``obstacles=False`` draws only the start and goal areas (e.g. again, on top of paths).
        """
        for obstacle in scenario.obstacles if obstacles else ():
            shapes = obstacle_footprint(obstacle)
            rgba = obstacle.rgba
            fill = tuple(int(255 * (0.45 + 0.55 * v)) for v in (rgba[2], rgba[1], rgba[0]))
            for shape in shapes:
                self.draw_shape(shape, OBSTACLE_EDGE, 1, fill=fill)
            if inflate > 0:
                for shape in shapes:
                    self.draw_shape(shape.inflated(inflate), INFLATED_EDGE, 1, dashed=True)
            if labels:
                self.draw_text(obstacle.name, np.asarray(obstacle.position) + [-0.6, 0.0], OBSTACLE_EDGE, 0.45)
        if goal_areas:
            for area in scenario.goal_areas:
                if area.seen or include_unseen:
                    self.draw_goal_area(area, GOAL_AREA if area.seen else UNSEEN_AREA, label=labels)
        self.draw_start(scenario.start_position[:2])
        return self

    def draw_goal_area(self, area: GoalArea, color=GOAL_AREA, label: bool = True) -> "TopDown":
        """The area's box (its x-y extent) and a dot at its centre."""
        c, h = np.asarray(area.center[:2]), np.asarray(area.half_extents[:2])
        top_left, bottom_right = self.to_pixels(c + [-h[0], h[1]]), self.to_pixels(c + [h[0], -h[1]])
        cv2.rectangle(self.image, tuple(map(int, top_left)), tuple(map(int, bottom_right)), color, 2, cv2.LINE_AA)
        self.draw_point(c, color, radius=4)
        if label:
            self.draw_text(area.name, c + [-h[0], h[1] + 0.25], color, 0.4)
        return self

    def draw_start(self, xy: Sequence[float], color=START) -> "TopDown":
        return self.draw_point(xy, color, radius=7)

    def draw_point(self, xy: Sequence[float], color, radius: int = 4, filled: bool = True) -> "TopDown":
        c = self.to_pixels(np.asarray(xy, float)[:2])
        cv2.circle(self.image, (int(c[0]), int(c[1])), radius, color, -1 if filled else 2, cv2.LINE_AA)
        return self

    def draw_polyline(self, points: np.ndarray, color, thickness: int = 2) -> "TopDown":
        """A path through world points (N, >=2); only x and y are used."""
        points = np.asarray(points, float)
        if len(points) >= 2:
            cv2.polylines(self.image, [self.to_pixels(points[:, :2])], False, color, thickness, cv2.LINE_AA)
        return self

    def draw_polylines(self, paths: Iterable[np.ndarray], colors: Sequence | None = None,
                       thickness: int = 2) -> "TopDown":
        """Many paths, coloured from ``colors`` (default: the palette, cycled)."""
        for i, path in enumerate(paths):
            color = colors[i] if colors is not None else PALETTE[i % len(PALETTE)]
            self.draw_polyline(path, color, thickness)
        return self

    def draw_text(self, text: str, xy: Sequence[float], color=BLACK, scale: float = 0.5) -> "TopDown":
        c = self.to_pixels(np.asarray(xy, float)[:2])
        cv2.putText(self.image, text, (int(c[0]), int(c[1])), cv2.FONT_HERSHEY_SIMPLEX, scale, color, 1, cv2.LINE_AA)
        return self

    def draw_title(self, text: str, color=BLACK) -> "TopDown":
        """One line of text on a white band at the top."""
        cv2.rectangle(self.image, (0, 0), (self.width - 1, 28), WHITE, -1)
        cv2.putText(self.image, text, (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.55, color, 1, cv2.LINE_AA)
        return self

    def draw_legend(self, entries: Sequence[tuple[str, tuple[int, int, int]]]) -> "TopDown":
        """Coloured swatches with labels in the bottom-left corner."""
        y = self.height - 10 - 18 * (len(entries) - 1)
        for label, color in entries:
            cv2.rectangle(self.image, (10, y - 9), (24, y + 3), color, -1)
            cv2.putText(self.image, label, (30, y + 2), cv2.FONT_HERSHEY_SIMPLEX, 0.42, BLACK, 1, cv2.LINE_AA)
            y += 18
        return self

    def draw_scale_bar(self, metres: float = 5.0) -> "TopDown":
        """A scale bar of ``metres`` in the bottom-right corner."""
        length = int(round(metres * self.scale))
        x1, y = self.width - 12, self.height - 14
        cv2.line(self.image, (x1 - length, y), (x1, y), BLACK, 2)
        cv2.putText(self.image, f"{metres:g} m", (x1 - length, y - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.42, BLACK, 1,
                    cv2.LINE_AA)
        return self

    def save(self, path: str | Path) -> Path:
        """Write the picture as PNG (folders created); returns the path."""
        return atomic.write_png(path, self.image)


def _resample_closed(outline: np.ndarray, spacing: float) -> np.ndarray:
    """Points every ``spacing`` metres along a closed outline (for dashed lines)."""
    closed = np.concatenate([outline, outline[:1]])
    lengths = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
    n = max(4, int(round(cumulative[-1] / spacing)))
    s = np.linspace(0.0, cumulative[-1], n, endpoint=False)
    return np.stack([np.interp(s, cumulative, closed[:, k]) for k in range(2)], axis=-1)


def _shape_outline(shape: Shape2D, segments: int = 64) -> np.ndarray:
    """A closed outline (N, 2) of a footprint shape in world coordinates."""
    if isinstance(shape, Circle):
        angles = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
        return np.asarray(shape.center) + shape.radius * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    if isinstance(shape, Rectangle):
        hx, hy = shape.half_extents
        corners = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        c, s = math.cos(shape.yaw), math.sin(shape.yaw)
        return np.asarray(shape.center) + corners @ np.array([[c, s], [-s, c]])
    raise TypeError(f"unknown footprint shape {shape!r}; expected Rectangle or Circle")
