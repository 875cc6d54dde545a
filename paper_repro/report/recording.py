"""Rerun recordings (``.rrd``) of episodes: the 3D world, the vehicle's path, camera and sonar.

Open one with ``rerun build/recordings/<name>.rrd`` (the viewer ships with rerun-sdk).
Each recording is its own ``RecordingStream`` saved to a file, so recording never touches
a global stream or spawns a viewer.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr

from paper_repro import paths
from paper_repro.scenario import Scenario


def _bounding_size(obstacle) -> tuple[float, float]:
    """Footprint extent (x, y) of an obstacle's bounding box before its ``yaw`` turns it."""
    if obstacle.kind == "cube":
        return obstacle.size[0], obstacle.size[0]
    if obstacle.kind == "box":
        return obstacle.size[0], obstacle.size[1]
    if obstacle.kind == "cone":
        return 2 * obstacle.size[0], 2 * obstacle.size[0]
    radius, half_length = obstacle.size
    return 2 * (half_length + radius), 2 * radius


class EpisodeRecording:
    """Log one episode step by step; ``close()`` flushes the ``.rrd`` file."""

    def __init__(self, name: str, scenario: Scenario | None = None, path: Path | None = None):
        self.path = Path(path or paths.recordings_dir() / f"{name}.rrd")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._stream = rr.RecordingStream("paper_repro", recording_id=name)
        self._stream.save(str(self.path))
        self._positions: list[np.ndarray] = []
        self._stream.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        if scenario is not None:
            self._log_scenario(scenario)

    def _log_scenario(self, scenario: Scenario) -> None:
        for obstacle in scenario.obstacles:
            x, y = obstacle.position
            height = obstacle.height
            size = _bounding_size(obstacle)
            colour = [int(255 * c) for c in obstacle.rgba[:3]]
            self._stream.log(f"world/obstacles/{obstacle.name}",
                             rr.Boxes3D(centers=[[x, y, height / 2]], sizes=[[size[0], size[1], height]],
                                        rotation_axis_angles=[rr.RotationAxisAngle(axis=[0, 0, 1],
                                                                                   radians=obstacle.yaw)],
                                        colors=[colour], labels=[obstacle.kind]), static=True)
        for area in scenario.goal_areas:
            colour = [220, 40, 40] if area.seen else [200, 60, 200]
            self._stream.log(f"world/goal_areas/{area.name}",
                             rr.Boxes3D(centers=[area.center], half_sizes=[area.half_extents], colors=[colour]),
                             static=True)
        self._stream.log("world/start", rr.Points3D([scenario.start_position], colors=[[40, 180, 40]], radii=0.3),
                         static=True)

    def log_step(self, time_s: float, pose: np.ndarray, camera: np.ndarray | None = None,
                 sonar: np.ndarray | None = None, goal: np.ndarray | None = None, scalars: dict | None = None) -> None:
        """One step: the vehicle pose [x,y,z,roll,pitch,yaw], optional images, goal and scalars."""
        stream = self._stream
        stream.set_time("sim_time", duration=float(time_s))
        pose = np.asarray(pose, dtype=float)
        self._positions.append(pose[:3])
        half_yaw = pose[5] / 2.0
        stream.log("world/vehicle", rr.Transform3D(translation=pose[:3],
                                                   quaternion=rr.Quaternion(xyzw=[0, 0, np.sin(half_yaw), np.cos(half_yaw)])))
        stream.log("world/vehicle/hull", rr.Boxes3D(half_sizes=[[0.35, 0.25, 0.15]], colors=[[240, 240, 230]]))
        stream.log("world/path", rr.LineStrips3D([np.array(self._positions)], colors=[[30, 110, 200]]))
        if goal is not None:
            stream.log("world/goal", rr.Points3D([np.asarray(goal)[:3]], colors=[[220, 40, 40]], radii=0.25))
        if camera is not None:
            stream.log("sensors/camera", rr.Image(np.asarray(camera)))
        if sonar is not None:
            frame = np.asarray(sonar)
            frame = frame[..., -1] if frame.ndim == 3 else frame
            stream.log("sensors/sonar", rr.Image((np.clip(frame[::-1], 0, 1) * 255).astype(np.uint8)))
        for key, value in (scalars or {}).items():
            stream.log(f"scalars/{key}", rr.Scalars(float(value)))

    def close(self) -> Path:
        self._stream.flush()
        self._stream.disconnect()
        return self.path
