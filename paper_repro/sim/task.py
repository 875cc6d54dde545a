"""The composer task: a scenario's world, the vehicle, sensors with noise, collisions.

The task's action is the paper's 4-DOF command [Tx, Ty, Tz, Tpsi] in [-1, 1]^4, mixed to
the 8 thrusters every control step (10 Hz). Rewards and goals belong to the Gymnasium
adapters in ``paper_repro/envs``; this task only simulates and senses. Proprioceptive
observables are enabled and updated every control step; camera and sonar are read on
demand (``read_camera`` / ``read_sonar``) because the HL policy needs them only at 2 Hz.
"""

from __future__ import annotations

import numpy as np
from dm_control import composer
from dm_control.composer.observation import observable
from dm_env import specs

from paper_repro import geometry
from paper_repro.config import SimConfig
from paper_repro.scenario import Scenario, random_obstacle_rgba
from paper_repro.sim import noise as noise_lib
from paper_repro.sim.arena import OceanArena
from paper_repro.sim.auv import CAMERA_NAME, HoveringAUV
from paper_repro.sim.camera import FoggyCamera
from paper_repro.sim.props import ObstacleProp

PROPRIOCEPTIVE = ("pose", "body_velocity", "angular_velocity", "linear_acceleration")


class NavigationTask(composer.Task):
    """A vehicle in a scenario's world. Set ``start_pose`` before a reset to move the start."""

    def __init__(self, scenario: Scenario, config: SimConfig = SimConfig()):
        self.scenario = scenario
        self.config = config
        self._arena = OceanArena(water_rgb=config.camera.fog_rgb)
        self.props = [ObstacleProp(o) for o in scenario.obstacles]
        for prop in self.props:
            self._arena.attach(prop)
        self.auv = HoveringAUV(camera=config.camera, sonar=config.sonar, dynamics=config.dynamics,
                               current=config.current)
        self._arena.add_free_entity(self.auv)
        self.set_timesteps(control_timestep=config.control_timestep, physics_timestep=config.physics_timestep)
        self.start_pose = np.array([*scenario.start_position, 0.0, 0.0, scenario.start_yaw])
        self.start_velocity = np.zeros(6)  # body frame [u, v, w, p, q, r] at the start (LL training)
        self._camera: FoggyCamera | None = None
        self.fog_density = config.camera.fog_density
        self._configure_observables()
        self.collided = False
        self.collision_with: str | None = None

    def _configure_observables(self) -> None:
        n = self.config.noise
        obs = self.auv.observables
        obs.pose.corruptor = noise_lib.gaussian_corruptor([n.position] * 3 + [n.rotation] * 3)
        obs.body_velocity.corruptor = noise_lib.gaussian_corruptor(n.velocity)
        obs.angular_velocity.corruptor = noise_lib.gaussian_corruptor(n.angular_velocity)
        obs.linear_acceleration.corruptor = noise_lib.gaussian_corruptor(n.linear_acceleration)
        # The sonar's noise acts inside its binning (range shift per return), not on the image:
        # read_sonar passes it to the sonar with the env's random state.
        self._sonar_noise = noise_lib.sonar_noise(n, self.config.sonar)
        substeps = int(round(self.config.control_timestep / self.config.physics_timestep))
        for name in PROPRIOCEPTIVE:
            # Read once per control step (at its end), not after every physics substep.
            getattr(obs, name).configure(enabled=True, update_interval=substeps)
        obs.sonar.enabled = False
        self._camera_observable = observable.Generic(self._render_camera)
        self._camera_observable.enabled = False

    @property
    def root_entity(self):
        return self._arena

    @property
    def arena(self):
        return self._arena

    def action_spec(self, physics):
        return specs.BoundedArray((4,), np.float64, -1.0, 1.0, name="Tx,Ty,Tz,Tpsi")

    # ---------------------------------------------------------------- episode hooks

    def after_compile(self, physics, random_state) -> None:
        super().after_compile(physics, random_state)
        self._obstacle_geoms = {int(physics.bind(p.geom).element_id): p.obstacle.name for p in self.props}
        self._floor_geom = int(physics.bind(self._arena.floor).element_id)
        if self._camera is not None:
            self._camera.close()
            self._camera = None

    def initialize_episode(self, physics, random_state) -> None:
        pose = self.start_pose
        self.auv.set_pose(physics, position=pose[:3], quaternion=geometry.euler_to_quat(*pose[3:]))
        linear = geometry.quat_to_mat(geometry.euler_to_quat(*pose[3:])) @ self.start_velocity[:3]
        # MuJoCo's free joint: linear velocity in the world frame, angular in the body frame.
        self.auv.set_velocity(physics, velocity=linear, angular_velocity=self.start_velocity[3:])
        physics.data.ptr.ctrl[:] = 0.0
        if self.scenario.random_colours:  # a new look for the same geometry, in the props' order
            for geom in self._obstacle_geoms:
                physics.model.geom_rgba[geom] = random_obstacle_rgba(random_state)
        self.auv.before_substep(physics, random_state)  # so sensors read at reset see buoyancy
        physics.forward()
        self.collided = False
        self.collision_with = None

    def before_step(self, physics, action, random_state) -> None:
        self.auv.set_thrust(physics, action)

    def after_substep(self, physics, random_state) -> None:
        if not self.collided:
            hit = self._collision(physics)
            if hit is not None:
                self.collided, self.collision_with = True, hit

    def contact(self, physics) -> str | None:
        """What the hull touches now (``"seafloor"``, an obstacle's name), or None: after a reset, the
        start pose's contacts (``physics.forward`` has run)."""
        return self._collision(physics)

    def _collision(self, physics) -> str | None:
        data = physics.data.ptr
        if data.ncon == 0:
            return None
        g1, g2 = data.contact.geom1[: data.ncon], data.contact.geom2[: data.ncon]
        hull = self.auv.collision_geom_ids
        for a, b in zip(g1, g2):
            other = b if a in hull else a if b in hull else None
            if other is None:
                continue
            if other == self._floor_geom:
                return "seafloor"
            return self._obstacle_geoms.get(int(other), "unknown")
        return None

    def get_reward(self, physics) -> float:
        return 0.0

    # ---------------------------------------------------------------- on-demand sensors

    def _render_camera(self, physics) -> np.ndarray:
        if self._camera is None:
            self._camera = FoggyCamera(physics.model.ptr, CAMERA_NAME_IN_MODEL, self.config.camera)
        return self._camera.render(physics.data.ptr, fog_density=self.fog_density)

    def read_camera(self, physics, random_state=None) -> np.ndarray:
        """The forward camera with fog at ``self.fog_density``: uint8 (H, W, 3)."""
        return self._camera_observable(physics, random_state)

    def read_sonar(self, physics, random_state) -> np.ndarray:
        """One sonar frame with the configured noise: float32 (range bins, azimuth bins)."""
        return self.auv.sonar_frame(physics, noise=self._sonar_noise, random_state=random_state)

    def close_camera(self) -> None:
        """Free the camera's renderer (its GL context), e.g. before the world is replaced."""
        if self._camera is not None:
            self._camera.close()
            self._camera = None

    def clear_image(self, physics) -> tuple[np.ndarray, np.ndarray]:
        """Fog-free RGB and per-pixel distance, for figures and tests."""
        self._render_camera(physics)  # make sure the renderer exists
        return self._camera.render_rgb_distance(physics.data.ptr)


# The camera's name once attached: composer prefixes element names with the entity's model.
CAMERA_NAME_IN_MODEL = f"auv/{CAMERA_NAME}"


def make_environment(scenario: Scenario, config: SimConfig = SimConfig(), seed: int | None = None):
    """A composer Environment for a scenario, with a fixed random state for its noise."""
    task = NavigationTask(scenario, config)
    # The MJCF never changes between episodes: compile once (composer recompiles every reset by
    # default, which costs tens of ms and a new GL context for the camera each episode).
    env = composer.Environment(task, random_state=np.random.RandomState(seed), strip_singleton_obs_buffer_dim=True,
                               raise_exception_on_physics_error=True, recompile_mjcf_every_episode=False)
    # composer compiles once more on the first reset; do it now, so that every later seeded
    # reset draws the same random numbers (the sensor noise) as any other.
    env.reset()
    return env
