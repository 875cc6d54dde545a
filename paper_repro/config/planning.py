"""Planning-baseline configs (``paper_repro/planning``): OMPL RRT*, potential field, PD waypoint
follower, and the trajectory-length table's protocol."""

from __future__ import annotations

import dataclasses
from typing import Any

from paper_repro.config.checks import check_choice, check_number, reject
from paper_repro.config.scale import by_scale
from paper_repro.config.simulator import NOISE_PRESETS


@dataclasses.dataclass(frozen=True)
class RRTStarConfig:
    """OMPL RRT* on the inflated 2D footprint map, as the paper's baseline.

    ``iterations`` is the paper's budget ("all paths were calculated with 5000 iterations"),
    counted by the planner itself. ``max_edge`` is OMPL's "range" (0 = OMPL's default, 20 % of
    the planning box's diagonal); goal bias and rewire factor are OMPL's defaults. The paper
    does not say it simplifies its paths, and its RRT* trajectory lengths sit at the map's
    shortest paths, so by default the planner's own (asymptotically optimal) path is used
    unsimplified (``simplify=False``).
    """

    iterations: int = 5000
    inflate: float = 1.0  # m, the paper's obstacle inflation
    max_edge: float = 0.0  # m; 0 = OMPL's default range
    goal_bias: float = 0.05
    rewire_factor: float = 1.1
    simplify: bool = False
    bounds_margin: float = 3.0  # m of free border around start, goals and obstacles

    def __post_init__(self) -> None:
        check_number(self, "iterations", low=1, high=10_000_000, integer=True)
        check_number(self, "inflate", low=0.0, high=10.0)
        check_number(self, "max_edge", low=0.0)
        check_number(self, "goal_bias", low=0.0, high=1.0)
        check_number(self, "rewire_factor", low=1.0)
        check_choice(self, "simplify", (False, True))
        check_number(self, "bounds_margin", low=0.0, low_open=True)


@dataclasses.dataclass(frozen=True)
class PotentialFieldConfig:
    """Gradient descent on an attractive + repulsive potential over the same inflated map.

    Attraction: quadratic within ``conic_radius`` of the goal, conic (constant pull) beyond.
    Repulsion: Khatib's FIRAS term within ``influence`` m of an inflated shape, multiplied by
    the squared distance to the goal (Ge & Cui 2000) so that a goal close to an obstacle stays
    the minimum. Steps have a fixed length ``step``. A local minimum is declared when the
    distance to the goal shrinks by less than ``stall_progress`` over ``stall_window`` steps;
    the planner then tries a seeded random walk (Barraquand & Latombe's escape) up to
    ``escapes`` times and otherwise reports failure.
    """

    inflate: float = 1.0
    attractive_gain: float = 1.0
    conic_radius: float = 2.0  # m
    repulsive_gain: float = 1.0
    influence: float = 1.5  # m beyond the inflated outline
    step: float = 0.05  # m per descent step
    goal_tolerance: float = 0.1  # m: the path ends at the goal once this close
    max_steps: int = 5000
    stall_window: int = 60
    stall_progress: float = 0.05  # m
    escapes: int = 20
    escape_steps: int = 40
    bounds_margin: float = 3.0

    def __post_init__(self) -> None:
        check_number(self, "inflate", low=0.0, high=10.0)
        for name in ("attractive_gain", "conic_radius", "repulsive_gain", "influence", "step", "goal_tolerance",
                     "stall_progress", "bounds_margin"):
            check_number(self, name, low=0.0, low_open=True)
        check_number(self, "max_steps", low=1, integer=True)
        check_number(self, "stall_window", low=2, integer=True)
        check_number(self, "escapes", low=0, integer=True)
        check_number(self, "escape_steps", low=1, integer=True)
        if self.goal_tolerance < self.step:
            reject(self, "goal_tolerance", f"must be >= step = {self.step} (else the descent can step over it)")


@dataclasses.dataclass(frozen=True)
class FollowerConfig:
    """The PD waypoint follower that executes a 2D path on the simulated vehicle.

    The path is resampled so that waypoints are at most ``waypoint_spacing`` apart; they are
    fed to the PD controller one by one at the fixed travel depth and constant yaw, moving on
    to the next once the vehicle is within ``acceptance_radius`` (2D) of the current one (so the
    commanded point runs about that far ahead and the PD stays out of saturation). A run
    succeeds when the vehicle is within ``goal_tolerance`` of the last waypoint (the LL's 20 cm),
    fails on a collision or after ``max_duration`` s. To make repeated executions of one path
    differ, as the paper's 5 executions per path do in HoloOcean, each run draws (seeded) a
    start-pose offset and Gaussian actuation noise on every 4-DOF command; ``noise`` picks a
    sensor-noise preset (``none``: the pose is perfect, as in the paper's baseline).
    """

    acceptance_radius: float = 1.0  # m
    waypoint_spacing: float = 0.25  # m
    goal_tolerance: float = 0.2  # m
    max_duration: float = 120.0  # s
    start_position_sigma: float = 0.05  # m, x and y
    start_yaw_sigma: float = 0.02  # rad
    command_noise: float = 0.02  # std of additive noise on each command in [-1, 1]
    noise: str = "none"

    def __post_init__(self) -> None:
        check_number(self, "acceptance_radius", low=0.0, low_open=True)
        check_number(self, "waypoint_spacing", low=0.0, low_open=True)
        check_number(self, "goal_tolerance", low=0.0, low_open=True)
        check_number(self, "max_duration", low=0.0, low_open=True)
        for name in ("start_position_sigma", "start_yaw_sigma", "command_noise"):
            check_number(self, name, low=0.0, high=1.0)
        check_choice(self, "noise", tuple(NOISE_PRESETS))


@dataclasses.dataclass(frozen=True)
class TrajectoryTableConfig:
    """The paper's trajectory-length protocol (its Table: RRT* + PD vs. ours vs. PF).

    Per goal: ``paths_per_goal`` RRT* plans (different seeds), each executed
    ``executions_per_path`` times (paper: 3 x 5 = 15); the potential field gets the same counts
    (its seeds only drive its random-walk escapes from local minima); the learned policy gets
    ``learned_runs_per_goal`` runs (paper: 10) once an HL evaluation exists.
    """

    goals: tuple[str, ...] = ("behind_cone", "cone_cylinder", "cube_cone", "far_behind_cone")
    paths_per_goal: int = 3
    executions_per_path: int = 5
    learned_runs_per_goal: int = 10
    seed: int = 0
    rrt: RRTStarConfig = RRTStarConfig()
    potential_field: PotentialFieldConfig = PotentialFieldConfig()
    follower: FollowerConfig = FollowerConfig()

    def __post_init__(self) -> None:
        if not self.goals or not all(isinstance(g, str) for g in self.goals):
            reject(self, "goals", "must be a non-empty tuple of scenario.TRAJECTORY_GOALS names")
        check_number(self, "paths_per_goal", low=1, high=1000, integer=True)
        check_number(self, "executions_per_path", low=1, high=1000, integer=True)
        check_number(self, "learned_runs_per_goal", low=1, high=1000, integer=True)
        check_number(self, "seed", low=0, high=2**31 - 1, integer=True)

    @classmethod
    def for_scale(cls, **overrides: Any) -> "TrajectoryTableConfig":
        """Paper: 3 paths x 5 executions, 5000 iterations; smoke: 1 x 2, 1000 iterations."""
        overrides.setdefault("paths_per_goal", by_scale(smoke=1, paper=3))
        overrides.setdefault("executions_per_path", by_scale(smoke=2, paper=5))
        overrides.setdefault("learned_runs_per_goal", by_scale(smoke=2, paper=10))
        overrides.setdefault("rrt", RRTStarConfig(iterations=by_scale(smoke=1000, paper=5000)))
        return cls(**overrides)


@dataclasses.dataclass(frozen=True)
class LearnedRunConfig:
    """The learned policy's runs to a trajectory goal (``experiments/learned_trajectories``): the HL
    env's episode limit for them, longer than training's 100 HL steps (50 s)."""

    max_hl_steps: int = 200  # 100 s: room for the far goal and the final leg

    def __post_init__(self) -> None:
        check_number(self, "max_hl_steps", low=1, high=100_000, integer=True)
