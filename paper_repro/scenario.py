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

import colorsys
import dataclasses
import math
from typing import Literal

import numpy as np

ObstacleKind = Literal["cube", "box", "cone", "cylinder"]


@dataclasses.dataclass(frozen=True)
class Obstacle:
    """A large shape standing or lying on the seafloor.

    cube: ``size`` = (edge,) , centred at ``position`` (x, y), resting on the seafloor.
    box: ``size`` = (length along ``yaw``, width, height), a stretched cube, resting on the seafloor.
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
        if self.kind == "box":
            return self.size[2]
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
    # Paint every obstacle a new colour (:func:`random_obstacle_rgba`) at each episode's start, drawn
    # from the env's random state: the geometry stays, only the look changes from episode to episode.
    random_colours: bool = False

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
    if obstacle.kind == "box":
        return (Rectangle((x, y), (obstacle.size[0] / 2.0, obstacle.size[1] / 2.0), obstacle.yaw),)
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

# --------------------------------------------------------------------------------------
# Occlusion: the straight line from the start to a goal runs through an obstacle.
# --------------------------------------------------------------------------------------

# A straight line counts as blocked when it passes at least this far inside an obstacle's
# cross-section: the hull's half-diagonal in the plane (sim/vehicle.py HULL_SIZE 0.7 x 0.5 m:
# 0.43 m), so no part of the vehicle could slip past on the straight line either.
OCCLUSION_MARGIN = 0.45  # m
_LINE_STEP = 0.05  # m between the points checked along a line (a sampled depth is never deeper than the true one)


def cross_section(obstacle: Obstacle, z: float) -> tuple[Shape2D, ...]:
    """An obstacle's horizontal cut at height ``z`` (empty above it): what a vehicle at ``z`` meets.

    Why not the footprint: the cone narrows with height and the lying capsule is round, so at
    travel depth both are smaller than their bases on the map."""
    x, y = obstacle.position
    if obstacle.kind == "cube":
        half = obstacle.size[0] / 2.0
        return (Rectangle((x, y), (half, half), obstacle.yaw),) if 0.0 <= z < obstacle.size[0] else ()
    if obstacle.kind == "box":
        return obstacle_footprint(obstacle) if 0.0 <= z < obstacle.height else ()
    if obstacle.kind == "cone":
        radius, height = obstacle.size
        return (Circle((x, y), radius * (1.0 - z / height)),) if 0.0 <= z < height else ()
    radius, half_length = obstacle.size
    if abs(z - radius) >= radius:
        return ()
    width = math.sqrt(radius**2 - (z - radius) ** 2)
    dx, dy = half_length * math.cos(obstacle.yaw), half_length * math.sin(obstacle.yaw)
    return (Rectangle((x, y), (half_length, width), obstacle.yaw),
            Circle((x + dx, y + dy), width), Circle((x - dx, y - dy), width))


def line_depth(obstacles: tuple[Obstacle, ...], start_xy, goal_xy, z: float) -> np.ndarray | float:
    """How deep (m) the straight segment from ``start_xy`` to ``goal_xy`` runs into the deepest
    obstacle's cross-section at height ``z`` (<= 0: it misses every obstacle). ``goal_xy`` may be
    (G, 2+) goals at once: then one depth per goal."""
    a = np.asarray(start_xy, float)[:2]
    goals = np.asarray(goal_xy, float)
    b = np.atleast_2d(goals)[:, :2]
    n = max(2, int(math.ceil(np.max(np.linalg.norm(b - a, axis=1)) / _LINE_STEP)) + 1)
    points = a + np.linspace(0.0, 1.0, n)[None, :, None] * (b - a)[:, None, :]  # (G, n, 2)
    shapes = [shape for obstacle in obstacles for shape in cross_section(obstacle, z)]
    if not shapes:
        depth = np.full(len(b), -math.inf)
    else:
        depth = -np.min([shape.signed_distance(points).min(axis=1) for shape in shapes], axis=0)
    return depth if goals.ndim > 1 else float(depth[0])


def area_points(area: GoalArea, per_axis: int = 5) -> np.ndarray:
    """A grid of (per_axis^2 x 2) points over a goal area's box, corners included: the goals to check."""
    low = np.asarray(area.center) - np.asarray(area.half_extents)
    high = np.asarray(area.center) + np.asarray(area.half_extents)
    xs, ys = (np.linspace(low[i], high[i], per_axis) for i in (0, 1))
    grid = np.stack(np.meshgrid(xs, ys, [low[2], high[2]], indexing="ij"), axis=-1)
    return grid.reshape(-1, 3)


def area_occluded(scenario: Scenario, area: GoalArea, margin: float = OCCLUSION_MARGIN, per_axis: int = 5) -> bool:
    """Whether the straight line from the start to every goal of ``area`` runs at least ``margin``
    deep into an obstacle, at the start's and at the goal's height (the line's heights lie between)."""
    start = np.asarray(scenario.start_position)
    goals = area_points(area, per_axis)
    for z in sorted({float(start[2]), *goals[:, 2].tolist()}):
        chosen = goals if z == start[2] else goals[goals[:, 2] == z]
        if np.min(line_depth(scenario.obstacles, start, chosen, z)) < margin:
            return False
    return True


# Occluded variants of the unseen areas: the paper's "behind cube" area is reached by a nearly
# straight line that clears the cube's corner by ~0.6 m, so these sit on the line from the start
# through the obstacle's centre, where the obstacle blocks every straight approach
# (tests/test_layouts.py checks every goal of each). Rows of their own, not in the paper's tables.
BEHIND_CUBE_OCCLUDED = GoalArea("behind_cube_occluded", (13.7, 9.6, _Z), (0.6, 0.6, 0.3), False,
                                "Behind Cube (occluded)")
BEHIND_CYLINDER_OCCLUDED = GoalArea("behind_cylinder_occluded", (15.2, -8.7, _Z), (0.6, 0.6, 0.3), False,
                                    "Behind Cylinder (occluded)")
OCCLUDED_AREAS = (BEHIND_CUBE_OCCLUDED, BEHIND_CYLINDER_OCCLUDED)

# The paper's scene with the occluded areas added: a scenario of its own so that the paper's
# (its goal areas set the planners' map bounds and the figures) stays exactly as it was.
TRAINING_OCCLUDED = dataclasses.replace(TRAINING, name="training_occluded",
                                        goal_areas=TRAINING.goal_areas + OCCLUDED_AREAS)

# The same scene with the lying capsule painted the cube's orange: the colour diagnostic of
# ``experiments/table_colours.py`` (does a policy avoid the capsule by its shape, or by its colour?).
TRAINING_OCCLUDED_ORANGE_CAPSULE = dataclasses.replace(
    TRAINING_OCCLUDED, name="training_occluded_orange_capsule",
    obstacles=tuple(dataclasses.replace(o, rgba=CUBE.rgba) if o.kind == "cylinder" else o
                    for o in TRAINING_OCCLUDED.obstacles))

# The same scene with every obstacle a new random colour on each episode, drawn as the colour layouts
# draw theirs: the second colour diagnostic (does a policy know the paper's scene by its colours?).
TRAINING_OCCLUDED_RANDOM_COLOURS = dataclasses.replace(TRAINING_OCCLUDED, name="training_occluded_random_colours",
                                                       random_colours=True)

# The paper's scene itself so, its areas as they are: what ``randomised_colours_plus_recoloured_training``
# mixes in, and the scene its demos (``DemoConfig(scenario="training_random_colours")``) fly in.
TRAINING_RANDOM_COLOURS = dataclasses.replace(TRAINING, name="training_random_colours", random_colours=True)

DEMO_FIXED_SCENES = (TRAINING.name, TRAINING_RANDOM_COLOURS.name)  # the fixed scenes demos fly in

SCENARIOS = {s.name: s for s in (TRAINING, OPEN_WATER, TRAINING_OCCLUDED, TRAINING_OCCLUDED_ORANGE_CAPSULE,
                                 TRAINING_OCCLUDED_RANDOM_COLOURS, TRAINING_RANDOM_COLOURS)}


def get_scenario(name: str) -> Scenario:
    """Look a scenario up by name with a clear error for unknown names.

    A randomised family's name (``randomised``, ``randomised_<N>``, ``randomised_capsule``,
    ``randomised_dense``, ``randomised_boxes``) gives its first layout, the representative whose
    goal-area names every layout of the family shares."""
    scenes = randomised_scenes(name)
    if scenes is not None:
        return scenes.layout(0)
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ValueError(f"unknown scenario {name!r}; known: {', '.join(SCENARIOS)}, "
                         f"{RANDOMISED}, {RANDOMISED}_<N> (N >= 1 layouts), {RANDOMISED}_capsule, "
                         f"{RANDOMISED}_dense, {RANDOMISED}{BOXES_SUFFIX}, {RANDOMISED}{COLOURS_SUFFIX}, "
                         f"{RANDOMISED}{PLUS_TRAINING_SUFFIX}, {RANDOMISED}{COLOURS_SUFFIX}{PLUS_TRAINING_SUFFIX}, "
                         f"{RANDOMISED}{COLOURS_SUFFIX}{GAPS_SUFFIX}") from None


# --------------------------------------------------------------------------------------
# Randomised scenes: seeded layouts of the paper's training primitives.
# --------------------------------------------------------------------------------------

RANDOMISED = "randomised"
# Layout seeds below this are training layouts; held-out benchmark layouts use seeds from it on.
HELD_OUT_LAYOUT_SEED = 1_000_000
LAYOUT_GOAL_AREAS = ("behind_first", "behind_second")  # every layout's goal areas, by these names
LAYOUT_START_HALF_RANGE = 2.0  # m: the start is drawn in [-2, 2]^2 around the origin
LAYOUT_OBSTACLES = (3, 5)  # obstacles per layout, inclusive
LAYOUT_DISTANCE = (6.0, 14.0)  # m from the start to an obstacle's centre
# Dense layouts (a benchmark set, never trained on): twice the obstacles, over a wider ring, by the
# same rules (gaps, occluded goals), so paths thread between obstacles instead of passing one.
LAYOUT_OBSTACLES_DENSE = (6, 8)
LAYOUT_DISTANCE_DENSE = (5.0, 16.0)
# Between two obstacles' bounding circles: twice the scripted expert's clearance (1 m, ExpertConfig)
# plus room, so the footprints inflated by the clearance never touch. Disjoint convex obstacles
# leave the plane connected, so every draw is solvable by construction (RRT* confirms it:
# planning/layouts.py).
LAYOUT_GAP = 2.5  # m
LAYOUT_GOAL_CLEARANCE = 1.5  # m from every footprint to each goal (the expert flies 1 m clear)
LAYOUT_BEHIND = (2.0, 3.5)  # m from an obstacle's bounding circle to the goal area's centre
LAYOUT_AREA_HALF_EXTENTS = ((0.6, 0.6, 0.3), (0.35, 0.35, 0.3))  # the larger first, if occluded
MAX_LAYOUT_DRAWS = 1000
# Sizes: cubes and cones as tall as the paper's (the vehicle passes beside them at travel depth,
# never over); the capsule at least as thick as the paper's cylinder (its top above travel depth).
CUBE_EDGE = (2.8, 4.0)  # m
CONE_RADIUS, CONE_HEIGHT = (1.5, 2.5), (4.5, 6.0)  # m
CAPSULE_RADIUS, CAPSULE_HALF_LENGTH = (1.3, 1.6), (1.5, 3.0)  # m
# ``randomised_boxes``: the cubes stretched into boxes up to as long and as low as the paper's lying
# cylinder (8.5 m over its caps, its top 0.5 m above travel depth), so that a goal straight behind one
# lies past its far end rather than its corner, as behind the cylinder. Cubes and cones alone never
# show that, and every policy trained on them clipped the cylinder on the way to the goals behind it.
BOX_LENGTH, BOX_WIDTH, BOX_HEIGHT = (3.0, 9.0), (2.0, 3.5), (2.6, 4.0)  # m
# ``randomised_plus_training``: randomised layouts with the paper's scene mixed in. A policy trained on
# layouts alone never meets the scene it is benchmarked in first (its seen areas, the lying capsule
# that no layout of cubes and cones holds); domain randomisation keeps the nominal scene among its
# draws, here a quarter of the resets, flying to the paper's seen areas (never its unseen ones).
PLUS_TRAINING_SUFFIX = "_plus_training"
# ``randomised_colours_plus_recoloured_training``: the colour layouts with the paper's scene mixed in as
# above, but in new random colours each episode (``TRAINING_RANDOM_COLOURS``). Mixed in as it is, the
# scene is the one draw whose colours never change, so a policy can tell it from the layouts by its look
# and fly it by rote; repainted, only its geometry sets it apart.
PLUS_RECOLOURED_TRAINING_SUFFIX = "_plus_recoloured_training"
BOXES_SUFFIX = "_boxes"
# ``randomised_capsule``: layouts that also hold the lying capsule, the benchmark set (c)'s family. Its
# training seeds (below HELD_OUT_LAYOUT_SEED) train a policy on the cylinder's shape: every policy
# trained without it flew into the paper's cylinder on the way to the occluded area behind it.
CAPSULE_SUFFIX = "_capsule"
# ``randomised_colours``: the plain family's layouts (the same geometry, seed for seed) with every obstacle
# in a random colour, drawn from a stream of its own. Cubes and cones always come orange and yellow, and
# every policy trained on them flew into the paper's grey-blue capsule; the same policy avoided it
# recoloured orange, so the colour, not the shape, was what they had learned to avoid.
COLOURS_SUFFIX = "_colours"
# ``randomised_colours_gaps``: the colour layouts with a third goal area in the gap between two
# obstacles (``between``). The paper's seen areas "near cube" and "near cylinder" lie in such gaps,
# 0.7-1.3 m from the nearest obstacle at their edge, while every behind-goal of a layout keeps
# LAYOUT_GOAL_CLEARANCE (1.5 m); the colour policies, trained on those alone, flew into the obstacle
# beside the paper's near areas. A layout of this family is the first draw of the colour layouts' seed
# that also has such a gap (about one draw in three has).
GAPS_SUFFIX = "_gaps"
GAP_GOAL_AREA = "between"
GAP_CLEARANCE = (1.2, 2.0)  # m from the gap area's centre to both obstacles (the paper's near areas: 1.36, 1.7)
GAP_POINT_CLEARANCE = 0.6  # m: the least from any goal of the area to a footprint (the paper's: 0.69)
GAP_AREA_HALF_EXTENTS = (0.6, 0.4, 0.3)  # the paper's near areas'
_GAP_BALANCE = 0.05  # m: how equal the two obstacles' distances from the gap's centre must be
OBSTACLE_VALUE = (0.25, 0.95)  # the HSV value (brightness) of a random obstacle colour; hue and saturation: any
DEMO_LAYOUT_FAMILIES = (RANDOMISED, RANDOMISED + BOXES_SUFFIX, RANDOMISED + CAPSULE_SUFFIX,
                        RANDOMISED + COLOURS_SUFFIX, RANDOMISED + COLOURS_SUFFIX + GAPS_SUFFIX)  # demos' families

TRAINING_SCENE_SHARE = 0.25


@dataclasses.dataclass(frozen=True)
class RandomisedScenes:
    """A randomised family: ``layouts`` distinct training layouts (0: any), with the capsule or not,
    dense or not, boxes instead of cubes or not, in random colours or not; ``training_share``: the
    share of resets that fly in the paper's scene instead, as it is or (``recoloured_training``) in new
    random colours each episode; with ``gaps``, each layout also has a goal area between two obstacles."""

    capsule: bool = False
    layouts: int = 0
    dense: bool = False
    training_share: float = 0.0
    boxes: bool = False
    colours: bool = False
    recoloured_training: bool = False
    gaps: bool = False

    @property
    def goal_areas(self) -> tuple[str, ...]:
        """Every layout's goal areas, by name."""
        return LAYOUT_GOAL_AREAS + ((GAP_GOAL_AREA,) if self.gaps else ())

    @property
    def training_scene(self) -> Scenario:
        """The paper's scene the family mixes in (``training_share``)."""
        return TRAINING_RANDOM_COLOURS if self.recoloured_training else TRAINING

    def layout(self, layout_seed: int) -> "Scenario":
        """Layout ``layout_seed`` of this family (:func:`random_layout`)."""
        return random_layout(layout_seed, capsule=self.capsule, dense=self.dense, boxes=self.boxes,
                             colours=self.colours, gaps=self.gaps)


def randomised_scenes(name: str) -> RandomisedScenes | None:
    """The family a scenario name asks for, or None for a fixed scenario's name.

    ``randomised``: any training layout of cubes and cones; ``randomised_<N>``: the first N
    (seeds 0..N-1); ``randomised_capsule``: layouts that also hold the lying capsule;
    ``randomised_dense``: layouts of 6-8 cubes and cones (a benchmark set);
    ``randomised_boxes``: layouts of boxes (stretched cubes, :data:`BOX_LENGTH`) and cones;
    ``randomised_colours``: the ``randomised`` layouts with every obstacle in a random colour;
    ``randomised_plus_training``: any training layout, or with probability
    :data:`TRAINING_SCENE_SHARE` the paper's scene and its seen areas;
    ``randomised_colours_plus_training``: the colours' layouts with the paper's scene mixed in so;
    ``randomised_colours_plus_recoloured_training``: the same with the paper's scene in random colours;
    ``randomised_colours_gaps``: the colours' layouts with a goal area between two obstacles too."""
    if not isinstance(name, str) or not name.startswith(RANDOMISED):
        return None
    rest = name[len(RANDOMISED):]
    if rest == "":
        return RandomisedScenes()
    if rest == PLUS_TRAINING_SUFFIX:
        return RandomisedScenes(training_share=TRAINING_SCENE_SHARE)
    if rest == CAPSULE_SUFFIX:
        return RandomisedScenes(capsule=True)
    if rest == "_dense":
        return RandomisedScenes(dense=True)
    if rest == BOXES_SUFFIX:
        return RandomisedScenes(boxes=True)
    if rest == COLOURS_SUFFIX:
        return RandomisedScenes(colours=True)
    if rest == COLOURS_SUFFIX + PLUS_TRAINING_SUFFIX:
        return RandomisedScenes(colours=True, training_share=TRAINING_SCENE_SHARE)
    if rest == COLOURS_SUFFIX + PLUS_RECOLOURED_TRAINING_SUFFIX:
        return RandomisedScenes(colours=True, training_share=TRAINING_SCENE_SHARE, recoloured_training=True)
    if rest == COLOURS_SUFFIX + GAPS_SUFFIX:
        return RandomisedScenes(colours=True, gaps=True)
    if rest.startswith("_") and rest[1:].isascii() and rest[1:].isdigit() and not rest[1:].startswith("0") \
            and int(rest[1:]) <= HELD_OUT_LAYOUT_SEED:
        return RandomisedScenes(layouts=int(rest[1:]))
    raise ValueError(f"scenario {name!r} is not allowed: use {RANDOMISED!r}, {RANDOMISED}_<N> with N in "
                     f"[1, {HELD_OUT_LAYOUT_SEED}] (the first N training layouts), {RANDOMISED}_capsule, "
                     f"{RANDOMISED}_dense, {RANDOMISED}{BOXES_SUFFIX}, {RANDOMISED}{COLOURS_SUFFIX}, "
                     f"{RANDOMISED}{PLUS_TRAINING_SUFFIX}, {RANDOMISED}{COLOURS_SUFFIX}{PLUS_TRAINING_SUFFIX}, "
                     f"{RANDOMISED}{COLOURS_SUFFIX}{PLUS_RECOLOURED_TRAINING_SUFFIX} or "
                     f"{RANDOMISED}{COLOURS_SUFFIX}{GAPS_SUFFIX}")


def check_layout_seed(seed, what: str = "layout_seed") -> int:
    """A layout seed as an int: any non-negative integer (training and held-out alike)."""
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"{what} = {seed!r} is not allowed: use a non-negative integer (training layouts "
                         f"0..{HELD_OUT_LAYOUT_SEED - 1}, held-out from {HELD_OUT_LAYOUT_SEED})")
    return int(seed)


def check_training_layout_seed(seed, what: str = "layout_seed") -> int:
    """A training entry point's layout seed: below :data:`HELD_OUT_LAYOUT_SEED`, else an error."""
    seed = check_layout_seed(seed, what)
    if seed >= HELD_OUT_LAYOUT_SEED:
        raise ValueError(f"{what} = {seed} is a held-out benchmark layout; training uses layout seeds "
                         f"0..{HELD_OUT_LAYOUT_SEED - 1} only")
    return seed


def random_layout(layout_seed: int, capsule: bool = False, skip: int = 0, dense: bool = False,
                  boxes: bool = False, colours: bool = False, gaps: bool = False) -> Scenario:
    """Layout ``layout_seed``: 3-5 cubes and cones (6-8 if ``dense``; one of them the lying capsule
    if ``capsule``; boxes instead of cubes if ``boxes``) of random sizes, positions and yaws, a random
    start and two goal areas behind obstacles; with ``colours``, the same layout with every obstacle
    in a random colour (:func:`recoloured`); with ``gaps``, only draws that also have a gap between two
    obstacles count, and the layout gets a third goal area there (:func:`_area_between`).

    Draw ``d`` of a seed comes from ``SeedSequence([seed, capsule, d])`` alone (``[seed, capsule, d,
    1]`` if ``dense``, then ``2`` if ``boxes``: streams of their own, so the other layouts stay as they
    were); a draw that breaks
    a rule (obstacles too close, a goal not occluded or too near a footprint) is redrawn, and the
    first valid draw is the layout (``skip``: the one after ``skip`` valid draws, which is how the
    RRT* check in ``planning/layouts.py`` redraws). Same seed, same layout."""
    layout_seed = check_layout_seed(layout_seed)
    if isinstance(skip, bool) or not isinstance(skip, (int, np.integer)) or skip < 0:
        raise ValueError(f"skip = {skip!r} must be a non-negative integer")
    for flag, value in (("capsule", capsule), ("dense", dense), ("boxes", boxes), ("colours", colours),
                        ("gaps", gaps)):
        if not isinstance(value, (bool, np.bool_)):
            raise ValueError(f"{flag} = {value!r} is not allowed: use True or False")
    valid = 0
    for draw in range(MAX_LAYOUT_DRAWS):
        words = [layout_seed, int(bool(capsule)), draw] + ([1] if dense else []) + ([2] if boxes else [])
        layout = draw_layout(np.random.default_rng(np.random.SeedSequence(words)), layout_seed, bool(capsule),
                             bool(dense), bool(boxes))
        if layout is not None and gaps:
            layout = _with_gap_area(layout, layout_seed < HELD_OUT_LAYOUT_SEED)
        if layout is not None:
            if valid == skip:
                return recoloured(layout, np.random.default_rng(np.random.SeedSequence(words + [3]))) if colours \
                    else layout
            valid += 1
    raise RuntimeError(f"layout seed {layout_seed}: no valid layout in {MAX_LAYOUT_DRAWS} draws (skip={skip}, "
                       f"dense={bool(dense)}, boxes={bool(boxes)}, gaps={bool(gaps)})")


def draw_layout(rng: np.random.Generator, layout_seed: int, capsule: bool, dense: bool = False,
                boxes: bool = False) -> Scenario | None:
    """One raw draw of a layout, or None when it breaks a rule (see :func:`random_layout`)."""
    counts, distances = (LAYOUT_OBSTACLES_DENSE, LAYOUT_DISTANCE_DENSE) if dense else (LAYOUT_OBSTACLES, LAYOUT_DISTANCE)
    h = LAYOUT_START_HALF_RANGE
    start = np.array([rng.uniform(-h, h), rng.uniform(-h, h)])
    start_yaw = float(rng.uniform(-math.pi, math.pi))
    count = int(rng.integers(counts[0], counts[1] + 1))
    cube = "box" if boxes else "cube"
    kinds = ["cylinder" if capsule and i == 0 else (cube if rng.random() < 0.5 else "cone") for i in range(count)]
    obstacles: list[Obstacle] = []
    for index, kind in enumerate(kinds):
        size, yaw = _draw_size(rng, kind)
        reach = _bounding_radius(kind, size)
        distance, bearing = rng.uniform(*distances), rng.uniform(-math.pi, math.pi)
        centre = start + distance * np.array([math.cos(bearing), math.sin(bearing)])
        if distance < reach + LAYOUT_GAP:
            return None
        for other in obstacles:
            gap = np.linalg.norm(centre - np.asarray(other.position)) - reach - _bounding_radius(other.kind, other.size)
            if gap < LAYOUT_GAP:
                return None
        obstacles.append(Obstacle(f"{kind}_{index}", kind, (float(centre[0]), float(centre[1])), size, yaw,
                                  _LAYOUT_RGBA[kind]))
    seen = layout_seed < HELD_OUT_LAYOUT_SEED
    family = f"{RANDOMISED}{CAPSULE_SUFFIX if capsule else ''}{'_dense' if dense else ''}{BOXES_SUFFIX if boxes else ''}"
    base = Scenario(name=f"{family}_{layout_seed}", obstacles=tuple(obstacles),
                    start_position=(float(start[0]), float(start[1]), TRAVEL_ALTITUDE), start_yaw=start_yaw)
    areas: list[GoalArea] = []
    for obstacle in obstacles:  # in order: the capsule first, so a capsule layout hides a goal behind it
        if len(areas) == len(LAYOUT_GOAL_AREAS):
            break
        area = _area_behind(rng, base, obstacle, LAYOUT_GOAL_AREAS[len(areas)], seen)
        if area is not None:
            areas.append(area)
        elif capsule and obstacle.kind == "cylinder":
            return None
    if len(areas) < len(LAYOUT_GOAL_AREAS):
        return None
    return dataclasses.replace(base, goal_areas=tuple(areas))


_LAYOUT_RGBA = {"cube": CUBE.rgba, "box": CUBE.rgba, "cone": CONE.rgba, "cylinder": CYLINDER.rgba}


def random_obstacle_rgba(rng: np.random.Generator | np.random.RandomState) -> tuple[float, float, float, float]:
    """An opaque colour of uniform hue and saturation and a value in :data:`OBSTACLE_VALUE` (greys and
    the water's blues included)."""
    hue, saturation, value = rng.uniform(), rng.uniform(), rng.uniform(*OBSTACLE_VALUE)
    return (*map(float, colorsys.hsv_to_rgb(float(hue), float(saturation), float(value))), 1.0)


def recoloured(layout: Scenario, rng: np.random.Generator) -> Scenario:
    """``layout`` with each obstacle in a colour of :func:`random_obstacle_rgba`, and its name marked."""
    obstacles = tuple(dataclasses.replace(obstacle, rgba=random_obstacle_rgba(rng)) for obstacle in layout.obstacles)
    return dataclasses.replace(layout, name=layout.name.replace(RANDOMISED, RANDOMISED + COLOURS_SUFFIX, 1),
                               obstacles=obstacles)


def _draw_size(rng: np.random.Generator, kind: str) -> tuple[tuple[float, ...], float]:
    if kind == "cube":
        return (float(rng.uniform(*CUBE_EDGE)),), float(rng.uniform(0.0, math.pi / 2))
    if kind == "box":
        return (float(rng.uniform(*BOX_LENGTH)), float(rng.uniform(*BOX_WIDTH)), float(rng.uniform(*BOX_HEIGHT))), \
            float(rng.uniform(0.0, math.pi))
    if kind == "cone":
        return (float(rng.uniform(*CONE_RADIUS)), float(rng.uniform(*CONE_HEIGHT))), 0.0
    return (float(rng.uniform(*CAPSULE_RADIUS)), float(rng.uniform(*CAPSULE_HALF_LENGTH))), \
        float(rng.uniform(0.0, math.pi))


def _bounding_radius(kind: str, size: tuple[float, ...]) -> float:
    """The radius of the circle around an obstacle's footprint (any yaw)."""
    if kind == "cube":
        return size[0] / math.sqrt(2.0)
    if kind == "box":
        return math.hypot(size[0], size[1]) / 2.0
    if kind == "cone":
        return size[0]
    return size[0] + size[1]


def _area_behind(rng: np.random.Generator, layout: Scenario, obstacle: Obstacle, name: str,
                 seen: bool) -> GoalArea | None:
    """A goal area on the far side of ``obstacle`` from the start, occluded and clear, or None."""
    start = np.asarray(layout.start_position[:2])
    centre = np.asarray(obstacle.position)
    direction = (centre - start) / np.linalg.norm(centre - start)
    behind = _bounding_radius(obstacle.kind, obstacle.size) + rng.uniform(*LAYOUT_BEHIND)
    goal_xy = centre + behind * direction
    for half in LAYOUT_AREA_HALF_EXTENTS:
        area = GoalArea(name, (float(goal_xy[0]), float(goal_xy[1]), TRAVEL_ALTITUDE), half, seen,
                        f"Behind {obstacle.kind} ({name})")
        points = area_points(area)
        if np.min(layout.clearance(points[:, :2])) < LAYOUT_GOAL_CLEARANCE:
            return None
        if area_occluded(layout, area):
            return area
    return None


def _with_gap_area(layout: Scenario, seen: bool) -> Scenario | None:
    """``layout`` with its gap goal area appended (named for the gaps' family), or None without a gap."""
    area = _area_between(layout, seen)
    if area is None:
        return None
    return dataclasses.replace(layout, name=layout.name.replace(RANDOMISED, RANDOMISED + GAPS_SUFFIX, 1),
                               goal_areas=layout.goal_areas + (area,))


def _area_between(layout: Scenario, seen: bool) -> GoalArea | None:
    """A goal area in the gap between two obstacles, as the paper's near areas lie, or None.

    For each pair of obstacles (in order), the point on the line between their centres that is as far
    from one footprint as from the other; the first such centre with both distances in
    :data:`GAP_CLEARANCE`, no other obstacle nearer, and every goal of the area at least
    :data:`GAP_POINT_CLEARANCE` clear of every footprint."""
    obstacles = layout.obstacles
    for i, first in enumerate(obstacles):
        for second in obstacles[i + 1:]:
            centre = _equidistant_point(first, second)
            near, far = _footprint_distance(first, centre), _footprint_distance(second, centre)
            if abs(near - far) > _GAP_BALANCE or not GAP_CLEARANCE[0] <= near <= GAP_CLEARANCE[1]:
                continue
            if float(layout.clearance(centre[None])[0]) < min(near, far) - _GAP_BALANCE:
                continue
            area = GoalArea(GAP_GOAL_AREA, (float(centre[0]), float(centre[1]), TRAVEL_ALTITUDE),
                            GAP_AREA_HALF_EXTENTS, seen, f"Between {first.kind} and {second.kind}")
            if np.min(layout.clearance(area_points(area)[:, :2])) >= GAP_POINT_CLEARANCE:
                return area
    return None


def _footprint_distance(obstacle: Obstacle, point: np.ndarray) -> float:
    return min(float(shape.signed_distance(point[None])[0]) for shape in obstacle_footprint(obstacle))


def _equidistant_point(first: Obstacle, second: Obstacle, iterations: int = 24) -> np.ndarray:
    """The point on the segment between two centres equally far from both footprints (bisection: along
    the segment the first's distance grows and the second's shrinks)."""
    a, b = np.asarray(first.position, float), np.asarray(second.position, float)
    low, high = 0.0, 1.0
    for _ in range(iterations):
        middle = (low + high) / 2.0
        point = a + middle * (b - a)
        if _footprint_distance(first, point) < _footprint_distance(second, point):
            low = middle
        else:
            high = middle
    return a + low * (b - a)
