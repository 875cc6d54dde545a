"""Expert interventions during HL training: the scripted expert takes over before a close pass.

Every randomised pipeline misses the paper's scene by collisions (``table-colours``), and its RLPD
run learns what a collision costs only by having one. HIL-SERL (Luo et al. 2024) trains the same
SERL agent with a person who takes the controls when the robot is about to fail, and RLIF (Luo et
al. 2023) treats the take-over itself as the learning signal: the action that made the person step
in is charged. The kit's "person" is its scripted expert (``demos.expert``), which knows the map.

Each HL step of a training episode, :class:`Intervener` looks at the agent's proposed subgoal: if
the straight line from the vehicle to it passes nearer than ``InterventionRule.trigger`` to an
obstacle's footprint (vehicle centre to footprint, ``planning.map2d`` uninflated), the expert
replans from the vehicle's pose and flies this step and the next ``hold - 1`` instead. The
trainer stores what was flown (``interventions_train``), and, when ``penalty`` is on, the proposal
that was refused as a transition of its own that ends the episode with the collision penalty, as
if it had been flown into the obstacle (RLIF's signal, in the env's reward units). With ``into_demos``
the expert's flown transitions also join the demonstrations' half of every update batch, as
HIL-SERL adds its interventions to the demo buffer (``interventions_train.mixed_batch``).

It reads the simulator's true geometry and pose, as the expert did when it recorded the demos; the
policy sees only its camera, sonar and proprioception, and evaluation flies it alone.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping

import numpy as np

from paper_repro.config import DemoConfig, ExpertConfig
from paper_repro.config.checks import check_number
from paper_repro.demos.expert import ScriptedExpert
from paper_repro.demos.route import NoRouteError
from paper_repro.planning.map2d import ObstacleMap

SEGMENT_POINTS = 16  # points along the vehicle-to-subgoal line where the clearance is measured
FALLBACK_CLEARANCES = (0.6, 0.45)  # m: the route clearance when the expert's own (1 m) cannot start here (ExpertConfig: >= 0.45)


@dataclasses.dataclass(frozen=True)
class InterventionRule:
    """When the expert takes over, for how long, and what the refused proposal costs."""

    trigger: float = DemoConfig().expert.hard_clearance  # m: the expert's hard limit (the hull: ~0.43 m)
    hold: int = 2  # HL steps the expert flies once it takes over (this one included)
    penalty: bool = True  # store the refused proposal as a collision (RLIF)
    into_demos: bool = False  # the expert's flown transitions also feed the demo half of each batch (HIL-SERL)

    def __post_init__(self) -> None:
        check_number(self, "trigger", low=0.0, low_open=True, high=5.0)
        check_number(self, "hold", low=1, high=100, integer=True)
        for name in ("penalty", "into_demos"):
            if not isinstance(getattr(self, name), bool):
                raise TypeError(f"InterventionRule.{name} = {getattr(self, name)!r} is not allowed: True or False")

    def settings(self) -> dict[str, Any]:
        """The rule as run folders and results files keep it: ``into_demos`` only when on, so the runs and
        records made before it existed keep matching their rule."""
        kept = dataclasses.asdict(self)
        if not self.into_demos:
            del kept["into_demos"]
        return kept


def subgoal_xy(action: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """The world x-y point an HL action [dx, dy, dz, dpsi] asks for, in its subgoal frame [x, y, z, r, p, yaw]."""
    c, s = np.cos(frame[5]), np.sin(frame[5])
    return np.array([frame[0] + c * action[0] - s * action[1], frame[1] + s * action[0] + c * action[1]])


class Intervener:
    """``reset(scenario)`` per episode; ``act(proposed, info)`` returns the HL action to fly and whether
    the expert flies it; ``interventions`` counts this episode's take-overs."""

    def __init__(self, rule: InterventionRule = InterventionRule(), expert: ExpertConfig = ExpertConfig()):
        if not isinstance(rule, InterventionRule):
            raise TypeError(f"rule = {rule!r} is not allowed: pass an InterventionRule")
        self.rule, self.expert_config = rule, expert
        self._map: ObstacleMap | None = None
        self._scenario = None
        self._expert: ScriptedExpert | None = None
        self._left = 0  # HL steps the expert still flies
        self.interventions = 0
        self.expert_steps = 0

    def reset(self, scenario) -> None:
        """A new episode in ``scenario`` (the env's layout after its reset)."""
        self._scenario, self._map = scenario, ObstacleMap.from_scenario(scenario, inflate=0.0)
        self._expert, self._left, self.interventions, self.expert_steps = None, 0, 0, 0

    def closest(self, proposed: np.ndarray, info: Mapping[str, Any]) -> float:
        """The least clearance (m) along the straight line from the vehicle to the proposed subgoal."""
        start = np.asarray(info["pose"], dtype=np.float64)[:2]
        end = subgoal_xy(np.asarray(proposed, dtype=np.float64), np.asarray(info["subgoal_frame"], dtype=np.float64))
        points = start + np.linspace(0.0, 1.0, SEGMENT_POINTS)[:, None] * (end - start)
        return float(np.min(self._map.clearance(points)))

    def act(self, proposed: np.ndarray, info: Mapping[str, Any]) -> tuple[np.ndarray, bool, bool]:
        """(the env action to fly, the expert flies it, a new take-over starts at this step)."""
        if self._map is None:
            raise RuntimeError("Intervener.act: call reset(scenario) first")
        started = False
        if self._left == 0 and self.closest(proposed, info) < self.rule.trigger:
            self._expert = self._take_over(info)
            started = self._expert is not None
            if started:
                self._left, self.interventions = self.rule.hold, self.interventions + 1
        if self._left == 0:
            return np.asarray(proposed, dtype=np.float32), False, False
        self._left -= 1
        self.expert_steps += 1
        return self._expert.act(None, info), True, started

    def _take_over(self, info: Mapping[str, Any]) -> ScriptedExpert | None:
        """The expert with a route planned from the vehicle's pose; None when no route starts there (the
        vehicle is nearly touching an obstacle: the proposal flies)."""
        for clearance in (self.expert_config.clearance, *FALLBACK_CLEARANCES):
            expert = ScriptedExpert(self._scenario, dataclasses.replace(self.expert_config, clearance=clearance))
            try:
                expert.reset(info["pose"], info["goal"])
            except NoRouteError:
                continue
            return expert
        return None


def refused_reward(info: Mapping[str, Any], config) -> float:
    """What the refused proposal is charged: the step's reward had it ended in a collision here
    (``HighLevelEnv.step``: distance and heading terms, the collision penalty, times ``reward_scale``)."""
    terms = config.distance_weight * float(info["distance"]) + config.heading_weight * float(info["heading_error"])
    return float(config.reward_scale * -(terms + config.collision_penalty))
