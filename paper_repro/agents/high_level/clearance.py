"""Clearance shaping: a training-only reward term for flying nearer an obstacle than the expert's route.

The paper's HL reward charges a collision only when it happens (``HighLevelEnv.step``). Every policy
trained on randomised layouts learned to pass obstacles closer than the demos it started from: the
expert's route keeps 1 m from every footprint (``ExpertConfig.clearance``, the RRT* baseline's map),
while about a third of the colour twin's successful runs in ``table-colours`` pass nearer than 0.6 m
(vehicle centre to footprint; the hull's half-diagonal is ~0.43 m: ``table-clearance``'s closest
passes), and nearly all of its misses in the paper's scene are collisions. In-distribution, a close pass costs
nothing; out of it, a small error is a collision. This wrapper charges, each HL step, the clearance
missing below ``margin`` at the vehicle's centre, averaged over the step's LL poses (10 Hz, true
poses from ``info["ll_poses"]``), in the footprint map the planners use (``planning.map2d``,
uninflated): ``reward -= reward_scale * weight * mean(max(0, margin - clearance))``.

It reads the simulator's true geometry, as the reward's distance term reads the true pose: the
policy still sees only its camera, sonar and proprioception. Nothing else changes (observation,
termination, the env's own reward terms), and it is a training device only: evaluation flies the
plain env. ``info["clearance"]`` is the step's closest pass (m, centre to footprint; inf without
obstacles).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import gymnasium
import numpy as np

from paper_repro.config import DemoConfig
from paper_repro.config.checks import check_number
from paper_repro.planning.map2d import ObstacleMap


@dataclasses.dataclass(frozen=True)
class ClearanceShaping:
    """The shaping term's two numbers."""

    margin: float = DemoConfig().expert.clearance  # m from a footprint: the expert's route clearance (1 m)
    weight: float = 20.0  # reward per metre missing, per HL step, before the env's reward_scale

    def __post_init__(self) -> None:
        check_number(self, "margin", low=0.0, low_open=True, high=5.0)
        check_number(self, "weight", low=0.0)

    def penalty(self, clearances: np.ndarray) -> float:
        """The term, before ``reward_scale``, for one HL step's per-LL-step clearances (m)."""
        clearances = np.asarray(clearances, dtype=np.float64)
        if clearances.size == 0:
            return 0.0
        return float(self.weight * np.mean(np.clip(self.margin - clearances, 0.0, None)))


class ClearancePenalty(gymnasium.Wrapper):
    """``paper_repro/HighLevel-v0`` with :class:`ClearanceShaping` subtracted from each step's reward."""

    def __init__(self, env: gymnasium.Env, shaping: ClearanceShaping = ClearanceShaping()):
        if not isinstance(shaping, ClearanceShaping):
            raise TypeError(f"shaping = {shaping!r} is not allowed: pass a ClearanceShaping")
        super().__init__(env)
        self.shaping = shaping
        self._map: ObstacleMap | None = None

    # The trainer and evaluate() read these of the HL env they are given.
    @property
    def config(self):
        return self.env.unwrapped.config

    @property
    def scenario(self):
        return self.env.unwrapped.scenario

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._map = ObstacleMap.from_scenario(self.scenario, inflate=0.0)  # this episode's layout
        return obs, info

    def step(self, action):
        if self._map is None:
            raise RuntimeError("ClearancePenalty.step: call reset() first")
        obs, reward, terminated, truncated, info = self.env.step(action)
        poses = np.asarray(info["ll_poses"], dtype=np.float64).reshape(-1, 6)
        clearances = self._map.clearance(poses[:, :2]) if len(poses) else np.zeros(0)
        reward = float(reward - self.config.reward_scale * self.shaping.penalty(clearances))
        return obs, reward, terminated, truncated, {**info, "clearance": float(np.min(clearances, initial=np.inf))}
