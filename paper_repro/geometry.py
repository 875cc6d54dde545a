"""Frames and angles shared by the simulator, controllers, planners and agents.

Conventions: right-handed Forward-Left-Up frames; Euler angles are roll, pitch, yaw
(ZYX intrinsic, as Fossen's eta); a "pose" is [x, y, z, roll, pitch, yaw].
"""

from __future__ import annotations

import mujoco
import numpy as np


def wrap_angle(angle: np.ndarray | float) -> np.ndarray | float:
    """Wrap angles to [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def quat_to_mat(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix (body-to-world) from a MuJoCo quaternion [w, x, y, z]."""
    out = np.empty(9)
    mujoco.mju_quat2Mat(out, np.asarray(quat, dtype=np.float64))
    return out.reshape(3, 3)


def mat_to_euler(rotation: np.ndarray) -> np.ndarray:
    """[roll, pitch, yaw] (ZYX) of a body-to-world rotation matrix."""
    r = np.asarray(rotation)
    roll = np.arctan2(r[2, 1], r[2, 2])
    pitch = -np.arcsin(np.clip(r[2, 0], -1.0, 1.0))
    yaw = np.arctan2(r[1, 0], r[0, 0])
    return np.array([roll, pitch, yaw])


def euler_to_quat(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """MuJoCo quaternion [w, x, y, z] of ZYX Euler angles."""
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    return np.array(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    )


def yaw_rotation(yaw: float) -> np.ndarray:
    """2D rotation matrix of a heading angle."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s], [s, c]])


def relative_pose(pose: np.ndarray, anchor: np.ndarray) -> np.ndarray:
    """``pose`` expressed in the heading frame of ``anchor`` (both [x,y,z,roll,pitch,yaw]).

    Position: translated to the anchor and rotated by minus the anchor's yaw (the z axis
    stays vertical); roll and pitch unchanged; yaw relative and wrapped. Works on batches
    (..., 6).
    """
    pose = np.asarray(pose, dtype=np.float64)
    anchor = np.asarray(anchor, dtype=np.float64)
    delta = pose[..., :3] - anchor[..., :3]
    c, s = np.cos(anchor[..., 5]), np.sin(anchor[..., 5])
    x = c * delta[..., 0] + s * delta[..., 1]
    y = -s * delta[..., 0] + c * delta[..., 1]
    return np.stack(
        [x, y, delta[..., 2], pose[..., 3], pose[..., 4], wrap_angle(pose[..., 5] - anchor[..., 5])], axis=-1
    )


def compose_pose(anchor: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """Inverse of :func:`relative_pose` for a heading-frame offset [dx, dy, dz, dyaw].

    Returns the world pose [x, y, z, 0, 0, yaw] reached by moving ``offset`` from ``anchor``.
    """
    anchor = np.asarray(anchor, dtype=np.float64)
    dx, dy, dz, dyaw = np.asarray(offset, dtype=np.float64)
    c, s = np.cos(anchor[5]), np.sin(anchor[5])
    return np.array(
        [anchor[0] + c * dx - s * dy, anchor[1] + s * dx + c * dy, anchor[2] + dz, 0.0, 0.0,
         float(wrap_angle(anchor[5] + dyaw))]
    )
