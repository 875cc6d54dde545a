"""The paper's hierarchical-RL pipeline diagram (its Fig. 1), drawn with OpenCV.

Two MDPs share one environment: the HL policy (2 Hz) reads camera, stacked sonar and
proprioception and outputs a subgoal; the LL policy (10 Hz) reads proprioception and the
subgoal and outputs the 4-DOF thrust that the mixing sends to the 8 thrusters.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from paper_repro import paths
from paper_repro.report.images import save_png

_FONT = cv2.FONT_HERSHEY_SIMPLEX
_INK = (40, 40, 40)


def _box(image, top_left, size, title, lines, fill):
    x, y = top_left
    w, h = size
    cv2.rectangle(image, (x, y), (x + w, y + h), fill, -1)
    cv2.rectangle(image, (x, y), (x + w, y + h), _INK, 2)
    cv2.putText(image, title, (x + 10, y + 26), _FONT, 0.65, _INK, 2, cv2.LINE_AA)
    for i, line in enumerate(lines):
        cv2.putText(image, line, (x + 10, y + 52 + 22 * i), _FONT, 0.5, _INK, 1, cv2.LINE_AA)


def _arrow(image, start, end, text=None, text_offset=(8, -8)):
    cv2.arrowedLine(image, start, end, _INK, 2, cv2.LINE_AA, tipLength=0.04 if abs(end[0] - start[0]) > 150 else 0.12)
    if text:
        mid = ((start[0] + end[0]) // 2 + text_offset[0], (start[1] + end[1]) // 2 + text_offset[1])
        cv2.putText(image, text, mid, _FONT, 0.48, (120, 40, 40), 1, cv2.LINE_AA)


def figure_pipeline(path: Path | None = None) -> Path:
    """Write ``figures/pipeline.png``."""
    image = np.full((470, 1040, 3), 255, np.uint8)
    _box(image, (30, 150), (250, 170), "Environment", ["dm_control / MuJoCo world", "buoyant 8-thruster AUV",
                                                         "cube, cone, cylinder, fog", "camera, FLS, pose/DVL/IMU"],
         (235, 235, 250))
    _box(image, (400, 20), (300, 150), "High-level policy (2 Hz)", ["RLPD (SERL), JAX", "ResNet-10 encoders",
                                                                    "in: camera 84x84x3,", "sonar 100x100x3, state 21"],
         (225, 245, 225))
    _box(image, (400, 290), (300, 150), "Low-level policy (10 Hz)", ["SAC + HER (SB3)", "in: proprioception (15)",
                                                                     "+ desired/achieved goal (24)",
                                                                     "out: [Tx, Ty, Tz, Tpsi]"], (250, 235, 220))
    _box(image, (780, 290), (230, 150), "Thruster mixing", ["T1..T4 = Tz", "T5 = Tx - Tpsi + Ty", "T6 = Tx - Tpsi - Ty",
                                                            "T7 = Tx + Tpsi - Ty  ..."], (240, 240, 240))
    _arrow(image, (280, 190), (400, 90), "camera, sonar, state", (-80, -14))
    _arrow(image, (550, 170), (550, 290), "subgoal [dx,dy,dz,dpsi]", (10, 0))
    _arrow(image, (280, 290), (400, 350), "pose, nu, accel", (-70, 22))
    _arrow(image, (700, 365), (780, 365))
    cv2.line(image, (895, 440), (895, 458), _INK, 2)
    cv2.line(image, (895, 458), (155, 458), _INK, 2)
    cv2.arrowedLine(image, (155, 458), (155, 320), _INK, 2, cv2.LINE_AA, tipLength=0.1)
    cv2.putText(image, "8 thruster forces", (420, 452), _FONT, 0.48, (120, 40, 40), 1, cv2.LINE_AA)
    cv2.putText(image, "x5 LL steps per HL step", (720, 235), _FONT, 0.48, (120, 40, 40), 1, cv2.LINE_AA)
    return save_png(image, path or paths.figures_dir() / "pipeline.png")
