"""The world layout: the one source of truth for obstacles, start pose and goal areas.

Frames: world is right-handed Forward-Left-Up (x forward from the start, y left, z up);
the seafloor is the plane z = 0. Everything that needs the layout (the simulator's props,
the planners' 2D map, the scripted expert, the experiments' goals, the figures) reads it
from here.

Why these coordinates. The paper's scenario is a spot in HoloOcean's OpenWater map whose
exact coordinates are not published; we only know its figures and its trajectory lengths
(RRT* + PD: behind cone 16.7 m, cone-cylinder 8.4 m, cube-cone 10.2 m, far behind cone
25.3 m). We place a cone straight ahead, a cube ahead-left and a cylinder lying ahead-right,
and put the goals in the gaps between them, so that with the planners' 1 m inflation the
shortest collision-free 2D paths have those lengths (behind cone: around a 3 m inflated
circle, about 16.8 m; far behind cone about 25.3 m; the two gap goals nearly straight,
about 8.4 m and 10.2 m). The vehicle travels 2 m above the seafloor: the cube (3 m) and
the cylinder (top at 2.5 m) must be passed beside, not over; the cone (5 m tall) narrows
with height, so at travel depth it is smaller than its footprint on the map, as the paper
notes for its "behind cone" result. The cylinder is a capsule: a cylinder with rounded
(hemispherical) end caps, the geometry the paper blames for its unseen "near cylinder" result.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Literal

import numpy as np

ObstacleKind = Literal["cube", "cone", "cylinder"]


@dataclasses.dataclass(frozen=True)
class Obstacle:
    """A large shape standing or lying on the seafloor.

    cube: ``size`` = (edge,) , centred at ``position`` (x, y), resting on the seafloor.
    cone: ``size`` = (base radius, height), apex up.
    cylinder: ``size`` = (radius, half-length of the straight part), lying on the seafloor
    with its axis horizontal at ``yaw`` (rad from +x), hemispherical end caps.
    """

    name: str
    kind: ObstacleKind
    position: tuple[float, float]
    size: tuple[float, ...]
    yaw: float = 0.0
    rgba: tuple[float, float, float, float] = (0.8, 0.8, 0.8, 1.0)

    @property
    def height(self) -> float:
        if self.kind == "cube":
            return self.size[0]
        if self.kind == "cone":
            return self.size[1]
        return 2.0 * self.size[0]


@dataclasses.dataclass(frozen=True)
class Rectangle:
    """An axis-aligned (after ``yaw``) rectangle of the 2D footprint map."""

    center: tuple[float, float]
    half_extents: tuple[float, float]
    yaw: float = 0.0

    def inflated(self, margin: float) -> "Rectangle":
        hx, hy = self.half_extents
        return Rectangle(self.center, (hx + margin, hy + margin), self.yaw)

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        """Signed distance (negative inside) from (N, 2) points to the rectangle."""
        local = _to_local(np.asarray(points, float), self.center, self.yaw)
        q = np.abs(local) - np.asarray(self.half_extents)
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
        inside = np.minimum(np.max(q, axis=-1), 0.0)
        return outside + inside


@dataclasses.dataclass(frozen=True)
class Circle:
    """A circle of the 2D footprint map."""

    center: tuple[float, float]
    radius: float

    def inflated(self, margin: float) -> "Circle":
        return Circle(self.center, self.radius + margin)

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        return np.linalg.norm(np.asarray(points, float) - np.asarray(self.center), axis=-1) - self.radius


Shape2D = Rectangle | Circle


def _to_local(points: np.ndarray, center: tuple[float, float], yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    d = points - np.asarray(center)
    return np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], axis=-1)


@dataclasses.dataclass(frozen=True)
class GoalArea:
    """A box of goals: the paper's red cubes around red dots."""

    name: str
    center: tuple[float, float, float]
    half_extents: tuple[float, float, float] = (1.0, 1.0, 0.5)
    seen: bool = True
    label: str = ""

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        low = np.asarray(self.center) - np.asarray(self.half_extents)
        high = np.asarray(self.center) + np.asarray(self.half_extents)
        return rng.uniform(low, high)


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A world: obstacles, start pose and goal areas."""

    name: str
    obstacles: tuple[Obstacle, ...]
    start_position: tuple[float, float, float]
    start_yaw: float
    goal_areas: tuple[GoalArea, ...] = ()

    def goal_area(self, name: str) -> GoalArea:
        for area in self.goal_areas:
            if area.name == name:
                return area
        known = ", ".join(a.name for a in self.goal_areas) or "(none)"
        raise ValueError(f"goal area {name!r} is not in scenario {self.name!r}; known: {known}")

    @property
    def seen_areas(self) -> tuple[GoalArea, ...]:
        return tuple(a for a in self.goal_areas if a.seen)

    @property
    def unseen_areas(self) -> tuple[GoalArea, ...]:
        return tuple(a for a in self.goal_areas if not a.seen)

    def footprint(self, inflate: float = 0.0) -> tuple[Shape2D, ...]:
        """The 2D map for planners: each obstacle's base as rectangles and circles."""
        shapes: list[Shape2D] = []
        for obstacle in self.obstacles:
            shapes.extend(obstacle_footprint(obstacle))
        return tuple(s.inflated(inflate) for s in shapes)

    def clearance(self, points: np.ndarray, inflate: float = 0.0) -> np.ndarray:
        """Distance from (N, 2) points to the nearest footprint (negative inside one)."""
        points = np.atleast_2d(np.asarray(points, float))
        shapes = self.footprint(inflate)
        if not shapes:
            return np.full(len(points), np.inf)
        return np.min([s.signed_distance(points) for s in shapes], axis=0)


def obstacle_footprint(obstacle: Obstacle) -> tuple[Shape2D, ...]:
    """An obstacle's base on the seafloor as map primitives."""
    x, y = obstacle.position
    if obstacle.kind == "cube":
        half = obstacle.size[0] / 2.0
        return (Rectangle((x, y), (half, half), obstacle.yaw),)
    if obstacle.kind == "cone":
        return (Circle((x, y), obstacle.size[0]),)
    radius, half_length = obstacle.size
    dx, dy = half_length * math.cos(obstacle.yaw), half_length * math.sin(obstacle.yaw)
    return (
        Rectangle((x, y), (half_length, radius), obstacle.yaw),
        Circle((x + dx, y + dy), radius),
        Circle((x - dx, y - dy), radius),
    )


# --------------------------------------------------------------------------------------
# The paper's scenes.
# --------------------------------------------------------------------------------------

TRAVEL_ALTITUDE = 2.0  # m above the seafloor: the start depth and the planners' fixed depth

CUBE = Obstacle("cube", "cube", (10.0, 7.0), (3.0,), rgba=(0.85, 0.45, 0.2, 1.0))
CONE = Obstacle("cone", "cone", (10.0, 0.0), (2.0, 5.0), rgba=(0.9, 0.8, 0.25, 1.0))
CYLINDER = Obstacle("cylinder", "cylinder", (10.0, -5.75), (1.25, 3.0), rgba=(0.55, 0.6, 0.65, 1.0))

_Z = TRAVEL_ALTITUDE

# Seen (training) goal areas: in the gaps between obstacles and behind the cone.
NEAR_CUBE = GoalArea("near_cube", (9.5, 3.8, _Z), (0.6, 0.4, 0.3), True, "Near Cube")
BEHIND_CONE = GoalArea("behind_cone", (15.5, 0.0, _Z), (0.8, 1.0, 0.3), True, "Behind Cone")
NEAR_CYLINDER = GoalArea("near_cylinder", (8.0, -2.7, _Z), (0.6, 0.4, 0.3), True, "Near Cylinder")
# Unseen goal areas: farther in each direction (behind the cube, far behind the cone,
# behind the cylinder); never sampled in training or demonstrations.
BEHIND_CUBE = GoalArea("behind_cube", (10.0, 11.0, _Z), (0.8, 0.6, 0.3), False, "Near Cube")
FAR_BEHIND_CONE = GoalArea("far_behind_cone", (24.5, 0.0, _Z), (0.8, 1.0, 0.3), False, "Behind Cone")
BEHIND_CYLINDER = GoalArea("behind_cylinder", (10.0, -9.0, _Z), (0.8, 0.6, 0.3), False, "Near Cylinder")

TRAINING = Scenario(
    name="training",
    obstacles=(CUBE, CONE, CYLINDER),
    start_position=(0.0, 0.0, _Z),
    start_yaw=0.0,
    goal_areas=(NEAR_CUBE, BEHIND_CONE, NEAR_CYLINDER, BEHIND_CUBE, FAR_BEHIND_CONE, BEHIND_CYLINDER),
)

# The goal areas' names, seen (training) first, in the scenario's order: every protocol and table
# that lists them reads them here.
SEEN_AREAS: tuple[str, ...] = tuple(a.name for a in TRAINING.seen_areas)
UNSEEN_AREAS: tuple[str, ...] = tuple(a.name for a in TRAINING.unseen_areas)

OPEN_WATER = Scenario(
    name="open_water",
    obstacles=(),
    start_position=(0.0, 0.0, 4.0),
    start_yaw=0.0,
)

# The paper's trajectory-length goals (its Table: RRT* + PD vs. our method), exact points.
TRAJECTORY_GOALS: dict[str, tuple[float, float, float]] = {
    "behind_cone": BEHIND_CONE.center,
    "cone_cylinder": NEAR_CYLINDER.center,
    "cube_cone": NEAR_CUBE.center,
    "far_behind_cone": FAR_BEHIND_CONE.center,
}

SCENARIOS = {s.name: s for s in (TRAINING, OPEN_WATER)}


def get_scenario(name: str) -> Scenario:
    """Look a scenario up by name with a clear error for unknown names."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ValueError(f"unknown scenario {name!r}; known: {', '.join(SCENARIOS)}") from None
