"""The hovering AUV as a dm_control composer Entity.

``_build`` makes the MJCF: one rigid body whose frame origin is the centre of mass, a box
hull for collisions, visual thruster pods, 8 thruster actuators (a motor on a site whose
z axis is the thrust direction, so MuJoCo applies each force at its thruster and the
moments follow), a forward camera, a sonar site and an IMU site. ``before_substep``
applies buoyancy and damping (``hydrodynamics.py``); ``after_compile`` puts the added mass
into the mass matrix. Sensors are composer observables in :class:`AUVObservables`;
noise is their corruptor.
"""

from __future__ import annotations

import numpy as np
from dm_control import composer, mjcf
from dm_control.composer.observation import observable

from paper_repro import geometry
from paper_repro.config import CameraConfig, SonarConfig
from paper_repro.sim import hydrodynamics, vehicle
from paper_repro.sim.mixing import mix
from paper_repro.sim.sonar import ImagingSonar

CAMERA_NAME = "front_camera"
SONAR_SITE = "sonar"
IMU_SITE = "imu"
_HULL_RGBA = (0.95, 0.95, 0.9, 1.0)
_POD_RGBA = (0.15, 0.15, 0.15, 1.0)


class HoveringAUV(composer.Entity):
    """HoloOcean's HoveringAUV: 31.02 kg, 8 thrusters, neutrally buoyant, bottom-heavy."""

    def _build(self, name: str = "auv", camera: CameraConfig = CameraConfig(),
               sonar: SonarConfig = SonarConfig(), dynamics: str = "fossen",
               current: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        self.dynamics = vehicle.dynamics(dynamics).name  # the damping / added-mass model (vehicle.DYNAMICS)
        self.current = tuple(float(c) for c in current)  # world-frame water velocity (hydrodynamics.py)
        self.camera_config = camera
        self.sonar = ImagingSonar(sonar)
        root = mjcf.RootElement(model=name)
        self._mjcf_root = root
        body = root.worldbody.add("body", name="hull")
        self._body = body
        body.add("inertial", pos=[0, 0, 0], mass=vehicle.MASS, diaginertia=vehicle.INERTIA.tolist())
        self._hull = body.add(
            "geom", name="hull", type="box", size=(vehicle.HULL_SIZE / 2).tolist(), rgba=_HULL_RGBA,
            mass=0, contype=1, conaffinity=1, group=1,
        )
        # A dark stripe on the port side and a red nose, so the frame reads in pictures.
        body.add("geom", name="nose", type="box", size=[0.02, 0.1, 0.05], pos=[vehicle.HULL_SIZE[0] / 2, 0, 0.05],
                 rgba=(0.8, 0.1, 0.1, 1), mass=0, contype=0, conaffinity=0, group=1)
        self._actuators = []
        for index, (thruster, position, direction) in enumerate(
            zip(vehicle.THRUSTER_NAMES, vehicle.THRUSTER_POSITIONS, vehicle.THRUSTER_DIRECTIONS)
        ):
            site = body.add("site", name=thruster, pos=position.tolist(), zaxis=direction.tolist(),
                            size=[0.03], rgba=(1, 0.5, 0, 1), group=3)
            body.add("geom", name=f"{thruster}_pod", type="cylinder", size=[0.045, 0.04], pos=position.tolist(),
                     zaxis=direction.tolist(), rgba=_POD_RGBA, mass=0, contype=0, conaffinity=0, group=1)
            self._actuators.append(
                root.actuator.add("motor", name=thruster, site=site, gear=[0, 0, vehicle.MAX_THRUST, 0, 0, 0],
                                  ctrllimited=True, ctrlrange=[-1, 1])
            )
        front = vehicle.HULL_SIZE[0] / 2 + 0.03
        self._camera = body.add("camera", name=CAMERA_NAME, pos=[front, 0, 0.05], xyaxes=[0, -1, 0, 0, 0, 1],
                                fovy=camera.fovy_deg)
        self._sonar_site = body.add("site", name=SONAR_SITE, pos=[front, 0, -0.08], size=[0.02], group=3)
        self._imu_site = body.add("site", name=IMU_SITE, pos=[0, 0, 0], size=[0.02], group=3)
        self._accelerometer = root.sensor.add("accelerometer", name="accelerometer", site=self._imu_site)
        self._dof = None
        self._body_id = None

    def _build_observables(self) -> "AUVObservables":
        return AUVObservables(self)

    @property
    def mjcf_model(self):
        return self._mjcf_root

    @property
    def actuators(self):
        return tuple(self._actuators)

    @property
    def camera_element(self):
        return self._camera

    # ---------------------------------------------------------------- physics hooks

    def after_compile(self, physics, random_state) -> None:
        joint = mjcf.get_frame_freejoint(self._mjcf_root)
        if joint is None:
            raise RuntimeError("HoveringAUV must be attached with arena.add_free_entity(auv)")
        self._dof = int(physics.bind(joint).dofadr)
        self._qpos = int(physics.bind(joint).qposadr)
        self._body_id = int(physics.bind(self._body).element_id)
        self._actuator_ids = np.array([physics.bind(a).element_id for a in self._actuators])
        self._accel_adr = int(physics.bind(self._accelerometer).adr)
        self.collision_geom_ids = np.array([physics.bind(self._hull).element_id])
        physics.model.dof_armature[self._dof:self._dof + 6] = hydrodynamics.added_mass_armature(self.dynamics)
        self._sonar_site_id = int(physics.bind(self._sonar_site).element_id)
        self._reflectivity = None

    def before_substep(self, physics, random_state) -> None:
        """Buoyancy at the centre of buoyancy plus Fossen damping, every physics substep."""
        data = physics.data.ptr
        v = self._dof
        # dm_control keeps kinematics (xmat) consistent with qpos before and after each step.
        rotation = data.xmat[self._body_id].reshape(3, 3)
        data.qfrc_applied[v:v + 6] = hydrodynamics.generalized_force(
            rotation, data.qvel[v:v + 3], data.qvel[v + 3:v + 6], self.dynamics, self.current)

    def set_thrust(self, physics, command: np.ndarray) -> None:
        """Apply a 4-DOF command [Tx, Ty, Tz, Tpsi] through the paper's mixing."""
        paper_order = mix(command)
        ctrl = np.empty(8)
        ctrl[list(vehicle.PAPER_TO_PHYSICAL)] = paper_order
        physics.data.ptr.ctrl[self._actuator_ids] = ctrl

    # ---------------------------------------------------------------- state readers

    def rotation(self, physics) -> np.ndarray:
        """Body-to-world rotation (dm_control keeps xmat up to date with qpos after each step)."""
        return physics.data.ptr.xmat[self._body_id].reshape(3, 3)

    def world_pose(self, physics) -> np.ndarray:
        """[x, y, z, roll, pitch, yaw] of the centre of mass in the world."""
        data = physics.data.ptr
        position = data.qpos[self._qpos:self._qpos + 3]
        return np.concatenate([position, geometry.mat_to_euler(self.rotation(physics))])

    def body_velocity(self, physics) -> np.ndarray:
        """nu = [u, v, w, p, q, r] in the body frame."""
        data = physics.data.ptr
        v = self._dof
        linear = self.rotation(physics).T @ data.qvel[v:v + 3]
        return np.concatenate([linear, data.qvel[v + 3:v + 6]])

    def linear_acceleration(self, physics) -> np.ndarray:
        """Body-frame linear acceleration (gravity removed from the accelerometer's specific force)."""
        data = physics.data.ptr
        specific_force = data.sensordata[self._accel_adr:self._accel_adr + 3]
        gravity_body = self.rotation(physics).T @ physics.model.ptr.opt.gravity
        return specific_force + gravity_body

    def sonar_frame(self, physics, noise=None, random_state=None) -> np.ndarray:
        """One sonar image from the sonar site, noise-free unless a ``sim/noise`` sonar noise is given."""
        data = physics.data.ptr
        if self._reflectivity is None:
            self._reflectivity = sonar_reflectivity(physics, self.sonar.config)
        rotation = data.site_xmat[self._sonar_site_id].reshape(3, 3)
        return self.sonar.render(physics.model.ptr, data, data.site_xpos[self._sonar_site_id], rotation,
                                 self._body_id, self._reflectivity, noise=noise, random_state=random_state)


def sonar_reflectivity(physics, config: SonarConfig) -> np.ndarray:
    """Per-geom acoustic reflectivity: the seafloor (planes) and everything else."""
    model = physics.model.ptr
    import mujoco

    is_plane = model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE
    return np.where(is_plane, config.seafloor_reflectivity, config.obstacle_reflectivity)


class AUVObservables(composer.Observables):
    """Proprioceptive sensors (enabled) and exteroceptive ones (camera, sonar: read on demand)."""

    @composer.observable
    def pose(self):
        """Pose sensor: world [x, y, z, roll, pitch, yaw]."""
        return observable.Generic(self._entity.world_pose)

    @composer.observable
    def body_velocity(self):
        """DVL: body-frame linear velocity [u, v, w]."""
        return observable.Generic(lambda physics: self._entity.body_velocity(physics)[:3])

    @composer.observable
    def angular_velocity(self):
        """IMU gyro: body-frame angular velocity [p, q, r]."""
        return observable.Generic(lambda physics: self._entity.body_velocity(physics)[3:])

    @composer.observable
    def linear_acceleration(self):
        """IMU accelerometer with gravity removed: body-frame [du, dv, dw]."""
        return observable.Generic(self._entity.linear_acceleration)

    @composer.observable
    def sonar(self):
        """One noise-free imaging-sonar frame (range x azimuth); the task reads it with noise."""
        return observable.Generic(self._entity.sonar_frame)
