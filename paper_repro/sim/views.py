"""Pictures of the world for figures and notebooks (not sensors): overhead and chase views."""

from __future__ import annotations

import mujoco
import numpy as np


def free_camera_view(physics, lookat, distance: float, azimuth: float, elevation: float,
                     width: int = 640, height: int = 480) -> np.ndarray:
    """Render the world from a free camera (degrees; elevation -90 looks straight down)."""
    model, data = physics.model.ptr, physics.data.ptr
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.lookat[:] = lookat
    camera.distance, camera.azimuth, camera.elevation = distance, azimuth, elevation
    with mujoco.Renderer(model, height, width) as renderer:
        renderer.update_scene(data, camera)
        return renderer.render().copy()


def overhead_view(physics, center=(10.0, 0.0, 0.0), distance: float = 34.0,
                  width: int = 640, height: int = 480) -> np.ndarray:
    """The scenario from above, world +x to the right and +y up (as the top-down figures)."""
    return free_camera_view(physics, center, distance, azimuth=90.0, elevation=-89.9, width=width, height=height)


def chase_view(physics, position, yaw: float, width: int = 640, height: int = 480) -> np.ndarray:
    """A view from behind and above the vehicle, looking the way it faces."""
    return free_camera_view(physics, np.asarray(position), distance=6.0, azimuth=float(np.degrees(yaw)),
                            elevation=-25.0, width=width, height=height)
