"""Offscreen camera rendering with fog.

Uses ``mujoco.Renderer`` on the compiled model (EGL or OSMesa, see ``rendering.py``); the
world's MJCF turns shadows and multisampling off, which makes an 84x84 frame on a CPU
(Mesa llvmpipe) about 15x faster. One RGB and one depth pass per frame; the depth pass
feeds the fog.
"""

from __future__ import annotations

import mujoco
import numpy as np

from paper_repro.config import CameraConfig
from paper_repro.sim import fog


class FoggyCamera:
    """Renders a named MuJoCo camera as uint8 RGB with per-channel Beer-Lambert fog and backscatter."""

    def __init__(self, model: mujoco.MjModel, camera: str | int, config: CameraConfig):
        self.config = config
        self.camera = camera
        self._renderer = mujoco.Renderer(model, config.height, config.width)
        self._ray_factor = fog.ray_length_factor(config.height, config.width, config.fovy_deg)
        self._far = model.vis.map.zfar * model.stat.extent

    def render_rgb_distance(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Clear RGB image and per-pixel distance along each ray (inf where nothing is hit)."""
        self._renderer.update_scene(data, self.camera)
        rgb = self._renderer.render().copy()
        self._renderer.enable_depth_rendering()
        depth = self._renderer.render().astype(np.float64)
        self._renderer.disable_depth_rendering()
        distance = depth * self._ray_factor
        distance[depth >= 0.999 * self._far] = np.inf
        return rgb, distance

    def render(self, data: mujoco.MjData, fog_density: float | None = None) -> np.ndarray:
        """The camera image with fog (``fog_density`` overrides the configured one)."""
        density = self.config.fog_density if fog_density is None else fog_density
        rgb, distance = self.render_rgb_distance(data)
        return fog.apply_camera_fog(rgb, distance, density, self.config)

    def close(self) -> None:
        self._renderer.close()
