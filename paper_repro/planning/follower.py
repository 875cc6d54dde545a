"""The PD waypoint follower: executes a planned 2D path on the same simulated vehicle.

The paper's baseline "list of waypoints is then fed one by one into a proportional-derivative
(PD) position controller", at fixed depth and with no yaw planning. Here:

* the path is resampled to waypoints at most ``waypoint_spacing`` apart (RRT*'s vertices can
  be 8 m apart; a PD fed a point that far saturates each axis separately and leaves the
  segment), and the waypoints are fed one by one: the follower moves on once the vehicle is
  within ``acceptance_radius`` (2D) of the current one, so the commanded point stays about that
  far ahead on the path;
* each waypoint is commanded at the travel depth (``scenario.TRAVEL_ALTITUDE``) and the start's
  constant yaw (the hovering vehicle is holonomic), through :class:`paper_repro.control.PDController`
  and the LL observation of ``envs.common.ll_observation`` anchored at the nominal start pose;
* the vehicle is the composer world of ``sim.task`` (``make_environment``), stepped at the
  10 Hz control rate; the true pose is recorded every step (the paper records at 10 Hz), and a
  collision (``task.collided``) ends the run;
* each run is made to differ, as repeated executions in HoloOcean do, by a seeded start-pose
  offset and seeded Gaussian actuation noise on every command (``FollowerConfig``); the same
  seed gives the same run.

Trajectory length is 2D (the horizontal path at fixed depth, as the paper's 2D paths are): the
sum of distances between consecutive 10 Hz positions from the start until the goal is reached.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, Sequence

import numpy as np

from paper_repro.config import FollowerConfig, NoiseConfig, SimConfig
from paper_repro.control import PDController
from paper_repro.envs.common import ll_observation
from paper_repro.geometry import relative_pose
from paper_repro.planning.map2d import densify, polyline_length
from paper_repro.scenario import TRAINING, TRAVEL_ALTITUDE, Scenario


@dataclasses.dataclass(frozen=True)
class Execution:
    """One run of the follower: the 10 Hz true poses and how it ended."""

    positions: np.ndarray  # (T, 3) world x, y, z at 10 Hz, the start included
    yaws: np.ndarray  # (T,) world yaw
    success: bool
    collided: bool
    collision_with: str | None
    reason: str  # "goal reached" | "collision with <name>" | "timeout"
    seed: int
    control_rate: float  # Hz

    @property
    def length(self) -> float:
        """2D trajectory length (m): sum of horizontal distances between consecutive samples."""
        return polyline_length(self.positions[:, :2])

    @property
    def length_3d(self) -> float:
        return polyline_length(self.positions)

    @property
    def duration(self) -> float:
        return (len(self.positions) - 1) / self.control_rate

    def as_record(self) -> dict:
        return {"length": self.length, "length_3d": self.length_3d, "duration": self.duration,
                "success": self.success, "collided": self.collided, "collision_with": self.collision_with,
                "reason": self.reason, "seed": self.seed, "samples": len(self.positions),
                "positions": self.positions.tolist(), "yaws": np.round(self.yaws, 3).tolist()}


class WaypointFollower:
    """Drives the simulated vehicle along 2D paths; one composer world reused for every run."""

    def __init__(self, scenario: Scenario = TRAINING, config: FollowerConfig = FollowerConfig(),
                 controller=None):
        from paper_repro.sim.task import make_environment  # the simulator: heavy, import on use

        self.scenario = scenario
        self.config = config
        self.controller = controller if controller is not None else PDController()
        sim = SimConfig(noise=NoiseConfig.preset(config.noise))
        self._env = make_environment(scenario, sim)
        self._task = self._env.task
        self.nominal_start = np.array([*scenario.start_position[:2], TRAVEL_ALTITUDE, 0.0, 0.0, scenario.start_yaw])
        self.control_rate = 1.0 / sim.control_timestep

    def close(self) -> None:
        self._env.close()

    def __enter__(self) -> "WaypointFollower":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def run(self, path: np.ndarray, seed: int = 0,
            on_step: Callable[[int, np.ndarray, np.ndarray], None] | None = None) -> Execution:
        """Follow ``path`` ((N, 2) world x, y from near the start to the goal) once.

        ``on_step(step, true_pose, target_xy)`` is called after every control step (for
        recordings). Returns the :class:`Execution` (success, collision or timeout).
        """
        path = np.asarray(path, dtype=np.float64)
        if path.ndim != 2 or path.shape[0] < 1 or path.shape[1] < 2 or not np.all(np.isfinite(path)):
            raise ValueError(f"path must be an (N, 2) array of finite world [x, y] points; got shape {path.shape}")
        cfg = self.config
        waypoints = densify(path[:, :2], cfg.waypoint_spacing) if len(path) > 1 else path[:, :2]
        rng = np.random.default_rng(seed)
        start = self.nominal_start.copy()
        start[:2] += rng.normal(0.0, cfg.start_position_sigma, 2)
        start[5] += rng.normal(0.0, cfg.start_yaw_sigma)
        self._task.start_pose = start
        self._env.random_state.seed(seed % 2**32)  # the sensor-noise draws, if a noise preset is on
        timestep = self._env.reset()
        physics = self._env.physics
        anchor = self.nominal_start
        yaw = float(self.nominal_start[5])
        goal_xy = waypoints[-1]
        max_steps = int(math.ceil(cfg.max_duration * self.control_rate))

        pose = self._task.auv.world_pose(physics)
        positions, yaws = [pose[:3].copy()], [pose[5]]
        index, reason, success = 0, "timeout", False
        for step in range(max_steps):
            raw = timestep.observation
            sensed = np.asarray(raw["auv/pose"], dtype=np.float64)
            while index < len(waypoints) - 1 and np.hypot(*(waypoints[index] - sensed[:2])) < cfg.acceptance_radius:
                index += 1
            target = np.array([waypoints[index][0], waypoints[index][1], TRAVEL_ALTITUDE, 0.0, 0.0, yaw])
            goal = relative_pose(target, anchor)[[0, 1, 2, 5]]
            velocity = np.concatenate([raw["auv/body_velocity"], raw["auv/angular_velocity"]])
            command = self.controller.act(ll_observation(sensed, velocity, raw["auv/linear_acceleration"],
                                                         anchor, goal))
            if cfg.command_noise > 0:
                command = command + rng.normal(0.0, cfg.command_noise, 4)
            timestep = self._env.step(np.clip(command, -1.0, 1.0))
            pose = self._task.auv.world_pose(physics)
            positions.append(pose[:3].copy())
            yaws.append(pose[5])
            if on_step is not None:
                on_step(step, pose, waypoints[index])
            if self._task.collided:
                reason = f"collision with {self._task.collision_with}"
                break
            if index == len(waypoints) - 1 and np.hypot(*(pose[:2] - goal_xy)) < cfg.goal_tolerance:
                reason, success = "goal reached", True
                break
        return Execution(np.array(positions), np.array(yaws), success, bool(self._task.collided),
                         self._task.collision_with, reason, int(seed), self.control_rate)


def follow(path: np.ndarray, scenario: Scenario = TRAINING, config: FollowerConfig = FollowerConfig(),
           seeds: Sequence[int] = (0,)) -> list[Execution]:
    """Execute ``path`` once per seed with a fresh follower (a convenience for notebooks)."""
    with WaypointFollower(scenario, config) as follower:
        return [follower.run(path, seed) for seed in seeds]
