"""Hydrodynamic forces on the vehicle, applied every physics substep.

Restoring forces: MuJoCo's gravity pulls the vehicle's weight at the centre of mass; we
add buoyancy (rho g V, up in the world) at the centre of buoyancy, which gives the
righting moment of a bottom-heavy vehicle. Damping: Fossen's diagonal linear + quadratic
model in the body frame, -(D_l + D_q |nu|) nu. Added mass is not a force here: it is put
into MuJoCo's mass matrix as joint armature (``apply_added_mass``), which keeps the
integration implicit in it and stable even though the added mass exceeds the vehicle's
own in heave.

Currents: a uniform, steady water current c (world frame) enters through the relative
velocity v - c in the damping, so the water drags the vehicle along. Added mass acts on
the relative acceleration, which for a steady current in the world frame is the vehicle's
own: the armature is exact for it (we neglect the Coriolis-like terms of a rotating body in
a current, as we neglect Coriolis terms throughout).
"""

from __future__ import annotations

import numpy as np

from paper_repro.sim import vehicle


def damping_wrench(body_velocity: np.ndarray) -> np.ndarray:
    """Body-frame damping wrench [force; torque] for body velocity nu = [u, v, w, p, q, r]."""
    return -(vehicle.LINEAR_DAMPING + vehicle.QUADRATIC_DAMPING * np.abs(body_velocity)) * body_velocity


def buoyancy_force_world() -> np.ndarray:
    """Buoyancy, world frame (N): the weight of the displaced water, upward."""
    return np.array([0.0, 0.0, vehicle.WATER_DENSITY * vehicle.GRAVITY * vehicle.DISPLACED_VOLUME])


_BUOYANCY = float(buoyancy_force_world()[2])
_RIGHTING_ARM = float(vehicle.CENTER_OF_BUOYANCY[2]) * _BUOYANCY  # h * B (N m)
_COEFFICIENTS = {d.name: ([float(c) for c in d.linear_damping], [float(c) for c in d.quadratic_damping])
                 for d in vehicle.DYNAMICS.values()}


def generalized_force(rotation: np.ndarray, linear_velocity_world: np.ndarray,
                      angular_velocity_body: np.ndarray, dynamics: str = "fossen",
                      current: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> list[float]:
    """Hydrodynamic generalized force for a free joint (MuJoCo's qfrc layout).

    A free joint's first three DOFs are world-frame translations, the last three
    body-frame rotations, so the result is [world force (3); body torque (3)].
    ``rotation`` is the body-to-world rotation matrix (3, 3); ``dynamics`` names the damping
    model (``vehicle.DYNAMICS``); ``current`` is the water's velocity in the world frame (m/s).
    This runs every physics substep, the simulator's hot loop,
    so it is plain float arithmetic: for 3-vectors it is several times faster than numpy calls.
    """
    lin, quad = _COEFFICIENTS[dynamics]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation.ravel().tolist()
    vx, vy, vz = linear_velocity_world.tolist()
    vx, vy, vz = vx - current[0], vy - current[1], vz - current[2]  # relative to the water
    p, q, rr = angular_velocity_body.tolist()
    # Body-frame linear velocity relative to the water: R^T (v - c).
    u = r00 * vx + r10 * vy + r20 * vz
    v = r01 * vx + r11 * vy + r21 * vz
    w = r02 * vx + r12 * vy + r22 * vz
    fu = -(lin[0] + quad[0] * abs(u)) * u
    fv = -(lin[1] + quad[1] * abs(v)) * v
    fw = -(lin[2] + quad[2] * abs(w)) * w
    return [
        r00 * fu + r01 * fv + r02 * fw,
        r10 * fu + r11 * fv + r12 * fw,
        r20 * fu + r21 * fv + r22 * fw + _BUOYANCY,
        # Righting moment r_B x (R^T [0, 0, B]) with r_B = [0, 0, h]: (-h B r21, h B r20, 0).
        -(lin[3] + quad[3] * abs(p)) * p - _RIGHTING_ARM * r21,
        -(lin[4] + quad[4] * abs(q)) * q + _RIGHTING_ARM * r20,
        -(lin[5] + quad[5] * abs(rr)) * rr,
    ]


def added_mass_armature(dynamics: str = "fossen") -> np.ndarray:
    """Armature for the free joint's 6 DOFs that realises the added mass.

    Rotational DOFs are body-frame, so K_pdot, M_qdot, N_rdot go in exactly. The
    translational DOFs are world-aligned: heave gets Z_wdot (exact while roll and pitch
    stay small, which the righting moment ensures), surge and sway share the mean of
    X_udot and Y_vdot (they differ by 11 %), an approximation we accept for stability.
    """
    a = vehicle.dynamics(dynamics).added_mass
    horizontal = 0.5 * (a[0] + a[1])
    return np.array([horizontal, horizontal, a[2], a[3], a[4], a[5]])
