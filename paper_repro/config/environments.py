"""The Gymnasium environments' configs: the paper's LL and HL MDPs."""

from __future__ import annotations

import dataclasses
import math

from paper_repro.config.checks import check_names, check_number, check_shape, reject
from paper_repro.config.simulator import SimConfig
from paper_repro import scenario as scenario_lib


# Random start velocities for LL training (body frame): about the vehicle's top speeds in surge and
# sway (sim/vehicle.py), less in heave, no roll or pitch rate, a brisk yaw rate. The "holoocean" preset
# is several times faster (terminal ~7 m/s); its limits are the HL subgoal bound's 3.8 m/s.
START_VELOCITY_LIMITS_BY_DYNAMICS = {
    "fossen": (0.9, 0.75, 0.5, 0.0, 0.0, 0.6),
    "holoocean": (3.8, 3.8, 2.0, 0.0, 0.0, 1.0),
}
START_VELOCITY_LIMITS = START_VELOCITY_LIMITS_BY_DYNAMICS["fossen"]
SUBGOAL_REFERENCES = ("held", "pose")  # HighLevelEnvConfig.subgoal_reference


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
            reject(self, "start_velocity_limits", "must be 6 non-negative speeds [u, v, w (m/s), p, q, r (rad/s)]")
        check_number(self, "reissue_interval", low=1, high=self.max_episode_steps, integer=True)

    def from_rest(self) -> "LowLevelEnvConfig":
        """The same MDP with the paper's episodes only (from rest, goal held): the evaluation protocol."""
        return dataclasses.replace(self, moving_start_probability=0.0, reissue_probability=0.0,
                                   subgoal_probability=0.0)


@dataclasses.dataclass(frozen=True)
class HighLevelEnvConfig:
    """The paper's HL MDP: a body-frame subgoal every 0.5 s, executed by a LL controller.

    ``subgoal_reference``: the frame a subgoal is relative to. ``"pose"`` (kit v1, and every HL
    policy trained before it had a choice): the measured pose at the HL step. ``"held"`` (the
    default): the measured position at the *held* depth and heading, those of the previous
    subgoal's target, as a depth- and heading-hold autopilot keeps them. Re-issuing from the
    measured pose lets whatever the LL leaves undone within its tolerance (0.2 m, 0.2 rad) build up
    from one HL step to the next: the shipped LL sinks 9 cm per 0.5 s at speed and turns 1 deg per
    step on an oblique subgoal, and nothing in a re-anchored subgoal tells it so. With the reference
    held, that error is in the next subgoal, and the LL removes it. ``hold_band`` (m, rad) caps how
    far the held depth and heading may sit from the measured ones (the LL's own tolerance, so a
    vehicle that cannot follow, e.g. blocked by an obstacle, never accumulates a runaway reference).
    The HL's state shows the frame's depth and heading offsets from the body (zero in "pose");
    ``info["subgoal_frame"]`` gives the whole frame (the privileged expert acts in it).
    """

    scenario: str = "training"
    goal_areas: tuple[str, ...] = scenario_lib.SEEN_AREAS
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
    subgoal_reference: str = "held"  # or "pose" (see above)
    hold_band: tuple[float, float] = (0.2, 0.2)  # m, rad: held depth and heading at most this far from the measured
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
        if self.subgoal_reference not in SUBGOAL_REFERENCES:
            reject(self, "subgoal_reference", f"must be one of {', '.join(map(repr, SUBGOAL_REFERENCES))}")
        check_shape(self, "hold_band", 2)
        if not (0.0 <= self.hold_band[0] and 0.0 <= self.hold_band[1] <= math.pi):
            reject(self, "hold_band", "must be [depth (m) >= 0, heading (rad) in [0, pi]]")
