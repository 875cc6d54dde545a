"""Randomised layouts checked solvable: RRT* reaches every goal area at the scripted expert's clearance.

``scenario.random_layout`` draws layouts by rules that make them solvable by construction (the
obstacles' footprints, inflated by the expert's 1 m clearance, never touch); the base layer cannot
plan, so the proof by planner lives here: :func:`solvable_layout` runs the kit's OMPL RRT* from the
start to each goal area's centre on the map inflated by ``ExpertConfig.clearance`` and, should a
draw ever fail, redraws deterministically (``random_layout(seed, skip=k)``). Whoever records demos
on, or benchmarks, a layout takes it from here.
"""

from __future__ import annotations

import dataclasses

from paper_repro.config import ExpertConfig, RRTStarConfig
from paper_repro.planning import rrt_star
from paper_repro.planning.map2d import ObstacleMap, PlanningError
from paper_repro.scenario import Scenario, random_layout

MAX_SKIPS = 20  # redraws of one seed before giving up (none has been needed: see the module docstring)


@dataclasses.dataclass(frozen=True)
class CheckedLayout:
    """A layout RRT* solved: its scenario, the RRT* path length to each goal area, redraws needed."""

    scenario: Scenario
    rrt_lengths: dict[str, float]
    skipped: int


def check_config(expert: ExpertConfig = ExpertConfig()) -> RRTStarConfig:
    """The RRT* that checks a layout: the paper's budget on the map inflated by the expert's clearance."""
    return RRTStarConfig(inflate=expert.clearance)


def rrt_lengths(layout: Scenario, config: RRTStarConfig | None = None, seed: int = 1) -> dict[str, float]:
    """RRT* path length (m) from the start to each goal area's centre; :class:`PlanningError` if one fails."""
    config = config or check_config()
    obstacle_map = ObstacleMap.from_scenario(layout, inflate=config.inflate, margin=config.bounds_margin)
    return {area.name: rrt_star.plan(obstacle_map, layout.start_position, area.center, config, seed).length
            for area in layout.goal_areas}


def solvable_layout(layout_seed: int, capsule: bool = False, config: RRTStarConfig | None = None,
                    dense: bool = False, boxes: bool = False, colours: bool = False,
                    gaps: bool = False) -> CheckedLayout:
    """Layout ``layout_seed`` checked with RRT*; an unsolvable draw is redrawn from the same seed."""
    failures = []
    for skip in range(MAX_SKIPS):
        layout = random_layout(layout_seed, capsule=capsule, skip=skip, dense=dense, boxes=boxes, colours=colours,
                               gaps=gaps)
        try:
            return CheckedLayout(layout, rrt_lengths(layout, config), skip)
        except PlanningError as error:
            failures.append(str(error))
    raise PlanningError(f"layout seed {layout_seed}: RRT* solved none of {MAX_SKIPS} draws; last: {failures[-1]}")
