"""Expert-demonstration configs (``paper_repro/demos``): the scripted expert, the demo dataset and
the expert's success measurement, with the episode conditions they share."""

from __future__ import annotations

import dataclasses
from typing import Any

from paper_repro.config.checks import LL_CONTROLLERS, check_choice, check_names, check_number, reject
from paper_repro.config.scale import by_scale
from paper_repro.config.simulator import NOISE_PRESETS
from paper_repro import scenario as scenario_lib


def check_conditions(obj: Any) -> None:
    """Check the episode conditions shared by demo recording and expert evaluation:
    ``controller`` (one of :data:`LL_CONTROLLERS`), ``fog_density`` and the ``noise`` preset."""
    check_choice(obj, "controller", LL_CONTROLLERS)
    check_number(obj, "fog_density", low=0.0, high=10.0)
    check_choice(obj, "noise", tuple(NOISE_PRESETS))


@dataclasses.dataclass(frozen=True)
class ExpertConfig:
    """The scripted expert: a route over the footprint map, followed with a carrot subgoal.

    The carrot is the route point ``lookahead`` metres past the vehicle's progress along it,
    so the subgoal stays within the HL action bound (1.9 m); the heading turns toward the
    route point ``heading_lookahead`` ahead, so the camera and sonar look where it goes.
    """

    lookahead: float = 1.9  # m along the route to the subgoal
    heading_lookahead: float = 3.0  # m along the route to the point the nose turns toward
    progress_window: float = 3.0  # m: progress along the route advances at most this per step
    min_heading_distance: float = 0.5  # m: nearer the heading point than this, keep the heading
    # The route: "shortest" keeps `clearance` from every footprint and is otherwise the shortest (the
    # RRT* baseline's 1 m map: 0.57 m of room beyond the hull's ~0.43 m half-diagonal, more than the
    # LL's cross-track error under re-issued subgoals); "grid" is the earlier cautious route below.
    route_planner: str = "shortest"
    clearance: float = 1.0  # m, the "shortest" route's clearance
    grid_resolution: float = 0.2  # m, route planner grid
    hard_clearance: float = 0.6  # m from a footprint: blocked (hull half-diagonal is ~0.43 m)
    preferred_clearance: float = 1.5  # m: nearer than this costs extra
    clearance_weight: float = 4.0  # extra route cost per metre of missing clearance
    # Turn (or change depth) first, then go: the carrot shrinks while the heading or depth
    # error is large, as an operator would do, and as the learned LL needs (it tracks a
    # yaw or depth change poorly while also asked for a long translation).
    yaw_tolerance: float = 0.15  # rad of heading error before the carrot shrinks
    yaw_slowdown: float = 0.45  # rad more of error shrink it to min_carrot
    depth_tolerance: float = 0.3  # m of depth error before the carrot shrinks
    depth_slowdown: float = 0.7  # m more of error shrink it to min_carrot
    min_carrot: float = 0.25  # the smallest carrot, as a fraction of the full one

    def __post_init__(self) -> None:
        check_number(self, "lookahead", low=0.1, high=1.9)
        for name in ("yaw_tolerance", "depth_tolerance"):
            check_number(self, name, low=0.0)
        for name in ("yaw_slowdown", "depth_slowdown"):
            check_number(self, name, low=0.0, low_open=True)
        check_number(self, "min_carrot", low=0.0, high=1.0)
        check_number(self, "heading_lookahead", low=0.1, high=20.0)
        check_number(self, "progress_window", low=0.1)
        check_number(self, "min_heading_distance", low=0.0)
        check_choice(self, "route_planner", ("shortest", "grid"))
        check_number(self, "clearance", low=0.45, high=5.0)
        check_number(self, "grid_resolution", low=0.02, high=2.0)
        check_number(self, "hard_clearance", low=0.0, low_open=True)
        check_number(self, "preferred_clearance", low=self.hard_clearance)
        check_number(self, "clearance_weight", low=0.0)


@dataclasses.dataclass(frozen=True)
class DemoConfig:
    """``make demos``: the expert's demonstration dataset in the training conditions.

    Demo ``k`` goes to ``goal_areas[k % 3]``; every ``nearby_every``-th one goes to open
    water near that area instead (the paper: "to all goal areas and in open water close to
    goals"): a goal drawn in the area's box widened by ``nearby_margin`` in x and y, outside
    the area itself and at least ``nearby_min_clearance`` from every obstacle footprint.
    A failed expert episode is not kept; the demo is re-drawn, up to ``max_attempts``.

    ``scenario="randomised"`` records in the randomised layouts instead (``scenario.random_layout``,
    checked solvable by RRT*): demo ``k`` flies in layout ``k % layouts`` (``layouts=0``: layout
    ``k``, a new one per demo) to its areas ``scenario.LAYOUT_GOAL_AREAS[k % 2]``. Training layouts
    only: a layout seed of the held-out range is an error. ``scenario="randomised_boxes"``: the same
    in the layouts of boxes and cones (``random_layout(boxes=True)``); ``scenario="randomised_capsule"``:
    in the training layouts that also hold the lying capsule (``random_layout(capsule=True)``);
    ``scenario="randomised_colours"``: the ``randomised`` layouts in random obstacle colours;
    ``scenario="randomised_colours_gaps"``: those with a third area between two obstacles (demo ``k`` to
    area ``k % 3``: ``RandomisedScenes.goal_areas``).
    ``scenario="training_random_colours"``: the paper's scene, every obstacle a new random colour on
    each demo (``scenario.TRAINING_RANDOM_COLOURS``).
    """

    n_episodes: int = 80  # the paper's 80 demonstrations
    seed: int = 0
    goal_areas: tuple[str, ...] = scenario_lib.SEEN_AREAS
    nearby_every: int = 4  # 0 = never
    nearby_margin: float = 2.0  # m
    nearby_min_clearance: float = 1.0  # m
    max_attempts: int = 5
    controller: str = "default"  # the LL controller executing the subgoals
    fog_density: float = 0.03  # the paper's training fog
    noise: str = "none"  # training is noise-free
    expert: ExpertConfig = ExpertConfig()
    scenario: str = "training"  # or "training_random_colours", or a layout family: "randomised", "randomised_boxes",
    # "randomised_capsule", "randomised_colours", "randomised_colours_gaps"
    layouts: int = 0  # randomised: distinct layouts (0 = one per demo)

    def __post_init__(self) -> None:
        from paper_repro.scenario import check_training_layout_seed

        check_number(self, "n_episodes", low=1, high=100_000, integer=True)
        check_choice(self, "scenario", scenario_lib.DEMO_FIXED_SCENES + scenario_lib.DEMO_LAYOUT_FAMILIES)
        check_number(self, "layouts", low=0, integer=True)
        try:
            check_training_layout_seed((self.layouts or self.n_episodes) - 1, "its largest layout seed")
        except ValueError as error:
            reject(self, "layouts", str(error))
        check_number(self, "seed", low=0, high=2**31 - 1, integer=True)
        check_names(self, "goal_areas")
        check_number(self, "nearby_every", low=0, integer=True)
        check_number(self, "nearby_margin", low=0.0)
        check_number(self, "nearby_min_clearance", low=0.0)
        check_number(self, "max_attempts", low=1, high=100, integer=True)
        check_conditions(self)

    @classmethod
    def for_scale(cls, **overrides: Any) -> "DemoConfig":
        """The scale's size: 80 demos (paper) or 4 (smoke)."""
        overrides.setdefault("n_episodes", by_scale(smoke=4, paper=80))
        return cls(**overrides)


@dataclasses.dataclass(frozen=True)
class ExpertEvalConfig:
    """Measuring the scripted expert's success rate on the training goal areas."""

    episodes_per_area: int = 30
    seed: int = 10_000  # differs from DemoConfig.seed: the measured goals are not the demos' goals
    goal_areas: tuple[str, ...] = scenario_lib.SEEN_AREAS
    controller: str = "default"
    fog_density: float = 0.03
    noise: str = "none"
    expert: ExpertConfig = ExpertConfig()

    def __post_init__(self) -> None:
        check_number(self, "episodes_per_area", low=1, high=10_000, integer=True)
        check_number(self, "seed", low=0, high=2**31 - 1, integer=True)
        check_names(self, "goal_areas")
        check_conditions(self)

    @classmethod
    def for_scale(cls, **overrides: Any) -> "ExpertEvalConfig":
        """The scale's size: 30 episodes per area (paper) or 2 (smoke)."""
        overrides.setdefault("episodes_per_area", by_scale(smoke=2, paper=30))
        return cls(**overrides)


@dataclasses.dataclass(frozen=True)
class ExpertPathsConfig:
    """The expert flown to each trajectory goal (``experiments/demos.expert_paths``): run ``e`` to
    goal ``k`` is seeded ``seed + 100 k + e``, apart from every other protocol's seeds."""

    runs_per_goal: int = 3
    seed: int = 90_000

    def __post_init__(self) -> None:
        check_number(self, "runs_per_goal", low=1, high=1_000, integer=True)
        check_number(self, "seed", low=0, high=2**31 - 1, integer=True)
