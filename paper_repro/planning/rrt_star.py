"""The paper's baseline planner: OMPL RRT* on the inflated 2D footprint map.

"A 2D obstacle map was given to the RRT* path planner ... a list of 2D waypoints without yaw
orientation or depth ... All paths were calculated with 5000 iterations." The state space is
``RealVectorStateSpace(2)`` (x, y) over the map's bounds: the hovering vehicle is holonomic and
keeps a constant yaw, so there is nothing to plan in yaw. Validity is the map's: a state is
valid strictly outside every footprint inflated by 1 m; a motion is valid when the straight
segment misses every inflated shape, tested exactly (``ObstacleMap.segment_free``) instead of by
OMPL's discrete resolution, so no edge can cut an obstacle's corner.

The budget is the planner's own iteration count (a ``PlannerTerminationCondition`` on
``RRTstar.numIterations()``), so a plan is exactly ``iterations`` iterations whatever the
machine's speed, and OMPL's RNG is reseeded before every plan, so the same seed gives the same
path. Paths are used as RRT* returns them (not simplified) unless ``RRTStarConfig.simplify``.
"""

from __future__ import annotations

import dataclasses
import gc
import time
from typing import Sequence

import numpy as np

from paper_repro.config import RRTStarConfig
from paper_repro.planning.map2d import ObstacleMap, PlanningError, polyline_length


@dataclasses.dataclass(frozen=True)
class RRTStarPlan:
    """One RRT* plan: its waypoints, length, the search tree and what it cost."""

    waypoints: np.ndarray  # (N, 2) from start to goal
    length: float  # m, 2D
    seed: int
    iterations: int
    planning_time: float  # s of OMPL solve (wall clock; machine-dependent)
    tree_edges: np.ndarray  # (M, 2, 2) parent -> child segments of the final tree
    n_vertices: int
    simplified: bool

    def as_record(self) -> dict:
        return {"waypoints": self.waypoints.round(4).tolist(), "length": self.length, "seed": self.seed,
                "iterations": self.iterations, "planning_time": self.planning_time,
                "n_vertices": self.n_vertices, "simplified": self.simplified}


try:
    from ompl import base as ob, geometric as og, util as ou
except ImportError as _error:  # pragma: no cover - the kit's dependencies include it
    raise ImportError(f"OMPL's Python bindings are missing ({_error}); install the kit's dependencies: "
                      "pip install -e . (PyPI package 'ompl' 2.x)") from _error

ou.setLogLevel(ou.LogLevel.LOG_WARN)


class _ExactMotionValidator(ob.MotionValidator):
    """A motion is valid when its straight 2D segment misses every inflated shape (exact)."""

    def __init__(self, info, obstacle_map: ObstacleMap):
        super().__init__(info)
        self._map = obstacle_map

    def checkMotion(self, s1, s2, *last_valid):  # noqa: N802 - OMPL's name
        return self._map.segment_free(s1[0], s1[1], s2[0], s2[1])


def _seed_ompl(seed: int) -> None:
    """Reseed OMPL's seed generator: every RNG made afterwards (sampler, planner) follows it.

    OMPL logs an error when reseeding after its first RNG was made; reseeding still resets the
    generator (measured: two plans with one seed give identical paths), so the message is muted.
    """
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    try:
        ou.RNG.setSeed(int(seed))
    finally:
        ou.setLogLevel(level)


def plan(obstacle_map: ObstacleMap, start: Sequence[float], goal: Sequence[float],
         config: RRTStarConfig = RRTStarConfig(), seed: int = 1) -> RRTStarPlan:
    """Plan a collision-free 2D path from ``start`` to ``goal`` ([x, y] or [x, y, z]) with RRT*.

    Raises :class:`PlanningError` if start or goal lies inside an inflated obstacle or outside
    the map, or if no exact solution was found within the iteration budget.
    """
    if not isinstance(seed, (int, np.integer)) or not 0 < int(seed) < 2**32:
        raise ValueError(f"seed = {seed!r} must be an integer in [1, 2**32 - 1] (OMPL ignores 0)")
    if abs(obstacle_map.inflate - config.inflate) > 1e-9:
        raise ValueError(f"the map is inflated by {obstacle_map.inflate} m but RRTStarConfig.inflate = "
                         f"{config.inflate}; build it with ObstacleMap.from_scenario(s, inflate={config.inflate})")
    start_xy = obstacle_map.require_free(start, "start")
    goal_xy = obstacle_map.require_free(goal, "goal")
    _seed_ompl(int(seed))

    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    x_min, x_max, y_min, y_max = obstacle_map.bounds
    bounds.setLow(0, x_min)
    bounds.setHigh(0, x_max)
    bounds.setLow(1, y_min)
    bounds.setHigh(1, y_max)
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    info = setup.getSpaceInformation()
    setup.setStateValidityChecker(lambda state: obstacle_map.is_free(state[0], state[1]))
    info.setMotionValidator(_ExactMotionValidator(info, obstacle_map))
    start_state, goal_state = space.allocState(), space.allocState()
    start_state[0], start_state[1] = float(start_xy[0]), float(start_xy[1])
    goal_state[0], goal_state[1] = float(goal_xy[0]), float(goal_xy[1])
    setup.setStartAndGoalStates(start_state, goal_state)
    setup.setOptimizationObjective(ob.PathLengthOptimizationObjective(info))
    planner = og.RRTstar(info)
    planner.setGoalBias(config.goal_bias)
    planner.setRewireFactor(config.rewire_factor)
    if config.max_edge > 0:
        planner.setRange(config.max_edge)
    setup.setPlanner(planner)
    setup.setup()

    budget = int(config.iterations)
    began = time.perf_counter()
    status = setup.solve(ob.PlannerTerminationCondition(lambda: planner.numIterations() >= budget))
    elapsed = time.perf_counter() - began
    try:
        if not setup.haveExactSolutionPath():
            raise PlanningError(
                f"RRT* found no exact path from {start_xy.tolist()} to {goal_xy.tolist()} in {budget} iterations "
                f"(status: {status}); raise RRTStarConfig.iterations or check that the goal is reachable")
        if config.simplify:
            setup.simplifySolution()
        path = setup.getSolutionPath()
        waypoints = np.array([[path.getState(i)[0], path.getState(i)[1]] for i in range(path.getStateCount())])
        iterations = int(planner.numIterations())
        data = ob.PlannerData(info)
        planner.getPlannerData(data)
        tree_edges = _tree_edges(data)
        n_vertices = int(data.numVertices())
    finally:
        # OMPL objects hold Python callbacks in reference cycles; collect them now, not at exit.
        del setup, planner, info, space
        gc.collect()
    if not obstacle_map.path_free(waypoints):  # the exact motion check makes this a should-never
        raise PlanningError(f"RRT* returned a path that enters the inflated map: {waypoints.tolist()}")
    return RRTStarPlan(waypoints, polyline_length(waypoints), int(seed), iterations, elapsed, tree_edges,
                       n_vertices, bool(config.simplify))


def _tree_edges(data) -> np.ndarray:
    """All edges of the planner's tree as (M, 2, 2) segments (for figures)."""
    n = int(data.numVertices())
    points = np.empty((n, 2))
    for index in range(n):
        state = data.getVertex(index).getState()
        points[index] = (state[0], state[1])
    edges = [(index, other) for index in range(n) for other in data.getEdges(index)]
    if not edges:
        return np.zeros((0, 2, 2))
    pairs = np.asarray(edges, dtype=np.int64)
    return np.stack([points[pairs[:, 0]], points[pairs[:, 1]]], axis=1)
