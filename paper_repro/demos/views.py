"""The demo tool's pictures, drawn with OpenCV: control pad, goal cue, sonar fan, whole view.

Shared by the live teleoperation widget (``teleop``) and the paper's demo-acquisition
figure (``figures``), so the figure shows exactly what an operator sees. All images are
uint8 BGR (OpenCV's order); :func:`png_bytes` encodes one for an ``ipywidgets.Image``.

Control pad convention (FLU, as the HL action): the pad is the vehicle's heading frame
seen from above, vehicle at the centre, nose up. A click ``(x, y)`` in pixels (origin top
left) maps linearly to ``dx = -1.9 v``, ``dy = -1.9 u`` with ``u = 2x/W - 1`` and
``v = 2y/H - 1``: up is forward (+dx), left is +dy, the centre is "stay", a corner is
(+-1.9, +-1.9).
"""

from __future__ import annotations

import math

import cv2
import numpy as np

MAX_SUBGOAL = 1.9
PAD_SIZE = 240
CUE_SIZE = 200
SONAR_SIZE = (200, 260)  # (height, width) of the fan picture
CAMERA_SCALE = 4  # 84 px camera shown at 336 px

BG = (40, 40, 40)
FG = (230, 230, 230)
ACCENT = (0, 200, 255)
GOAL = (60, 60, 230)
VEHICLE = (90, 220, 90)
FONT = cv2.FONT_HERSHEY_SIMPLEX


# ---------------------------------------------------------------------- control pad


def pad_to_action(x: float, y: float, width: int = PAD_SIZE, height: int = PAD_SIZE,
                  max_subgoal: float = MAX_SUBGOAL) -> tuple[float, float]:
    """Pixel ``(x, y)`` on the pad (origin top left, clipped to the pad) -> HL ``(dx, dy)`` in metres."""
    if not (width > 0 and height > 0):
        raise ValueError(f"pad size {width}x{height} must be positive")
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"click position ({x!r}, {y!r}) must be finite pixel coordinates")
    u = float(np.clip(2.0 * x / width - 1.0, -1.0, 1.0))
    v = float(np.clip(2.0 * y / height - 1.0, -1.0, 1.0))
    return -v * max_subgoal + 0.0, -u * max_subgoal + 0.0  # + 0.0 turns -0.0 into 0.0


def action_to_pad(dx: float, dy: float, width: int = PAD_SIZE, height: int = PAD_SIZE,
                  max_subgoal: float = MAX_SUBGOAL) -> tuple[float, float]:
    """Inverse of :func:`pad_to_action`: where on the pad the subgoal ``(dx, dy)`` lies."""
    u, v = -dy / max_subgoal, -dx / max_subgoal
    return (u + 1.0) * width / 2.0, (v + 1.0) * height / 2.0


def draw_pad(size: int = PAD_SIZE, last_action: np.ndarray | None = None, pending: tuple[float, float] = (0.0, 0.0),
             max_subgoal: float = MAX_SUBGOAL) -> np.ndarray:
    """The clickable pad: grid in 0.5 m steps, vehicle at the centre, the last subgoal marked,
    the pending depth / yaw change written underneath."""
    image = np.full((size, size, 3), BG, np.uint8)
    metres_per_px = 2.0 * max_subgoal / size
    for metres in np.arange(-1.5, 1.51, 0.5):
        p = int(round((metres + max_subgoal) / metres_per_px))
        color = (80, 80, 80) if abs(metres) > 1e-9 else (120, 120, 120)
        cv2.line(image, (p, 0), (p, size - 1), color, 1)
        cv2.line(image, (0, p), (size - 1, p), color, 1)
    c = size // 2
    _draw_vehicle(image, (c, c), 0.0, 9)
    if last_action is not None:
        px, py = action_to_pad(float(last_action[0]), float(last_action[1]), size, size, max_subgoal)
        cv2.line(image, (c, c), (int(px), int(py)), ACCENT, 1, cv2.LINE_AA)
        cv2.circle(image, (int(px), int(py)), 5, ACCENT, 2, cv2.LINE_AA)
    cv2.putText(image, "forward", (c - 28, 14), FONT, 0.4, FG, 1, cv2.LINE_AA)
    cv2.putText(image, "left", (4, c - 6), FONT, 0.4, FG, 1, cv2.LINE_AA)
    dz, dpsi = pending
    cv2.putText(image, f"next: dz {round(dz, 1) + 0.0:+.1f} m  dyaw {round(math.degrees(dpsi)) + 0:+d} deg", (4, size - 8), FONT, 0.38,
                ACCENT if (dz or dpsi) else FG, 1, cv2.LINE_AA)
    return image


# ---------------------------------------------------------------------- goal cue


def draw_goal_cue(goal_in_body: np.ndarray, size: int = CUE_SIZE, range_m: float = 20.0) -> np.ndarray:
    """Vehicle-centred top-down cue: a line from the vehicle (nose up) toward the goal.

    ``goal_in_body`` is the goal's [x, y, z, ...] in the heading frame (the HL state's
    relative goal). The line's length grows with distance up to ``range_m`` (then clamped,
    the text gives the real distance); the depth difference is written too.
    """
    image = np.full((size, size, 3), BG, np.uint8)
    c = size // 2
    radius = size // 2 - 14
    cv2.circle(image, (c, c), radius, (80, 80, 80), 1, cv2.LINE_AA)
    cv2.circle(image, (c, c), radius // 2, (70, 70, 70), 1, cv2.LINE_AA)
    gx, gy, gz = (float(v) for v in np.asarray(goal_in_body, dtype=np.float64)[:3])
    distance = math.hypot(gx, gy)
    length = radius * min(distance, range_m) / range_m
    angle = math.atan2(gy, gx)  # 0 = ahead (up), + = left
    end = (int(round(c - length * math.sin(angle))), int(round(c - length * math.cos(angle))))
    cv2.line(image, (c, c), end, GOAL, 2, cv2.LINE_AA)
    cv2.circle(image, end, 5, GOAL, -1, cv2.LINE_AA)
    _draw_vehicle(image, (c, c), 0.0, 8)
    cv2.putText(image, "goal", (6, 14), FONT, 0.42, FG, 1, cv2.LINE_AA)
    cv2.putText(image, f"{distance:.1f} m  {math.degrees(angle):+.0f} deg", (6, size - 22), FONT, 0.4, FG, 1,
                cv2.LINE_AA)
    cv2.putText(image, f"depth {round(gz, 1) + 0.0:+.1f} m", (6, size - 7), FONT, 0.4, FG, 1, cv2.LINE_AA)
    return image


# ---------------------------------------------------------------------- sensors


def sonar_fan(sonar: np.ndarray, size: tuple[int, int] = SONAR_SIZE, azimuth_deg: float = 120.0) -> np.ndarray:
    """The newest sonar frame as a fan (apex at the bottom centre), as FLS displays show it.

    ``sonar`` is (range bins, azimuth bins) or the HL stack (R, A, S) whose last frame is newest;
    range bin 0 is nearest, azimuth bin 0 is the leftmost beam.
    """
    frame = np.asarray(sonar, dtype=np.float32)
    if frame.ndim == 3:
        frame = frame[..., -1]
    n_range, n_azimuth = frame.shape
    height, width = size
    rows, cols = np.mgrid[0:height, 0:width].astype(np.float32)
    apex_x, apex_y = width / 2.0, height - 4.0
    dx, dy = cols - apex_x, apex_y - rows
    r = np.sqrt(dx * dx + dy * dy) / (height - 8.0) * n_range
    half = math.radians(azimuth_deg) / 2.0
    theta = np.arctan2(dx, dy)  # 0 ahead, + to the right
    a = (theta + half) / (2.0 * half) * n_azimuth  # left beam first
    inside = (r >= 0) & (r < n_range) & (np.abs(theta) <= half)
    map_x = np.where(inside, a, -1).astype(np.float32)
    map_y = np.where(inside, r, -1).astype(np.float32)
    gray = (np.clip(frame, 0.0, 1.0) * 255).astype(np.uint8)
    fan = cv2.remap(gray, map_x, map_y, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    image = cv2.applyColorMap(fan, cv2.COLORMAP_INFERNO)
    image[~inside] = BG
    cv2.putText(image, "sonar", (6, 14), FONT, 0.42, FG, 1, cv2.LINE_AA)
    return image


def camera_view(camera_rgb: np.ndarray, scale: int = CAMERA_SCALE) -> np.ndarray:
    """The RGB camera frame, enlarged for display (BGR out)."""
    bgr = cv2.cvtColor(np.asarray(camera_rgb, dtype=np.uint8), cv2.COLOR_RGB2BGR)
    return cv2.resize(bgr, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)


def tool_view(camera_rgb: np.ndarray, sonar: np.ndarray, goal_in_body: np.ndarray,
              last_action: np.ndarray | None = None, pending: tuple[float, float] = (0.0, 0.0),
              title: str = "") -> np.ndarray:
    """The whole demo tool as one picture: control pad (left), camera (centre), sonar (top
    right), goal cue (bottom right), like the paper's demo-acquisition figure."""
    camera = camera_view(camera_rgb)
    pad = draw_pad(PAD_SIZE, last_action, pending)
    fan = sonar_fan(sonar)
    cue = draw_goal_cue(goal_in_body, CUE_SIZE)
    gap = 10
    right_width = max(fan.shape[1], cue.shape[1])
    height = max(camera.shape[0], fan.shape[0] + gap + cue.shape[0], pad.shape[0]) + 2 * gap + 22
    width = pad.shape[1] + camera.shape[1] + right_width + 4 * gap
    canvas = np.full((height, width, 3), (25, 25, 25), np.uint8)
    top = 22 + gap
    _paste(canvas, pad, top + (camera.shape[0] - pad.shape[0]) // 2, gap)
    _paste(canvas, camera, top, 2 * gap + pad.shape[1])
    x_right = 3 * gap + pad.shape[1] + camera.shape[1]
    _paste(canvas, fan, top, x_right)
    _paste(canvas, cue, top + fan.shape[0] + gap, x_right)
    cv2.putText(canvas, title or "demonstration tool: click the pad to move, keys / buttons for depth and yaw",
                (gap, 20), FONT, 0.5, FG, 1, cv2.LINE_AA)
    cv2.putText(canvas, "control pad", (gap, top + (camera.shape[0] - pad.shape[0]) // 2 - 4), FONT, 0.4, FG, 1,
                cv2.LINE_AA)
    return canvas


def png_bytes(image_bgr: np.ndarray) -> bytes:
    """PNG-encode a BGR image (for ``ipywidgets.Image(format="png")``)."""
    ok, buffer = cv2.imencode(".png", np.asarray(image_bgr, dtype=np.uint8))
    if not ok:
        raise ValueError(f"OpenCV could not encode an image of shape {np.shape(image_bgr)} as PNG")
    return buffer.tobytes()


def _draw_vehicle(image: np.ndarray, center: tuple[int, int], yaw: float, size: int) -> None:
    """A small triangle, nose up when ``yaw`` is 0 (picture coordinates)."""
    cx, cy = center
    pts = np.array([[0, -size], [-0.6 * size, 0.7 * size], [0.6 * size, 0.7 * size]])
    c, s = math.cos(yaw), math.sin(yaw)
    pts = pts @ np.array([[c, -s], [s, c]]).T + [cx, cy]
    cv2.fillPoly(image, [np.round(pts).astype(np.int32)], VEHICLE, cv2.LINE_AA)


def _paste(canvas: np.ndarray, image: np.ndarray, top: int, left: int) -> None:
    h, w = image.shape[:2]
    canvas[top:top + h, left:left + w] = image
