"""The large shapes on the seafloor, built from ``scenario.Obstacle`` records."""

from __future__ import annotations

import math

import numpy as np
from dm_control import composer, mjcf

from paper_repro.scenario import Obstacle

CONE_SEGMENTS = 48


def cone_vertices(radius: float, height: float, segments: int = CONE_SEGMENTS) -> np.ndarray:
    """Vertices of a cone standing on z = 0 with its apex up (MuJoCo takes the convex hull)."""
    angles = np.linspace(0.0, 2.0 * math.pi, segments, endpoint=False)
    base = np.stack([radius * np.cos(angles), radius * np.sin(angles), np.zeros(segments)], axis=1)
    return np.vstack([base, [[0.0, 0.0, height]]])


class ObstacleProp(composer.Entity):
    """A static cube, box, cone or lying capsule-cylinder; geometry comes from the scenario."""

    def _build(self, obstacle: Obstacle) -> None:
        self.obstacle = obstacle
        root = mjcf.RootElement(model=obstacle.name)
        self._mjcf_root = root
        x, y = obstacle.position
        common = dict(rgba=list(obstacle.rgba), contype=1, conaffinity=1, group=0)
        if obstacle.kind == "cube":
            half = obstacle.size[0] / 2.0
            geom = root.worldbody.add("geom", name="shape", type="box", size=[half] * 3, pos=[x, y, half],
                                      euler=[0, 0, obstacle.yaw], **common)
        elif obstacle.kind == "box":
            length, width, height = obstacle.size
            geom = root.worldbody.add("geom", name="shape", type="box", size=[length / 2, width / 2, height / 2],
                                      pos=[x, y, height / 2], euler=[0, 0, obstacle.yaw], **common)
        elif obstacle.kind == "cone":
            radius, height = obstacle.size
            mesh = root.asset.add("mesh", name="cone", vertex=cone_vertices(radius, height).ravel().tolist())
            geom = root.worldbody.add("geom", name="shape", type="mesh", mesh=mesh, pos=[x, y, 0],
                                      euler=[0, 0, obstacle.yaw], **common)
        elif obstacle.kind == "cylinder":
            radius, half_length = obstacle.size
            dx, dy = half_length * math.cos(obstacle.yaw), half_length * math.sin(obstacle.yaw)
            geom = root.worldbody.add("geom", name="shape", type="capsule", size=[radius],
                                      fromto=[x - dx, y - dy, radius, x + dx, y + dy, radius], **common)
        else:
            raise ValueError(f"unknown obstacle kind {obstacle.kind!r}; allowed: cube, box, cone, cylinder")
        self._geom = geom

    @property
    def mjcf_model(self):
        return self._mjcf_root

    @property
    def geom(self):
        return self._geom
