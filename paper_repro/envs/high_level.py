"""``paper_repro/HighLevel-v0``: the paper's HL MDP.

Every HL step (2 Hz) the policy picks a subgoal [dx, dy, dz, dpsi] in
[-1.9, 1.9]^3 x [-pi, pi], relative to the vehicle's current position at the held depth and
heading (heading frame: dx forward, dy left, dz up; ``HighLevelEnvConfig.subgoal_reference``:
"held", the default, keeps the previous subgoal's depth and heading as the reference, within
``hold_band`` of the measured ones; "pose", kit v1's, re-anchors at the measured pose).
``info["subgoal_frame"]`` is that frame, [x, y, z, roll, pitch, yaw], for the next step. A
low-level controller (the trained SAC+HER policy by default, or the PD controller) drives
toward it for 5 steps at 10 Hz, with its own observation anchored at that frame (its training
re-anchors at the measured pose, so a held frame starts it up to ``hold_band`` off its anchor).

Observation: ``camera`` uint8 (84, 84, 3) with fog; ``sonar`` float32 (100, 100, 3), the
last three FLS frames (one per HL step, oldest first); ``state`` float32 (21): body
velocity nu (6), linear acceleration (3), the goal relative to the body (6: position in
the heading frame, roll, pitch, relative yaw), and the subgoal frame relative to the body (6:
[0, 0, dz, 0, 0, dyaw], within ``hold_band``; all zero in the "pose" frame, where kit v1 had the
goal's zero desired twist), so the policy sees what its next subgoal will be relative to.

Reward (paper): minus the distance to the goal and minus the heading error, +1 on coming
within 1.9 m of the goal (episode ends), a heavy penalty on collision (episode ends); all
scaled by ``reward_scale``. The goal's desired heading is the bearing from the start to
the goal (facing the way there).

``info`` carries the true (noise-free) world pose, the goal, the distance and heading
error, success and collision flags, the subgoal, and ``ll_poses``: the true poses after
each LL step of the HL step (10 Hz), from which trajectory lengths are measured.

Inputs are checked (``envs/common.py``): ``reset`` options are ``goal`` [x, y, z], ``goal_area``
(a name) and ``start_pose`` [x, y, z, yaw], inside the workspace, and ``layout_seed`` (randomised
scenes only); anything else is an error.

Randomised scenes (``scenario="randomised"``, ``"randomised_<N>"``, ``"randomised_capsule"``,
``"randomised_dense"``, ``"randomised_boxes"``, ``"randomised_colours"``: see
``scenario.randomised_scenes``): every reset flies in a layout of ``scenario.random_layout``, layout
``options["layout_seed"]`` or, without it, one drawn from the env's seeded RNG among the training
layouts (the first N for ``randomised_<N>``). A new layout rebuilds the MuJoCo world (camera and
sonar see its obstacles); the sensor-noise stream carries over, so a seeded reset gives the same
episode whichever layout came before. Goals come from the layout's areas
(``scenario.LAYOUT_GOAL_AREAS``) and ``info["layout_seed"]`` says which layout it was.
``"randomised_plus_training"`` mixes the paper's scene in: a reset without ``layout_seed`` flies
there, to its seen areas, with probability ``scenario.TRAINING_SCENE_SHARE`` (drawn from the seeded
RNG), or always when ``goal_area`` names one of the paper scene's areas; ``info["layout_seed"]`` is
then None and ``info["scene"]`` (every randomised family's) names the scene. The colour layouts mix it
in so too (``"randomised_colours_plus_training"``), or repainted each episode
(``"randomised_colours_plus_recoloured_training"``: ``scenario.TRAINING_RANDOM_COLOURS``).
An episode also ends (terminated, counted as a collision: the same penalty) when the vehicle
leaves the workspace (``info["out_of_workspace"]``) or MuJoCo reports a divergent state
(``info["physics_error"]``); after that, ``step`` needs a ``reset`` first.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np
from dm_control.rl.control import PhysicsError
from gymnasium import spaces

from paper_repro import control
from paper_repro.config import HighLevelEnvConfig, NoiseConfig
from paper_repro.envs.common import (ComposerAdapter, check_finite, check_options, in_workspace, ll_observation,
                                     pose_option, validate_action, with_water)
from paper_repro.geometry import relative_pose, wrap_angle
from paper_repro.scenario import (HELD_OUT_LAYOUT_SEED, LAYOUT_GOAL_AREAS, SEEN_AREAS, RandomisedScenes,
                                  Scenario, check_layout_seed, get_scenario, randomised_scenes)
from paper_repro.sim.task import make_environment

STATE_SIZE = 21
RESET_OPTIONS = ("goal", "goal_area", "start_pose", "layout_seed")


class HighLevelEnv(ComposerAdapter):
    """Subgoal-level navigation among the scenario's obstacles, from camera, sonar and proprioception."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(self, config: HighLevelEnvConfig = HighLevelEnvConfig(), controller: Any = "default",
                 fog_density: float | None = None, noise: str | NoiseConfig | None = None,
                 render_mode: str | None = None, dynamics: str | None = None,
                 current: tuple[float, float, float] | None = None, scenario: str | None = None):
        self._check_render_mode(render_mode)
        config = _with_conditions(config, fog_density, noise, dynamics, current, scenario)
        self.config = config
        self._scenes = randomised_scenes(config.scenario)  # None: a fixed scenario
        self._layout_seed: int | None = None if self._scenes is None else 0
        self.scenario = get_scenario(config.scenario)
        self._goal_areas = _areas_to_draw(config, self._scenes)
        for name in self._goal_areas:
            self.scenario.goal_area(name)  # clear error for unknown areas
        self.controller = control.resolve_controller(controller, dynamics=config.sim.dynamics)
        self._env = make_environment(self.scenario, config.sim)
        self._task = self._env.task
        cam, son = config.sim.camera, config.sim.sonar
        self.observation_space = spaces.Dict(
            {
                "camera": spaces.Box(0, 255, (cam.height, cam.width, 3), np.uint8),
                # HoloOcean's sonar is not clipped (noise can push a bin past 1); the kit's model is.
                "sonar": spaces.Box(0.0, np.inf if son.model == "holoocean" else 1.0,
                                    (son.n_range_bins, son.n_azimuth_bins, config.sonar_stack), np.float32),
                "state": spaces.Box(-np.inf, np.inf, (STATE_SIZE,), np.float32),
            }
        )
        m = config.max_subgoal
        self.action_space = spaces.Box(
            np.array([-m, -m, -m, -np.pi], np.float32), np.array([m, m, m, np.pi], np.float32), dtype=np.float32
        )
        self._sonar_frames: deque = deque(maxlen=config.sonar_stack)
        self._goal = np.zeros(6)
        self.goal_area: str | None = None
        self._steps = 0
        self._raw: dict = {}
        self._needs_reset = "call reset() before the first step"

    @property
    def goal_pose_world(self) -> np.ndarray:
        """The goal pose [x, y, z, roll, pitch, yaw] in the world."""
        return self._goal.copy()

    # ---------------------------------------------------------------- gym API

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        options = check_options(options, RESET_OPTIONS, type(self).__name__)
        layout_seed = self._layout_option(options)
        # Every option checked before anything is reseeded, against the layout asked for if one is.
        asked = None if self._scenes is None or layout_seed in (None, self._layout_seed) \
            else self._scenes.layout(layout_seed)
        start_pose = self._start_pose(options, asked)
        explicit_goal = self._goal_option(options, asked)
        self._seed(seed)
        try:
            return self._reset_in_scene(options, layout_seed, asked, start_pose, explicit_goal)
        except Exception as error:  # e.g. a start outside a drawn layout's workspace: no half-made episode
            self._needs_reset = f"the last reset failed ({error}); call reset() again"
            raise

    def _reset_in_scene(self, options: dict, layout_seed: int | None, asked: Scenario | None,
                        start_pose: np.ndarray, explicit_goal: np.ndarray | None):
        """The rest of ``reset`` once the options are checked and the env is seeded (``asked``: the
        layout ``layout_seed`` names, when it is not the current one)."""
        if self._scenes is not None:
            self._use_scene(layout_seed, options.get("goal_area"), asked)
            start_pose = self._start_pose(options)  # the new scene's start
            explicit_goal = self._goal_option(options)  # the goal against it, too
        self._goal, self.goal_area = self._choose_goal(options, explicit_goal)
        self._task.start_pose = start_pose
        timestep = self._env.reset()
        touching = self._task.contact(self._env.physics) if "start_pose" in options else None
        if touching is not None:
            raise ValueError(f"options['start_pose'] = {options['start_pose']!r} puts the vehicle's hull against "
                             f"{'the seafloor (z = 0)' if touching == 'seafloor' else 'the obstacle ' + repr(touching)}"
                             ": give a start in open water")
        self._needs_reset = None
        self._raw = timestep.observation
        self._steps = 0
        self._reference = (float(start_pose[2]), float(start_pose[5]))
        frame = self._task.read_sonar(self._env.physics, self._env.random_state)
        self._sonar_frames.clear()
        self._sonar_frames.extend([frame] * self.config.sonar_stack)
        obs = self._observation()
        check_finite(obs)
        return obs, self._info(obs, subgoal=None)

    def step(self, action):
        if self._needs_reset:
            raise RuntimeError(f"{type(self).__name__}.step: {self._needs_reset}")
        subgoal = validate_action(action, self.action_space)
        anchor = self._subgoal_frame()
        measured_yaw = float(self._raw["auv/pose"][5])
        if abs(wrap_angle(anchor[5] - measured_yaw) + float(subgoal[3])) > np.pi:
            # The held heading plus the subgoal's turn would pass half a turn, which the LL, seeing the
            # goal's yaw wrapped, would fly the other way round: this subgoal turns from the measured heading.
            anchor[5] = measured_yaw
        ll_poses = []  # true poses at the 10 Hz LL rate, for trajectory lengths
        physics_error = None
        for _ in range(self.config.ll_steps_per_hl_step):
            ll_obs = ll_observation(self._raw["auv/pose"], self._velocity(), self._raw["auv/linear_acceleration"],
                                    anchor, subgoal)
            try:
                timestep = self._env.step(self.controller.act(ll_obs))
            except PhysicsError as error:  # MuJoCo has reset its state: this episode is over
                physics_error = str(error)
                self._needs_reset = f"the episode ended on a physics error ({error}); call reset() first"
                break
            self._raw = timestep.observation
            ll_poses.append(self._task.auv.world_pose(self._env.physics))
            if self._task.collided:
                break
        self._steps += 1
        self._reference = (anchor[2] + float(subgoal[2]), anchor[5] + float(subgoal[3]))
        self._sonar_frames.append(self._task.read_sonar(self._env.physics, self._env.random_state))
        obs = self._observation()
        distance, heading_error = self._errors()
        cfg = self.config
        outside = not in_workspace(self._task.auv.world_pose(self._env.physics), self.scenario.start_position)
        success = distance < cfg.success_radius and physics_error is None
        failed = self._task.collided or outside or physics_error is not None
        reward = -(cfg.distance_weight * distance + cfg.heading_weight * heading_error)
        if success:
            reward += cfg.success_bonus
        if failed:
            reward -= cfg.collision_penalty
        terminated = bool(success or failed)
        truncated = (not terminated) and self._steps >= cfg.max_episode_steps
        info = self._info(obs, subgoal=subgoal)
        info.update(ll_poses=np.array(ll_poses), out_of_workspace=outside, physics_error=physics_error)
        reward = float(cfg.reward_scale * reward)
        check_finite(obs, reward)
        return obs, reward, terminated, truncated, info


    # ---------------------------------------------------------------- internals

    def _start_pose(self, options: dict, scene: Scenario | None = None) -> np.ndarray:
        """The scenario's start, or ``options["start_pose"]`` = [x, y, z, yaw] (e.g. a perturbed start),
        checked in ``scene`` (default: the current one)."""
        scene = scene or self.scenario
        if "start_pose" not in options:
            return np.array([*scene.start_position, 0.0, 0.0, scene.start_yaw])
        start = pose_option(options, "start_pose", 4, "[x, y, z, yaw]", scene.start_position)
        return np.array([start[0], start[1], start[2], 0.0, 0.0, start[3]])

    def _goal_option(self, options: dict, scene: Scenario | None = None) -> np.ndarray | None:
        """``options["goal"]`` [x, y, z] checked in ``scene`` (default: the current one; None when
        absent); a ``goal_area`` name checked."""
        scene = scene or self.scenario
        if "goal" in options:
            if options.get("goal_area") is not None:
                raise ValueError("options 'goal' and 'goal_area' exclude each other: give one")
            goal = pose_option(options, "goal", 3, "[x, y, z]", scene.start_position)
            if goal[2] < 0.0:
                raise ValueError(f"options['goal'] = {options['goal']!r} is below the seafloor (z = 0): give z >= 0")
            return goal
        name = options.get("goal_area")  # None: a random one of the config's areas
        if name is not None:
            if not isinstance(name, str):
                raise ValueError(f"options['goal_area'] = {name!r} must be a goal area's name or None")
            if not self._mixes_training():
                self.scenario.goal_area(name)  # unknown names: an error listing the known ones
            elif name not in LAYOUT_GOAL_AREAS:  # (every layout has those)
                self._scenes.training_scene.goal_area(name)  # the paper's scene's areas, or an error listing them
                if "layout_seed" in options:
                    raise ValueError(f"options['goal_area'] = {name!r} is in the paper's scene, options['layout_seed'] "
                                     f"picks a layout: give one of them (a layout's areas: {', '.join(LAYOUT_GOAL_AREAS)})")
        return None

    def _choose_goal(self, options: dict, position: np.ndarray | None) -> tuple[np.ndarray, str | None]:
        start = np.asarray(self.scenario.start_position)
        if position is not None:
            area_name = None
        else:
            area_name = options.get("goal_area")
            if area_name is None:
                areas = SEEN_AREAS if self._in_training_scene() else self._goal_areas
                area_name = areas[int(self.np_random.integers(len(areas)))]
            position = self.scenario.goal_area(area_name).sample(self.np_random)
        bearing = float(np.arctan2(position[1] - start[1], position[0] - start[0]))
        return np.array([*position, 0.0, 0.0, bearing]), area_name

    def _layout_option(self, options: dict) -> int | None:
        """``options["layout_seed"]`` checked (None when absent); only randomised scenes have layouts."""
        if "layout_seed" not in options:
            return None
        if self._scenes is None:
            raise ValueError(f"options['layout_seed'] is only for randomised scenes (scenario='randomised', "
                             "'randomised_<N>', 'randomised_capsule', 'randomised_dense', 'randomised_boxes', "
                             "'randomised_colours' or "
                             f"'randomised_plus_training'); this env's scenario is {self.config.scenario!r}")
        return check_layout_seed(options["layout_seed"], "options['layout_seed']")

    def _mixes_training(self) -> bool:
        return self._scenes is not None and self._scenes.training_share > 0

    def _in_training_scene(self) -> bool:
        return self._mixes_training() and self.scenario is self._scenes.training_scene

    def _use_scene(self, layout_seed: int | None, goal_area: str | None, layout: Scenario | None = None) -> None:
        """Fly in layout ``layout_seed`` (``layout``, when already drawn), or (None) in a drawn one; a family
        that mixes the paper's scene in goes there when ``goal_area`` is one of its areas, or on a draw of
        ``np_random``."""
        if self._mixes_training() and layout_seed is None:
            if goal_area is not None:
                training = goal_area not in LAYOUT_GOAL_AREAS
            else:
                training = bool(self.np_random.random() < self._scenes.training_share)
            if training:
                if not self._in_training_scene():
                    self._rebuild(self._scenes.training_scene, None)
                return
        if layout_seed is None:
            layout_seed = int(self.np_random.integers(self._scenes.layouts or HELD_OUT_LAYOUT_SEED))
        if layout_seed != self._layout_seed:  # (None in the paper's scene)
            self._rebuild(layout or self._scenes.layout(layout_seed), layout_seed)

    def _rebuild(self, scene: Scenario, layout_seed: int | None) -> None:
        """Rebuild the world for ``scene``; the composer random state (the sensor noise, just seeded)
        moves to the new world."""
        noise_state = self._env.random_state.get_state()
        old = self._env
        self._env = make_environment(scene, self.config.sim)
        self._env.random_state.set_state(noise_state)
        self._task = self._env.task
        old.task.close_camera()  # its GL context
        old.close()
        self.scenario, self._layout_seed = scene, layout_seed

    def _subgoal_frame(self) -> np.ndarray:
        """The pose the next subgoal is relative to (and the LL's anchor): the measured pose, or with
        ``subgoal_reference="held"`` the measured position at the held depth and heading (the last
        subgoal's), each kept within ``hold_band`` of the measured value."""
        pose = np.array(self._raw["auv/pose"], dtype=np.float64)
        if self.config.subgoal_reference == "held":
            band_z, band_yaw = self.config.hold_band
            z_ref, yaw_ref = self._reference
            pose[2] = pose[2] + np.clip(z_ref - pose[2], -band_z, band_z)
            pose[5] = pose[5] + np.clip(wrap_angle(yaw_ref - pose[5]), -band_yaw, band_yaw)
        return pose

    def _velocity(self) -> np.ndarray:
        return np.concatenate([self._raw["auv/body_velocity"], self._raw["auv/angular_velocity"]])

    def _observation(self) -> dict[str, np.ndarray]:
        pose = np.asarray(self._raw["auv/pose"], dtype=np.float64)
        goal_in_body = relative_pose(self._goal, pose)
        frame = self._subgoal_frame()
        frame_in_body = np.array([0.0, 0.0, frame[2] - pose[2], 0.0, 0.0, wrap_angle(frame[5] - pose[5])])
        state = np.concatenate([self._velocity(), self._raw["auv/linear_acceleration"], goal_in_body, frame_in_body])
        return {
            "camera": self._task.read_camera(self._env.physics, self._env.random_state),
            "sonar": np.stack(self._sonar_frames, axis=-1).astype(np.float32),
            "state": state.astype(np.float32),
        }

    def _errors(self) -> tuple[float, float]:
        true_pose = self._task.auv.world_pose(self._env.physics)
        distance = float(np.linalg.norm(self._goal[:3] - true_pose[:3]))
        heading_error = float(abs(wrap_angle(self._goal[5] - true_pose[5])))
        return distance, heading_error

    def _info(self, obs, subgoal) -> dict[str, Any]:
        distance, heading_error = self._errors()
        return {
            "pose": self._task.auv.world_pose(self._env.physics),
            "goal": self._goal.copy(),
            "goal_area": self.goal_area,
            "distance": distance,
            "heading_error": heading_error,
            "is_success": distance < self.config.success_radius,
            "collision": self._task.collided,
            "collision_with": self._task.collision_with,
            "subgoal": None if subgoal is None else np.asarray(subgoal, dtype=np.float64),
            "subgoal_frame": self._subgoal_frame(),
            "steps": self._steps,
            **({} if self._scenes is None else {"layout_seed": self._layout_seed, "scene": self.scenario.name}),
        }


def _areas_to_draw(config: HighLevelEnvConfig, scenes: RandomisedScenes | None) -> tuple[str, ...]:
    """The goal areas a reset without a goal draws from: the config's, or in randomised scenes the
    layouts' own (when the config still names the paper's areas, which no layout has)."""
    if scenes is not None and not set(config.goal_areas) & set(scenes.goal_areas):
        return scenes.goal_areas
    return tuple(config.goal_areas)


def _with_conditions(config: HighLevelEnvConfig, fog_density, noise, dynamics=None, current=None,
                     scenario=None) -> HighLevelEnvConfig:
    """Apply the fog, noise, dynamics, current and scenario constructor options to a config."""
    import dataclasses

    if scenario is not None:
        get_scenario(scenario)  # an unknown name: an error listing the known ones
        config = dataclasses.replace(config, scenario=scenario)
    sim = config.sim
    if fog_density is not None:
        # no float(): CameraConfig refuses bools and text (fog_density=True is not fog 1.0)
        sim = dataclasses.replace(sim, camera=dataclasses.replace(sim.camera, fog_density=fog_density))
    if noise is not None:
        noise_config = NoiseConfig.preset(noise) if isinstance(noise, str) else noise
        if not isinstance(noise_config, NoiseConfig):
            raise ValueError(f"noise {noise!r} is not allowed: use a preset name or a NoiseConfig")
        sim = dataclasses.replace(sim, noise=noise_config)
    return dataclasses.replace(config, sim=with_water(sim, dynamics, current))
