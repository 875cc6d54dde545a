"""``paper_repro/LowLevel-v0``: the paper's LL MDP for SAC + HER.

Open water, a goal pose drawn uniformly in a 4x4x4 m cube around the start with a random
yaw, 10 Hz thrust commands [Tx, Ty, Tz, Tpsi], sparse reward: -1 every step, +1 on
reaching the goal (within 0.2 m and 0.2 rad), i.e. 0 on success. Episodes never
terminate on success (that would bias HER's relabelled goals); they are truncated.

Runs and episodes. A *run* is ``max_episode_steps`` steps of physics from one reset of the
world. In the paper's setting (the defaults) a run is one episode with one goal, from rest.
For training the LL for its real job (``LowLevelEnvConfig``'s probabilities), a run may start
with a random velocity and heading, and may re-anchor its goal every ``reissue_interval``
steps, as ``HighLevel-v0`` re-issues a subgoal from wherever the vehicle is. Each re-anchored
subgoal is then an episode of its own: it ends truncated, and the next ``reset()`` (without
seed or options: what a vector env's auto-reset calls) continues the same run from the state
the last subgoal left, with the observation anchored at the current pose. HER relabels goals
within an episode, so every relabelled goal is expressed in the frame of its own anchor. Any
``reset`` with a seed or options, and the first reset after a run's end, starts a new run.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from gymnasium import spaces

from paper_repro.config import LowLevelEnvConfig
from dm_control.rl.control import PhysicsError

from paper_repro.envs.common import (ComposerAdapter, check_finite, check_options, goal_errors, in_workspace,
                                     ll_observation, ll_spaces, pose_option, validate_action, with_water)
from paper_repro.geometry import compose_pose, relative_pose
from paper_repro.scenario import OPEN_WATER, Scenario, get_scenario
from paper_repro.sim.task import make_environment


class LowLevelEnv(ComposerAdapter):
    """Goal-conditioned pose reaching with the 8-thruster vehicle."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    RESET_OPTIONS = ("goal",)  # any other key is an error naming these

    def __init__(self, config: LowLevelEnvConfig = LowLevelEnvConfig(), scenario: Scenario = OPEN_WATER,
                 render_mode: str | None = None, dynamics: str | None = None,
                 current: tuple[float, float, float] | None = None):
        self._check_render_mode(render_mode)
        # The keywords win over the config: gymnasium.make(..., dynamics="holoocean", current=(0, 0.2, 0)).
        config = dataclasses.replace(config, sim=with_water(config.sim, dynamics, current))
        self.config = config
        if isinstance(scenario, str):  # a name, as HighLevel-v0 takes it
            scenario = get_scenario(scenario)
        elif not isinstance(scenario, Scenario):
            raise ValueError(f"scenario = {scenario!r} is not allowed: use a Scenario or a scenario's name")
        self._env = make_environment(scenario, config.sim)
        self._task = self._env.task
        self.observation_space = ll_spaces()
        self.action_space = spaces.Box(-1.0, 1.0, (4,), np.float32)
        self._goal_in_anchor = np.zeros(4)
        self.scenario_start = self._task.start_pose.copy()
        self._anchor = self._task.start_pose.copy()
        self._steps = 0  # in the current episode (subgoal)
        self._run_steps = 0  # since the world was reset
        self._reissue = False  # whether this run re-anchors its goal
        self._continue_run = False  # the last episode ended at a re-anchor; reset() continues the run
        self._needs_reset: str | None = "call reset() before the first step"
        self._last = None

    @property
    def goal_in_anchor(self) -> np.ndarray:
        """The current goal [x, y, z, yaw] in the anchor's heading frame (the run's start, or the
        pose where a re-anchored subgoal was issued)."""
        return self._goal_in_anchor.copy()

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        if self._continue_run and seed is None and not options:
            return self._next_subgoal()
        options = check_options(options, self.RESET_OPTIONS, type(self).__name__)  # before any reseeding
        start = self.scenario_start[:3]
        goal = pose_option(options, "goal", 4, "[x, y, z, yaw]", start, offset=start) if "goal" in options else None
        if goal is not None and abs(goal[3]) > np.pi:
            raise ValueError(f"options['goal'] = {options['goal']!r}: its yaw {goal[3]:g} must be in [-pi, pi] (rad)")
        self._seed(seed)
        if goal is not None:
            self._goal_in_anchor = goal
        else:
            self._goal_in_anchor = self._random_goal()
        cfg = self.config
        # Draw only where a probability is set, so the paper's episodes keep their random stream.
        moving = cfg.moving_start_probability > 0 and self.np_random.random() < cfg.moving_start_probability
        self._reissue = cfg.reissue_probability > 0 and self.np_random.random() < cfg.reissue_probability
        start = np.array([*self.scenario_start[:3], 0.0, 0.0, self.scenario_start[5]])
        velocity = np.zeros(6)
        if moving:
            start[5] = self.np_random.uniform(-np.pi, np.pi)
            limits = np.asarray(cfg.start_velocity_limits, dtype=np.float64)
            velocity = self.np_random.uniform(-limits, limits)
        self._task.start_pose, self._task.start_velocity = start, velocity
        timestep = self._env.reset()
        self._anchor = self._task.start_pose.copy()
        self._steps = self._run_steps = 0
        self._continue_run = False
        self._needs_reset = None
        obs = self._observe(timestep.observation)
        check_finite(obs)
        return obs, self._info(obs)

    def _random_goal(self) -> np.ndarray:
        """The paper's goal (uniform in the cube, any yaw), or with ``subgoal_probability`` one like the
        HL's subgoals: a small turn, a distance uniform in [0, h] in a random direction."""
        cfg, rng = self.config, self.np_random
        h = cfg.goal_half_extent
        if cfg.subgoal_probability > 0 and rng.random() < cfg.subgoal_probability:
            direction = rng.normal(size=3)
            position = rng.uniform(0.0, h) * direction / max(np.linalg.norm(direction), 1e-9)
            return np.concatenate([position, rng.uniform(-cfg.subgoal_max_turn, cfg.subgoal_max_turn, 1)])
        return np.concatenate([rng.uniform(-h, h, 3), rng.uniform(-np.pi, np.pi, 1)])

    def _next_subgoal(self):
        """Re-anchor at the current (observed) pose, as the HL env does, and issue the next subgoal."""
        self._continue_run = False
        old_anchor = self._anchor
        self._anchor = np.asarray(self._last["auv/pose"], dtype=np.float64).copy()
        draw, cfg = self.np_random.random(), self.config
        if draw < cfg.repeat_probability:
            pass  # re-issued: the same relative subgoal from the new pose
        elif draw < cfg.repeat_probability + cfg.hold_probability:
            world = compose_pose(old_anchor, self._goal_in_anchor)  # held still: the same world goal, re-expressed
            self._goal_in_anchor = relative_pose(world, self._anchor)[[0, 1, 2, 5]]
        else:
            self._goal_in_anchor = self._random_goal()
        self._steps = 0
        obs = self._observe(self._last)  # the last step's readings, now relative to the new anchor
        return obs, self._info(obs)

    def step(self, action):
        """One 10 Hz step. A physics error or leaving the workspace (``envs/common.py``) ends the
        episode (terminated) and the next ``step`` needs a ``reset``; else episodes are truncated."""
        if self._needs_reset:
            raise RuntimeError(f"{type(self).__name__}.step: {self._needs_reset}")
        command = validate_action(action, self.action_space)
        physics_error = None
        try:
            timestep = self._env.step(command)
            raw = timestep.observation
        except PhysicsError as error:  # MuJoCo has reset its state: this episode is over
            physics_error = str(error)
            self._needs_reset = f"the episode ended on a physics error ({error}); call reset() first"
            raw = self._last
        self._steps += 1
        self._run_steps += 1
        obs = self._observe(raw)
        info = self._info(obs)
        outside = not in_workspace(info["pose"], self.scenario_start[:3])
        if outside:
            self._needs_reset = "the vehicle left the workspace; call reset() first"
        info.update(out_of_workspace=outside, physics_error=physics_error)
        reward = 0.0 if info["is_success"] else -1.0  # = compute_reward(...) for this one transition
        terminated = bool(outside or physics_error is not None)
        run_over = self._run_steps >= self.config.max_episode_steps
        reanchor = self._reissue and self._steps >= self.config.reissue_interval and not run_over and not terminated
        self._continue_run = reanchor
        check_finite(obs, reward)
        return obs, reward, terminated, bool(not terminated and (run_over or reanchor)), info

    def compute_reward(self, achieved_goal, desired_goal, info) -> np.ndarray | float:
        """Vectorised sparse reward: 0 where the goal is reached, -1 elsewhere."""
        return self.is_success(achieved_goal, desired_goal).astype(np.float64) - 1.0

    def is_success(self, achieved_goal, desired_goal) -> np.ndarray:
        distance, yaw_error = goal_errors(achieved_goal, desired_goal)
        return (distance < self.config.success_distance) & (yaw_error < self.config.success_yaw)

    def _observe(self, raw: dict) -> dict[str, np.ndarray]:
        self._last = raw
        velocity = np.concatenate([raw["auv/body_velocity"], raw["auv/angular_velocity"]])
        return ll_observation(raw["auv/pose"], velocity, raw["auv/linear_acceleration"], self._anchor,
                              self._goal_in_anchor)

    def _info(self, obs) -> dict[str, Any]:
        distance, yaw_error = goal_errors(obs["achieved_goal"], obs["desired_goal"])
        success = distance < self.config.success_distance and yaw_error < self.config.success_yaw
        return {
            "is_success": bool(success),
            "position_error": float(distance),
            "yaw_error": float(yaw_error),
            "collision": self._task.collided,
            "pose": self._task.auv.world_pose(self._env.physics),
        }

