"""Every configuration of the kit: frozen dataclasses, validated on construction.

No Hydra. A configuration is a frozen dataclass; ``dataclasses.replace`` makes a variant.
Every ``__post_init__`` validates its fields and raises :class:`ConfigError` naming the
field, the bad value and what is allowed.

The one scale switch lives here and nowhere else: ``PAPER_REPRO_SCALE=smoke|paper``
(default ``paper``). ``smoke`` shrinks every experiment so that the tests and notebooks
run the real code quickly; ``paper`` runs at the paper's episode counts and budgets.
"""

from __future__ import annotations

import dataclasses
import math
import os
from typing import Any, Iterable, TypeVar

SCALE_ENV_VAR = "PAPER_REPRO_SCALE"
SCALES = ("smoke", "paper")
DEFAULT_SCALE = "paper"

T = TypeVar("T")


class ConfigError(ValueError):
    """A configuration value is not allowed. The message names field, value and the rule."""


def scale() -> str:
    """The current scale, read from ``PAPER_REPRO_SCALE`` on every call (default ``paper``)."""
    value = os.environ.get(SCALE_ENV_VAR, DEFAULT_SCALE).strip().lower()
    if value not in SCALES:
        raise ConfigError(
            f"{SCALE_ENV_VAR}={os.environ.get(SCALE_ENV_VAR)!r} is not a known scale; "
            f"allowed: {', '.join(SCALES)}"
        )
    return value


def is_smoke() -> bool:
    """True when running at smoke scale (tests, CI, quick notebook runs)."""
    return scale() == "smoke"


def by_scale(*, smoke: T, paper: T) -> T:
    """Pick a value by the current scale: ``n = by_scale(smoke=2, paper=20)``."""
    return smoke if is_smoke() else paper


# --------------------------------------------------------------------------------------
# Validation helpers: each raises ConfigError("<Class>.<field> = <value> ...: <rule>").
# --------------------------------------------------------------------------------------


def _fail(obj: Any, name: str, rule: str) -> None:
    value = getattr(obj, name)
    raise ConfigError(f"{type(obj).__name__}.{name} = {value!r} is not allowed: {rule}")


def check_number(obj: Any, name: str, *, low: float | None = None, high: float | None = None,
                 low_open: bool = False, high_open: bool = False, integer: bool = False) -> None:
    """Check that ``obj.name`` is a finite number in the given (closed or open) interval."""
    value = getattr(obj, name)
    kind = "an integer" if integer else "a number"
    ok_type = isinstance(value, int) if integer else isinstance(value, (int, float))
    if isinstance(value, bool) or not ok_type or not math.isfinite(value):
        _fail(obj, name, f"must be {kind}")
    lo = "" if low is None else (f"> {low}" if low_open else f">= {low}")
    hi = "" if high is None else (f"< {high}" if high_open else f"<= {high}")
    rule = f"must be {kind} " + " and ".join(part for part in (lo, hi) if part)
    if low is not None and (value < low or (low_open and value == low)):
        _fail(obj, name, rule)
    if high is not None and (value > high or (high_open and value == high)):
        _fail(obj, name, rule)


LL_CONTROLLERS = ("default", "learned", "pd")
DYNAMICS_PRESETS = ("fossen", "holoocean")  # sim/vehicle.DYNAMICS; config stays free of sim imports  # the learned SAC+HER policy when shipped, else PD


def check_choice(obj: Any, name: str, allowed: Iterable[Any]) -> None:
    """Check that ``obj.name`` is one of ``allowed``."""
    allowed = tuple(allowed)
    if getattr(obj, name) not in allowed:
        _fail(obj, name, "allowed: " + ", ".join(repr(a) for a in allowed))


def check_shape(obj: Any, name: str, length: int) -> None:
    """Check that ``obj.name`` is a sequence of ``length`` finite numbers."""
    value = getattr(obj, name)
    try:
        ok = len(value) == length and all(math.isfinite(float(v)) for v in value)
    except TypeError:
        ok = False
    if not ok:
        _fail(obj, name, f"must be a sequence of {length} finite numbers")


def check_names(obj: Any, name: str) -> None:
    """Check that ``obj.name`` is a non-empty tuple of strings (e.g. goal-area names)."""
    value = getattr(obj, name)
    if not isinstance(value, tuple) or not value or not all(isinstance(v, str) for v in value):
        _fail(obj, name, "must be a non-empty tuple of names (strings)")


def check_conditions(obj: Any) -> None:
    """Check the episode conditions shared by demo recording and expert evaluation:
    ``controller`` (one of :data:`LL_CONTROLLERS`), ``fog_density`` and the ``noise`` preset."""
    check_choice(obj, "controller", LL_CONTROLLERS)
    check_number(obj, "fog_density", low=0.0, high=10.0)
    check_choice(obj, "noise", tuple(NOISE_PRESETS))


def describe(config: Any) -> dict[str, Any]:
    """A plain-dict view of a (nested) config, for run directories and checkpoints."""
    return dataclasses.asdict(config)


# --------------------------------------------------------------------------------------
# Simulator
# --------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class CameraConfig:
    """Forward RGB camera. Fog is per-pixel Beer-Lambert with backscatter (``sim/fog.py``)."""

    width: int = 84
    height: int = 84
    fovy_deg: float = 90.0  # vertical field of view; HoloOcean's 90 deg horizontal on a square image
    fog_density: float = 0.03  # beta per metre (green); paper: 0.03 training, 0.1 test; 0 = clear
    fog_rgb: tuple[float, float, float] = (0.05, 0.28, 0.36)  # water colour B_inf (0..1)
    # Per-channel attenuation relative to green: red fastest, blue slowest (sim/fog.py says why).
    fog_channel_weights: tuple[float, float, float] = (2.0, 1.0, 0.8)

    def __post_init__(self) -> None:
        check_number(self, "width", low=8, high=1024, integer=True)
        check_number(self, "height", low=8, high=1024, integer=True)
        check_number(self, "fovy_deg", low=1.0, high=170.0)
        check_number(self, "fog_density", low=0.0, high=10.0)
        check_shape(self, "fog_rgb", 3)
        check_shape(self, "fog_channel_weights", 3)
        if any(w < 0 for w in self.fog_channel_weights):
            _fail(self, "fog_channel_weights", "must be 3 non-negative weights (red, green, blue)")

    @property
    def horizontal_fov_deg(self) -> float:
        """The horizontal field of view that ``fovy_deg`` gives at this aspect ratio."""
        half = math.radians(self.fovy_deg) / 2.0
        return math.degrees(2.0 * math.atan(math.tan(half) * self.width / self.height))


SONAR_MODELS = ("holoocean", "kit")  # sim/sonar.py
# Per-model intensity settings (SonarConfig.for_model). "holoocean": its ImagingSonar as coded, R^2 of
# its default material (0.94) and landscape (0.66), no range attenuation. "kit": the kit's first model,
# OceanSim-style absorption exp(-0.05 r) and reflectivities 1.0 / 0.6.
SONAR_MODEL_DEFAULTS = {
    "holoocean": {"attenuation_per_m": 0.0, "obstacle_reflectivity": 0.94, "seafloor_reflectivity": 0.66},
    "kit": {"attenuation_per_m": 0.05, "obstacle_reflectivity": 1.0, "seafloor_reflectivity": 0.6},
}


@dataclasses.dataclass(frozen=True)
class SonarConfig:
    """Forward-looking imaging sonar: a fan of rays binned into range x azimuth.

    Defaults follow HoloOcean's ImagingSonar (azimuth 120 deg, elevation 20 deg,
    range 0.1-10 m, its intensity and noise model) at the paper's 100 x 100 image size.
    ``tilt_deg`` pitches the fan down so that the seafloor is in view, as a real FLS is
    mounted. ``SonarConfig.for_model("kit")`` is the kit's first model (sim/sonar.py).
    """

    model: str = "holoocean"
    n_range_bins: int = 100
    n_azimuth_bins: int = 100
    azimuth_deg: float = 120.0
    elevation_deg: float = 20.0
    min_range: float = 0.1
    max_range: float = 10.0
    tilt_deg: float = 10.0
    rays_per_azimuth_bin: int = 1
    elevation_rays: int = 8
    attenuation_per_m: float = 0.0  # intensity *= exp(-a * r) (HoloOcean: none; "kit": 0.05)
    seafloor_reflectivity: float = 0.66  # R^2 of the seafloor (HoloOcean's landscape)
    obstacle_reflectivity: float = 0.94  # R^2 of everything else (HoloOcean's default material)
    scale_noise: bool = True  # HoloOcean's ScaleNoise (C++ default): speckle grows as (r / Rmax)^2
    azimuth_streaks: int = 0  # HoloOcean's AzimuthStreaks: -1 remove, 0 off, 1 add

    def __post_init__(self) -> None:
        check_choice(self, "model", SONAR_MODELS)
        check_number(self, "n_range_bins", low=2, high=2048, integer=True)
        check_number(self, "n_azimuth_bins", low=2, high=2048, integer=True)
        check_number(self, "azimuth_deg", low=1.0, high=180.0)
        check_number(self, "elevation_deg", low=0.0, high=90.0)
        check_number(self, "min_range", low=0.0)
        check_number(self, "max_range", low=self.min_range, low_open=True)
        check_number(self, "tilt_deg", low=-45.0, high=45.0)
        check_number(self, "rays_per_azimuth_bin", low=1, high=16, integer=True)
        check_number(self, "elevation_rays", low=1, high=256, integer=True)
        check_number(self, "attenuation_per_m", low=0.0)
        check_number(self, "seafloor_reflectivity", low=0.0, high=1.0)
        check_number(self, "obstacle_reflectivity", low=0.0, high=1.0)
        if not isinstance(self.scale_noise, bool):
            _fail(self, "scale_noise", "must be True or False")
        check_choice(self, "azimuth_streaks", (-1, 0, 1))

    @classmethod
    def for_model(cls, model: str, **overrides: Any) -> "SonarConfig":
        """The sonar with a model's intensity settings (``SONAR_MODEL_DEFAULTS``), then ``overrides``."""
        if model not in SONAR_MODEL_DEFAULTS:
            raise ConfigError(f"sonar model {model!r} is unknown; allowed: {', '.join(SONAR_MODELS)}")
        return cls(**{"model": model, **SONAR_MODEL_DEFAULTS[model], **overrides})

    @property
    def range_resolution(self) -> float:
        return (self.max_range - self.min_range) / self.n_range_bins


@dataclasses.dataclass(frozen=True)
class NoiseConfig:
    """Sensor noise standard deviations (Gaussian, except the sonar's HoloOcean-style model).

    Presets: ``NoiseConfig.preset("none")`` (training) and ``NoiseConfig.preset("paper")``
    (the paper's sensor-noise table); every value can be overridden by keyword.
    """

    position: float = 0.0  # m, pose sensor
    rotation: float = 0.0  # rad, pose sensor
    linear_acceleration: float = 0.0  # m/s^2, IMU
    angular_velocity: float = 0.0  # rad/s, IMU gyro
    velocity: float = 0.0  # m/s, DVL
    sonar_add: float = 0.0  # Rayleigh scale of additive speckle
    sonar_mult: float = 0.0  # std of the multiplicative factor (HoloOcean: 0.5 + N(0, s); the kit model: 1 + N(0, s))
    sonar_range: float = 0.0  # m, mean of the exponential range shift (always farther)

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            check_number(self, field.name, low=0.0)

    @classmethod
    def preset(cls, name: str, **overrides: float) -> "NoiseConfig":
        if name not in NOISE_PRESETS:
            raise ConfigError(f"noise preset {name!r} is unknown; allowed: {', '.join(NOISE_PRESETS)}")
        return dataclasses.replace(NOISE_PRESETS[name], **overrides)

    @property
    def has_sonar_noise(self) -> bool:
        return self.sonar_add > 0 or self.sonar_mult > 0 or self.sonar_range > 0


NOISE_PRESETS: dict[str, NoiseConfig] = {
    "none": NoiseConfig(),
    # The paper's Table "AUV Sensor Configuration and Noise Parameters".
    "paper": NoiseConfig(
        position=0.1,
        rotation=1e-4,
        linear_acceleration=0.012,
        angular_velocity=1e-4,
        velocity=0.05,
        sonar_add=0.05,
        sonar_mult=0.1,
        sonar_range=0.025,
    ),
}
# The paper's fog test: noise on all sensors but the sonar.
NOISE_PRESETS["paper_no_sonar"] = dataclasses.replace(
    NOISE_PRESETS["paper"], sonar_add=0.0, sonar_mult=0.0, sonar_range=0.0
)


MAX_CURRENT = 3.0  # m/s: strong tidal streams reach 2-3 m/s


@dataclasses.dataclass(frozen=True)
class SimConfig:
    """The composer world: timing, sensors and noise."""

    physics_timestep: float = 0.02  # s; 5 substeps per 10 Hz control step
    control_timestep: float = 0.1  # s; the LL rate (10 Hz)
    camera: CameraConfig = CameraConfig()
    sonar: SonarConfig = SonarConfig()
    noise: NoiseConfig = NoiseConfig()
    dynamics: str = "fossen"  # "fossen" (ours, a real vehicle's damping) or "holoocean" (its code's); sim/vehicle.py
    current: tuple[float, float, float] = (0.0, 0.0, 0.0)  # steady water current, world frame (m/s)

    def __post_init__(self) -> None:
        check_choice(self, "dynamics", DYNAMICS_PRESETS)
        check_shape(self, "current", 3)
        if any(not math.isfinite(c) or abs(c) > MAX_CURRENT for c in self.current):
            _fail(self, "current", f"must be 3 finite speeds (u, v, w) in m/s, each within +-{MAX_CURRENT}")
        check_number(self, "physics_timestep", low=1e-4, high=0.05)
        check_number(self, "control_timestep", low=self.physics_timestep)
        ratio = self.control_timestep / self.physics_timestep
        if abs(ratio - round(ratio)) > 1e-6:
            _fail(self, "control_timestep", f"must be a whole multiple of physics_timestep={self.physics_timestep}")


# --------------------------------------------------------------------------------------
# Gymnasium environments
# --------------------------------------------------------------------------------------


# Random start velocities for LL training (body frame): about the vehicle's top speeds in surge and
# sway (sim/vehicle.py), less in heave, no roll or pitch rate, a brisk yaw rate. The "holoocean" preset
# is several times faster (terminal ~7 m/s); its limits are the HL subgoal bound's 3.8 m/s.
START_VELOCITY_LIMITS_BY_DYNAMICS = {
    "fossen": (0.9, 0.75, 0.5, 0.0, 0.0, 0.6),
    "holoocean": (3.8, 3.8, 2.0, 0.0, 0.0, 1.0),
}
START_VELOCITY_LIMITS = START_VELOCITY_LIMITS_BY_DYNAMICS["fossen"]


@dataclasses.dataclass(frozen=True)
class LowLevelEnvConfig:
    """The paper's LL MDP: goals in a 4x4x4 m cube around the start, sparse reward, 10 Hz.

    The defaults are the paper's episodes: from rest, one goal held for 10 s (the 20-goal
    protocol). The ``*_probability`` fields turn on episodes as the HL uses the LL: a run
    starts with a random velocity and heading (``moving_start_probability``), and in a
    share of runs (``reissue_probability``) the goal is re-anchored to the current pose every
    ``reissue_interval`` steps, as ``HighLevel-v0`` does: the same relative subgoal re-issued
    (``repeat_probability``), the same world goal held still and re-expressed from the new pose
    (``hold_probability``), or a new goal. Each re-anchored subgoal is its own
    episode for HER (see ``envs/low_level.py``).
    """

    goal_half_extent: float = 2.0  # m; goals uniform in [-2, 2]^3 around the start
    success_distance: float = 0.2  # m
    success_yaw: float = 0.2  # rad
    max_episode_steps: int = 100  # 10 s at 10 Hz: one run (all its re-anchored subgoals together)
    moving_start_probability: float = 0.0  # runs that start with a random velocity and heading
    start_velocity_limits: tuple[float, ...] = START_VELOCITY_LIMITS
    reissue_probability: float = 0.0  # runs whose goal is re-anchored every reissue_interval steps
    reissue_interval: int = 5  # LL steps per HL step (HighLevelEnvConfig.ll_steps_per_hl_step)
    # At a re-anchor: the same relative subgoal again (re-issued), or the same world goal re-expressed
    # from the new pose (held still), else a new goal.
    repeat_probability: float = 0.5
    hold_probability: float = 0.0
    # Goals drawn like the HL's subgoals instead of the paper's: a small turn (|yaw| <= subgoal_max_turn)
    # and a distance uniform up to the cube's half-extent along a random direction (many near goals,
    # where holding a heading at speed matters).
    subgoal_probability: float = 0.0
    subgoal_max_turn: float = 0.3  # rad
    sim: SimConfig = SimConfig()

    def __post_init__(self) -> None:
        check_number(self, "goal_half_extent", low=0.0, low_open=True, high=10.0)
        check_number(self, "success_distance", low=0.0, low_open=True)
        check_number(self, "success_yaw", low=0.0, low_open=True, high=math.pi)
        check_number(self, "max_episode_steps", low=1, integer=True)
        check_number(self, "subgoal_max_turn", low=0.0, high=math.pi)
        for name in ("moving_start_probability", "reissue_probability", "repeat_probability", "subgoal_probability"):
            check_number(self, name, low=0.0, high=1.0)
        check_number(self, "hold_probability", low=0.0, high=1.0 - self.repeat_probability)
        check_shape(self, "start_velocity_limits", 6)
        if any(v < 0 for v in self.start_velocity_limits):
            _fail(self, "start_velocity_limits", "must be 6 non-negative speeds [u, v, w (m/s), p, q, r (rad/s)]")
        check_number(self, "reissue_interval", low=1, high=self.max_episode_steps, integer=True)

    def from_rest(self) -> "LowLevelEnvConfig":
        """The same MDP with the paper's episodes only (from rest, goal held): the evaluation protocol."""
        return dataclasses.replace(self, moving_start_probability=0.0, reissue_probability=0.0,
                                   subgoal_probability=0.0)


@dataclasses.dataclass(frozen=True)
class HighLevelEnvConfig:
    """The paper's HL MDP: a body-frame subgoal every 0.5 s, executed by a LL controller."""

    scenario: str = "training"
    goal_areas: tuple[str, ...] = ("near_cube", "behind_cone", "near_cylinder")
    ll_steps_per_hl_step: int = 5  # 2 Hz over a 10 Hz LL controller
    max_subgoal: float = 1.9  # m; action bounds [-1.9, 1.9]^3 x [-pi, pi]
    success_radius: float = 1.9  # m; episode ends with the bonus
    max_episode_steps: int = 100  # HL steps (50 s)
    sonar_stack: int = 3
    distance_weight: float = 1.0
    heading_weight: float = 1.0
    success_bonus: float = 1.0
    collision_penalty: float = 1000.0
    reward_scale: float = 0.1  # every reward term is multiplied by this
    sim: SimConfig = SimConfig()

    def __post_init__(self) -> None:
        check_names(self, "goal_areas")
        check_number(self, "ll_steps_per_hl_step", low=1, high=100, integer=True)
        check_number(self, "max_subgoal", low=0.0, low_open=True)
        check_number(self, "success_radius", low=0.0, low_open=True)
        check_number(self, "max_episode_steps", low=1, integer=True)
        check_number(self, "sonar_stack", low=1, high=16, integer=True)
        for name in ("distance_weight", "heading_weight", "success_bonus", "collision_penalty"):
            check_number(self, name, low=0.0)
        check_number(self, "reward_scale", low=0.0, low_open=True)


# --------------------------------------------------------------------------------------
# Planning baselines: OMPL RRT*, potential field, PD waypoint follower (paper_repro/planning)
# --------------------------------------------------------------------------------------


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
            _fail(self, "goal_tolerance", f"must be >= step = {self.step} (else the descent can step over it)")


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
            _fail(self, "goals", "must be a non-empty tuple of scenario.TRAJECTORY_GOALS names")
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


# --------------------------------------------------------------------------------------
# Low-level policy training: SAC + HER (Stable-Baselines3)
# --------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class LowLevelTrainConfig:
    """SAC + ``HerReplayBuffer`` ("future" goals) on ``paper_repro/LowLevel-v0``.

    The paper fixes the algorithm, the MDP and a 150k-step budget; everything else is ours,
    tuned on this kit's 2-core CPU (``agents/low_level/train.py`` says why for each value).
    ``total_steps`` is a ceiling: training stops early after ``stop_after_perfect_evals``
    consecutive evaluations that reach every validation goal. Evaluation follows the paper's
    protocol: ``eval_episodes`` goals drawn from ``eval_seed``, success within
    ``success_distance_m`` and ``success_yaw_deg`` of the goal pose at the episode's end.
    Model selection and early stopping use a separate validation set (``validation_seed``),
    so the protocol's goals never choose the policy that is reported on them.
    """

    total_steps: int = 150_000  # env steps (10 Hz control steps); the paper's LL budget
    seed: int = 1
    net_arch: tuple[int, ...] = (128, 128)  # actor and critic hidden layers
    learning_rate: float = 1e-3
    batch_size: int = 256
    buffer_size: int = 200_000  # transitions; > total_steps, so nothing is ever dropped
    gamma: float = 0.95  # horizon ~20 steps (2 s) inside a 100-step episode
    tau: float = 0.05  # target-network Polyak rate
    train_freq: int = 2  # env steps between learner phases
    gradient_steps: int = 1  # gradient steps per learner phase (1 per 2 env steps: UTD 0.5)
    learning_starts: int = 1_000  # random-action steps first; must exceed one episode
    n_sampled_goal: int = 4  # HER: relabelled goals per real transition ("future")
    ent_coef: str = "auto"  # SAC temperature: "auto" (learned) or "auto_<init>"
    target_entropy: float | str = 0.0  # the learned temperature's target: "auto" (SB3: -|A|) or a number
    # Actor-loss penalty on the deterministic action, lambda x mean(tanh(mu)^2), as OpenAI Baselines' HER
    # (action_l2 = 1); 0 = plain SAC, the paper's. agents/low_level/action_l2.py says why; the pilot with 1
    # (agents/low_level/train.py) showed no gain by 60k steps, so the shipped policy is plain SAC.
    action_l2: float = 0.0
    eval_interval: int = 2_500  # env steps between evaluations
    eval_episodes: int = 20  # the paper's 20 test goals
    eval_seed: int = 20_260  # seed of the protocol's goals (fixed for every run)
    validation_seed: int = 7_777  # seed of the validation goals (model selection, early stop)
    checkpoint_interval: int = 5_000  # env steps between resumable checkpoints
    stop_after_perfect_evals: int = 3  # stop after this many consecutive all-success evals; 0 = never
    torch_threads: int = 1  # learner threads; 1 is fastest for small nets on 2 shared cores
    success_distance_m: float = 0.20  # evaluation: the paper's 20 cm
    success_yaw_deg: float = 11.0  # evaluation: the paper's 11 degrees
    # Training episodes as the HL uses the LL (agents/low_level/train.py says why): 70 % of the runs start
    # moving, half re-anchor the goal every 0.5 s (re-issued 50 %, held still 25 %, new 25 %), half the goals
    # are subgoal-like. Evaluation always uses ``env.from_rest()`` (the paper's protocol).
    env: LowLevelEnvConfig = LowLevelEnvConfig(moving_start_probability=0.7, reissue_probability=0.5,
                                               subgoal_probability=0.5, repeat_probability=0.5,
                                               hold_probability=0.25)
    tracking_validation_commands: int = 6  # random re-issued commands checked at every evaluation

    def for_dynamics(self, dynamics: str) -> "LowLevelTrainConfig":
        """The same training on another vehicle preset, with that preset's start-velocity limits."""
        if dynamics not in START_VELOCITY_LIMITS_BY_DYNAMICS:
            raise ConfigError(f"dynamics {dynamics!r} is unknown; allowed: {', '.join(START_VELOCITY_LIMITS_BY_DYNAMICS)}")
        env = dataclasses.replace(self.env, sim=dataclasses.replace(self.env.sim, dynamics=dynamics),
                                  start_velocity_limits=START_VELOCITY_LIMITS_BY_DYNAMICS[dynamics])
        return dataclasses.replace(self, env=env)

    def __post_init__(self) -> None:
        check_number(self, "total_steps", low=1, integer=True)
        check_number(self, "seed", low=0, high=2**31 - 1, integer=True)
        if not self.net_arch or not all(isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= 4096
                                        for n in self.net_arch):
            _fail(self, "net_arch", "must be a non-empty tuple of layer widths, integers in [1, 4096]")
        check_number(self, "learning_rate", low=0.0, low_open=True, high=1.0)
        check_number(self, "batch_size", low=1, integer=True)
        check_number(self, "buffer_size", low=self.env.max_episode_steps, integer=True)
        check_number(self, "gamma", low=0.0, low_open=True, high=1.0, high_open=True)
        check_number(self, "tau", low=0.0, low_open=True, high=1.0)
        check_number(self, "train_freq", low=1, integer=True)
        check_number(self, "gradient_steps", low=1, integer=True)
        check_number(self, "learning_starts", low=self.env.max_episode_steps, low_open=True, integer=True)
        check_number(self, "n_sampled_goal", low=0, high=64, integer=True)
        if not (self.ent_coef == "auto" or (isinstance(self.ent_coef, str) and self.ent_coef.startswith("auto_"))):
            _fail(self, "ent_coef", "must be 'auto' or 'auto_<initial value>'")
        if self.target_entropy != "auto":
            check_number(self, "target_entropy", low=-100.0, high=100.0)
        check_number(self, "action_l2", low=0.0, high=100.0)
        check_number(self, "eval_interval", low=1, integer=True)
        check_number(self, "eval_episodes", low=1, high=1000, integer=True)
        check_number(self, "eval_seed", low=0, integer=True)
        check_number(self, "validation_seed", low=0, integer=True)
        if self.validation_seed == self.eval_seed:
            _fail(self, "validation_seed", "must differ from eval_seed (the protocol's goals never select the model)")
        check_number(self, "checkpoint_interval", low=1, integer=True)
        check_number(self, "tracking_validation_commands", low=0, high=100, integer=True)
        check_number(self, "stop_after_perfect_evals", low=0, integer=True)
        check_number(self, "torch_threads", low=1, high=256, integer=True)
        check_number(self, "success_distance_m", low=0.0, low_open=True)
        check_number(self, "success_yaw_deg", low=0.0, low_open=True, high=180.0)
        if not isinstance(self.env, LowLevelEnvConfig):
            _fail(self, "env", "must be a LowLevelEnvConfig")


# --------------------------------------------------------------------------------------
# Expert demonstrations (paper_repro/demos)
# --------------------------------------------------------------------------------------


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
    """

    n_episodes: int = 80  # the paper's 80 demonstrations
    seed: int = 0
    goal_areas: tuple[str, ...] = ("near_cube", "behind_cone", "near_cylinder")
    nearby_every: int = 4  # 0 = never
    nearby_margin: float = 2.0  # m
    nearby_min_clearance: float = 1.0  # m
    max_attempts: int = 5
    controller: str = "default"  # the LL controller executing the subgoals
    fog_density: float = 0.03  # the paper's training fog
    noise: str = "none"  # training is noise-free
    expert: ExpertConfig = ExpertConfig()

    def __post_init__(self) -> None:
        check_number(self, "n_episodes", low=1, high=100_000, integer=True)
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
    goal_areas: tuple[str, ...] = ("near_cube", "behind_cone", "near_cylinder")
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


# --------------------------------------------------------------------------------------
# High-level policy: RLPD as in SERL (paper_repro/agents/high_level)
# --------------------------------------------------------------------------------------


def _check_widths(obj: Any, name: str) -> None:
    value = getattr(obj, name)
    if not isinstance(value, tuple) or not value or not all(
            isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= 4096 for n in value):
        _fail(obj, name, "must be a non-empty tuple of layer widths, integers in [1, 4096]")


@dataclasses.dataclass(frozen=True)
class TrunkConfig:
    """The frozen image trunk: SERL's ResNet-10 (stages 1-1-1-1, GroupNorm, 4.9M parameters).

    ``reduce_channels`` > 0 appends a 1x1 convolution (no bias) that projects the 512-channel
    map to fewer channels; it is part of the frozen trunk (trained only in pretraining), so
    cached features are small and the heads cheap. 0 keeps SERL's 512 channels.
    """

    stage_sizes: tuple[int, ...] = (1, 1, 1, 1)
    num_filters: int = 64
    reduce_channels: int = 0

    def __post_init__(self) -> None:
        _check_widths(self, "stage_sizes")
        check_number(self, "num_filters", low=4, high=512, integer=True)
        check_number(self, "reduce_channels", low=0, high=4096, integer=True)


@dataclasses.dataclass(frozen=True)
class RLPDConfig:
    """The HL agent: SERL's RLPD/DrQ image agent. Defaults are SERL's values (preset "serl").

    ``RLPDConfig.preset("cpu")`` keeps the algorithm (10 critics, subset 2, LayerNorm, UTD,
    symmetric sampling) with smaller heads and MLPs so an update is cheap on a 2-core CPU.
    """

    num_critics: int = 10
    critic_subset: int = 2  # critics in the min of the TD target, drawn without replacement
    critic_hidden: tuple[int, ...] = (256, 256)
    actor_hidden: tuple[int, ...] = (256, 256)
    activation: str = "tanh"  # SERL's image agents
    image_bottleneck: int = 256  # Dense width of each camera/sonar head
    spatial_features: int = 8  # learned spatial embeddings per channel
    proprio_dim: int = 64
    head_dropout: float = 0.1
    discount: float = 0.96  # SERL's image launcher
    tau: float = 0.005
    critic_lr: float = 3e-4
    actor_lr: float = 3e-4
    temperature_lr: float = 3e-4
    init_temperature: float = 0.01  # SERL (RLPD: 1.0)
    target_entropy: float | None = None  # None: -|A| / 2
    backup_entropy: bool = False  # SERL
    utd: int = 4  # critic steps per update() (SERL's critic-actor ratio)
    batch_size: int = 256  # rows per critic step; half demos, half online
    end_to_end: bool = False  # True: images in the batch, DrQ shift + frozen trunk in each update
    augment_views: int = 2  # cached path: trunk views stored per frame (1 = no augmentation)
    drq_pad: int = 4  # DrQ padding in pixels
    trunk: TrunkConfig = TrunkConfig()

    def __post_init__(self) -> None:
        check_number(self, "num_critics", low=1, high=100, integer=True)
        check_number(self, "critic_subset", low=1, high=self.num_critics, integer=True)
        _check_widths(self, "critic_hidden")
        _check_widths(self, "actor_hidden")
        check_choice(self, "activation", ("tanh", "relu", "swish", "elu", "gelu"))
        check_number(self, "image_bottleneck", low=1, high=4096, integer=True)
        check_number(self, "spatial_features", low=1, high=64, integer=True)
        check_number(self, "proprio_dim", low=1, high=4096, integer=True)
        check_number(self, "head_dropout", low=0.0, high=1.0, high_open=True)
        check_number(self, "discount", low=0.0, low_open=True, high=1.0, high_open=True)
        check_number(self, "tau", low=0.0, low_open=True, high=1.0)
        for name in ("critic_lr", "actor_lr", "temperature_lr"):
            check_number(self, name, low=0.0, low_open=True, high=1.0)
        check_number(self, "init_temperature", low=0.0, low_open=True)
        if self.target_entropy is not None:
            check_number(self, "target_entropy")
        check_choice(self, "backup_entropy", (True, False))
        check_number(self, "utd", low=1, high=1000, integer=True)
        check_number(self, "batch_size", low=2, high=65536, integer=True)
        if self.batch_size % 2:
            _fail(self, "batch_size", "must be even (half demos, half online)")
        check_choice(self, "end_to_end", (True, False))
        check_number(self, "augment_views", low=1, high=64, integer=True)
        check_number(self, "drq_pad", low=0, high=32, integer=True)
        if not isinstance(self.trunk, TrunkConfig):
            _fail(self, "trunk", "must be a TrunkConfig")

    @classmethod
    def preset(cls, name: str, **overrides: Any) -> "RLPDConfig":
        """``"serl"`` (SERL's sizes) or ``"cpu"`` (sized for a 2-core CPU), with overrides."""
        if name not in RLPD_PRESETS:
            raise ConfigError(f"RLPD preset {name!r} is unknown; allowed: {', '.join(RLPD_PRESETS)}")
        return dataclasses.replace(RLPD_PRESETS[name], **overrides)


RLPD_PRESETS: dict[str, RLPDConfig] = {
    "serl": RLPDConfig(),
    # Same algorithm, sized so that an update at batch 256 is cheap on 2 CPU cores
    # (`make bench` measures both): the trunk's 512 channels projected to 32 (frozen, learned
    # in pretraining), heads of 32, MLPs [64, 64]: 0.27 GFLOP per critic step against SERL's 9.7.
    "cpu": RLPDConfig(critic_hidden=(64, 64), actor_hidden=(64, 64), image_bottleneck=32,
                      proprio_dim=32, trunk=TrunkConfig(reduce_channels=32)),
}


@dataclasses.dataclass(frozen=True)
class PretrainConfig:
    """``make pretrain-encoder``: the trunks' pretext task on simulator imagery (``pretrain.py``).

    Frames come from random free poses in the training scenario and in open water, fog drawn
    uniformly in ``fog_range`` (training 0.03, test 0.1); ``frames * epochs`` samples are what
    fits in about 20 minutes on the 2-core CPU.
    """

    frames: int = 3000
    epochs: int = 3
    batch_size: int = 32
    learning_rate: float = 1e-3
    validation_fraction: float = 0.05
    open_water_fraction: float = 0.25
    fog_range: tuple[float, float] = (0.0, 0.12)
    x_range: tuple[float, float] = (-3.0, 28.0)  # m, world box the poses are drawn from
    y_range: tuple[float, float] = (-12.0, 14.0)
    z_range: tuple[float, float] = (0.6, 5.0)
    min_clearance: float = 0.8  # m from every obstacle footprint (below the tallest top)
    seed: int = 0
    trunk: TrunkConfig = RLPD_PRESETS["cpu"].trunk

    def __post_init__(self) -> None:
        check_number(self, "frames", low=2, high=1_000_000, integer=True)
        check_number(self, "epochs", low=1, high=1000, integer=True)
        check_number(self, "batch_size", low=1, high=4096, integer=True)
        check_number(self, "learning_rate", low=0.0, low_open=True, high=1.0)
        check_number(self, "validation_fraction", low=0.0, high=0.5)
        check_number(self, "open_water_fraction", low=0.0, high=1.0)
        for name in ("fog_range", "x_range", "y_range", "z_range"):
            check_shape(self, name, 2)
            low, high = getattr(self, name)
            if not low <= high:
                _fail(self, name, "must be (low, high) with low <= high")
        if self.fog_range[0] < 0:
            _fail(self, "fog_range", "fog densities must be >= 0")
        check_number(self, "min_clearance", low=0.0)
        check_number(self, "seed", low=0, high=2**31 - 1, integer=True)
        if not isinstance(self.trunk, TrunkConfig):
            _fail(self, "trunk", "must be a TrunkConfig")
        if self.frames * (1 - self.validation_fraction) < self.batch_size:
            _fail(self, "batch_size", f"must fit in the training frames ({self.frames} x (1 - validation_fraction))")

    @classmethod
    def for_scale(cls, **overrides: Any) -> "PretrainConfig":
        """Paper scale: 3000 frames x 3 epochs; smoke: 12 frames, 1 epoch, batch 4."""
        overrides.setdefault("frames", by_scale(smoke=12, paper=3000))
        overrides.setdefault("epochs", by_scale(smoke=1, paper=3))
        overrides.setdefault("batch_size", by_scale(smoke=4, paper=32))
        return cls(**overrides)


@dataclasses.dataclass(frozen=True)
class HLTrainConfig:
    """``make train-hl``: RLPD from the demos in the training scenario (fog 0.03, no noise).

    Every env step: act (stochastic policy), cache the next frame's trunk features, then one
    ``update`` (``agent.utd`` critic steps + one actor step) once ``learning_starts`` online
    transitions exist. Evaluation (deterministic, ``eval_episodes_per_area`` per seen area) and
    checkpoints happen at the first episode end after every ``eval_every`` /
    ``checkpoint_every`` env steps. Training stops at ``total_env_steps``, at
    ``max_wall_clock_s`` (the issue's 2 hours), or after ``stop_after_target_evals``
    consecutive evaluations at ``success_target`` or better (0 = never stop early).
    """

    agent: RLPDConfig = RLPD_PRESETS["cpu"]
    env: HighLevelEnvConfig = HighLevelEnvConfig()
    controller: str = "default"  # the LL controller: the trained SAC+HER policy once shipped
    seed: int = 0
    # A fixed budget, no early stop: training on after the success target shortens the learned paths
    # (the shipped policy: 95 % at 4k env steps; at 16k its paths behind the cone came within 1 % of
    # RRT* + PD, from 6 % for the best policy of the same run stopped early, at 8k env steps, after 3
    # evaluations >= 95 %; the same seed gives the same run up to there).
    total_env_steps: int = 16_000
    max_wall_clock_s: float = 7200.0
    learning_starts: int = 500
    buffer_capacity: int = 100_000
    eval_every: int = 2_000
    eval_episodes_per_area: int = 8
    eval_seed: int = 50_000  # differs from the table's seed: the reported goals never pick the policy
    checkpoint_every: int = 2_000
    success_target: float = 0.95
    stop_after_target_evals: int = 0
    record_eval: bool = False  # rerun .rrd of the first evaluation episode per area, each evaluation
    demo_batch: int = 32  # frames per trunk call when caching demo features
    run_name: str = "hl_rlpd"

    def __post_init__(self) -> None:
        if not isinstance(self.agent, RLPDConfig):
            _fail(self, "agent", "must be an RLPDConfig")
        if not isinstance(self.env, HighLevelEnvConfig):
            _fail(self, "env", "must be a HighLevelEnvConfig")
        check_choice(self, "controller", LL_CONTROLLERS)
        check_number(self, "seed", low=0, high=2**31 - 1, integer=True)
        check_number(self, "total_env_steps", low=1, integer=True)
        check_number(self, "max_wall_clock_s", low=0.0, low_open=True)
        check_number(self, "learning_starts", low=1, integer=True)
        check_number(self, "buffer_capacity", low=self.learning_starts, integer=True)
        check_number(self, "eval_every", low=1, integer=True)
        check_number(self, "eval_episodes_per_area", low=1, high=1000, integer=True)
        check_number(self, "eval_seed", low=0, integer=True)
        check_number(self, "checkpoint_every", low=1, integer=True)
        check_number(self, "success_target", low=0.0, high=1.0)
        check_number(self, "stop_after_target_evals", low=0, integer=True)
        check_choice(self, "record_eval", (True, False))
        check_number(self, "demo_batch", low=1, high=4096, integer=True)
        if not self.run_name or "/" in self.run_name or self.run_name.startswith("."):
            _fail(self, "run_name", "must be a plain folder name")

    @classmethod
    def for_scale(cls, **overrides: Any) -> "HLTrainConfig":
        """Paper scale: the defaults. Smoke: a few env steps and updates of a tiny batch."""
        if is_smoke():
            overrides.setdefault("agent", RLPDConfig.preset("cpu", batch_size=8, utd=2))
            overrides.setdefault("env", dataclasses.replace(HighLevelEnvConfig(), max_episode_steps=6))
            for name, value in (("total_env_steps", 16), ("learning_starts", 4), ("buffer_capacity", 1000),
                                ("eval_every", 8), ("eval_episodes_per_area", 1), ("checkpoint_every", 8),
                                ("demo_batch", 8), ("run_name", "hl_rlpd_smoke")):
                overrides.setdefault(name, value)
        return cls(**overrides)
