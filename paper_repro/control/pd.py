"""A PD pose controller: the analogue of HoloOcean's PID control scheme.

It reads the LL observation (pose and velocity relative to an anchor, desired goal in the
same frame), forms position and heading errors in the body's heading frame and outputs
the 4-DOF command [Tx, Ty, Tz, Tpsi] that the paper's mixing sends to the thrusters. The
gains give a near critically damped response for the vehicle's mass plus added mass
(see ``sim/vehicle.py``) at the 10 Hz control rate.
"""

from __future__ import annotations

import numpy as np

from paper_repro.config import PDGains  # the gains live in config; re-exported here for callers
from paper_repro.geometry import wrap_angle


class PDController:
    """``act(ll_observation) -> [Tx, Ty, Tz, Tpsi]`` with fixed PD gains."""

    def __init__(self, gains: PDGains = PDGains()):
        self.gains = gains

    def act(self, observation: dict) -> np.ndarray:
        state = np.asarray(observation["observation"], dtype=np.float64)
        goal = np.asarray(observation["desired_goal"], dtype=np.float64)
        eta, nu = state[:6], state[6:12]
        error = goal[:3] - eta[:3]
        c, s = np.cos(eta[5]), np.sin(eta[5])
        ex, ey = c * error[0] + s * error[1], -s * error[0] + c * error[1]  # body heading frame
        g = self.gains
        command = np.array(
            [
                g.position * ex - g.velocity * nu[0],
                g.position * ey - g.velocity * nu[1],
                g.depth * error[2] - g.heave_velocity * nu[2],
                g.yaw * wrap_angle(goal[5] - eta[5]) - g.yaw_rate * nu[5],
            ]
        )
        return np.clip(command, -1.0, 1.0)
