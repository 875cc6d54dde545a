"""Physical parameters of the vehicle: HoloOcean's HoveringAUV with a Fossen hydrodynamic model.

Mass, thruster layout and thrust limit are HoloOcean's HoveringAUV (``HoveringAUV.cpp``,
"perfect" buoyancy mode): 31.02 kg, neutrally buoyant, centre of buoyancy 5 cm above the
centre of mass, which sits at the centre of the thruster layout. All positions here are
in the body frame (Forward-Left-Up) relative to the centre of mass, in metres.

Hydrodynamics. HoloOcean itself uses one quadratic drag term (Cd 0.8, area 0.5 m^2, which
its authors call guesses) and no added mass. We use Fossen's diagonal model instead, with
the BlueROV2 Heavy coefficients of von Benzon et al. (2022, "An open-source benchmark
simulator: control of a BlueROV2 underwater robot", J. Mar. Sci. Eng. 10(12):1898), an
8-thruster vehicle of similar layout (13.5 kg), scaled geometrically to our mass:
length scale L = (31.02 / 13.5)^(1/3) = 1.32; added mass scales with volume (L^3),
translational damping with area (L^2), rotational added inertia and damping with L^5
(area x arm^2 ... as moment of a force ~ L^2 acting at arm L, for velocity omega L).
The resulting top speeds (about 0.9 m/s surge, 0.75 m/s sway) are those of a real vehicle of
this class. They are *not* HoloOcean's: its HoveringAUV as coded has only PhysX's
mass-proportional linear damping (1 1/s; a quadratic term came later), which with 219 N of
surge thrust allows several m/s (about 7 m/s in 1.0, 5.3 m/s in 2.x, read from its engine
code). Rotational damping: see ``ANGULAR_DAMPING_RATE``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

MASS = 31.02  # kg
WATER_DENSITY = 997.0  # kg/m^3
GRAVITY = 9.81  # m/s^2
DISPLACED_VOLUME = MASS / WATER_DENSITY  # m^3: neutrally buoyant ("perfect" buoyancy)
CENTER_OF_BUOYANCY = np.array([0.0, 0.0, 0.05])  # m above the centre of mass

# Hull approximated as a solid box for the rigid-body inertia (0.7 x 0.5 x 0.3 m).
HULL_SIZE = np.array([0.7, 0.5, 0.3])
INERTIA = MASS / 12.0 * np.array(
    [HULL_SIZE[1] ** 2 + HULL_SIZE[2] ** 2, HULL_SIZE[0] ** 2 + HULL_SIZE[2] ** 2, HULL_SIZE[0] ** 2 + HULL_SIZE[1] ** 2]
)

# HoloOcean clamps each thruster to 10 m/s^2 x 31.02 kg / 4.
MAX_THRUST = 10.0 * MASS / 4.0  # = 77.55 N

# HoloOcean thruster positions (cm, mesh frame) and its "perfect" centre of mass
# (x, y: midway between thrusters 0 and 2; z: the angled thrusters' height).
_VERTICAL_CM = [(18.18, -22.14, -4.0), (18.18, 22.14, -4.0), (-31.43, 22.14, -4.0), (-31.43, -22.14, -4.0)]
_ANGLED_CM = [(7.39, -18.23, -0.21), (7.39, 18.23, -0.21), (-20.64, 18.23, -0.21), (-20.64, -18.23, -0.21)]
_COM_CM = np.array([(18.18 - 31.43) / 2.0, 0.0, -0.21])
_S = 1.0 / math.sqrt(2.0)

# Physical thrusters in HoloOcean's order: vertical front-starboard, front-port,
# back-port, back-starboard, then the same four angled (horizontal, 45 degrees).
# Angled directions as HoloOcean applies them: diagonal pairs are parallel, front-
# starboard/back-port push forward-left, front-port/back-starboard push forward-right.
THRUSTER_NAMES = (
    "vertical_front_starboard",
    "vertical_front_port",
    "vertical_back_port",
    "vertical_back_starboard",
    "angled_front_starboard",
    "angled_front_port",
    "angled_back_port",
    "angled_back_starboard",
)
THRUSTER_POSITIONS = (np.array(_VERTICAL_CM + _ANGLED_CM) - _COM_CM) / 100.0
THRUSTER_DIRECTIONS = np.array(
    [[0, 0, 1]] * 4 + [[_S, _S, 0], [_S, -_S, 0], [_S, _S, 0], [_S, -_S, 0]], dtype=float
)

# Which physical thruster each of the paper's T1..T8 drives. T1..T4 are the vertical
# thrusters. The paper's equation for T5..T8 produces pure surge, sway and yaw on this
# layout only with T5 = back-port, T6 = front-port, T7 = back-starboard, T8 =
# front-starboard; taken in HoloOcean's own order it has rank 2 (no sway at all), which
# ``tests/test_vehicle.py`` demonstrates.
PAPER_TO_PHYSICAL = (0, 1, 2, 3, 6, 5, 7, 4)

# Fossen coefficients (diagonal), BlueROV2 Heavy (von Benzon et al. 2022) scaled as above.
_BLUEROV2_MASS = 13.5
_L = (MASS / _BLUEROV2_MASS) ** (1.0 / 3.0)
_ADDED_MASS_BLUEROV2 = np.array([6.36, 7.12, 18.68, 0.189, 0.135, 0.222])
_LINEAR_DAMPING_BLUEROV2 = np.array([13.7, 0.0, 33.0, 0.0, 0.8, 0.0])
_QUADRATIC_DAMPING_BLUEROV2 = np.array([141.0, 217.0, 190.0, 1.19, 0.47, 1.5])
_TRANSLATION_SCALE = np.array([_L**3] * 3 + [_L**5] * 3)
_DAMPING_SCALE = np.array([_L**2] * 3 + [_L**5] * 3)

ADDED_MASS = _ADDED_MASS_BLUEROV2 * _TRANSLATION_SCALE  # [X_udot, Y_vdot, Z_wdot, K_pdot, M_qdot, N_rdot]

# Linear rotational damping. The BlueROV2 identification has (almost) none in roll, pitch and yaw,
# which leaves a roll or pitch oscillation (righting moment + inertia) ringing for tens of seconds
# and yaw a near-free integrator at low rates. We add HoloOcean's own angular damping, PhysX
# AngularDamping 0.75 1/s (HoveringAUV's EnableDamping): the same decay rate, applied to our
# rotational inertia including the added inertia, on top of the identified coefficients.
ANGULAR_DAMPING_RATE = 0.75  # 1/s
_ROTATIONAL_INERTIA = INERTIA + ADDED_MASS[3:]
LINEAR_DAMPING = _LINEAR_DAMPING_BLUEROV2 * _DAMPING_SCALE + np.concatenate(
    [np.zeros(3), ANGULAR_DAMPING_RATE * _ROTATIONAL_INERTIA])  # [X_u, Y_v, Z_w, K_p, M_q, N_r]
QUADRATIC_DAMPING = _QUADRATIC_DAMPING_BLUEROV2 * _DAMPING_SCALE  # [X_u|u|, ..., N_r|r|]


def thrust_wrench_matrix() -> np.ndarray:
    """(6, 8) map from physical thruster forces (N) to the body wrench [force; torque]."""
    torques = np.cross(THRUSTER_POSITIONS, THRUSTER_DIRECTIONS)
    return np.vstack([THRUSTER_DIRECTIONS.T, torques.T])


def steady_speed(force: float, linear: float, quadratic: float) -> float:
    """Speed at which ``force`` balances linear + quadratic damping (positive root)."""
    if quadratic == 0.0:
        return force / linear
    return (-linear + math.sqrt(linear**2 + 4.0 * quadratic * force)) / (2.0 * quadratic)


@dataclasses.dataclass(frozen=True)
class Dynamics:
    """A hydrodynamic model: diagonal linear and quadratic damping and added mass, body frame."""

    name: str
    linear_damping: np.ndarray  # [X_u, Y_v, Z_w, K_p, M_q, N_r]
    quadratic_damping: np.ndarray  # [X_u|u|, ..., N_r|r|]
    added_mass: np.ndarray  # [X_udot, ..., N_rdot]


FOSSEN = Dynamics("fossen", LINEAR_DAMPING, QUADRATIC_DAMPING, ADDED_MASS)
# HoloOcean's HoveringAUV as its engine code computes it (REFERENCE.md, "HoloOcean as coded"): PhysX
# LinearDamping 1.0 and AngularDamping 0.75 (1/s) on the rigid body, i.e. F = -m v and tau = -I 0.75 w,
# no quadratic term (upstream 1.0), no added mass. Terminal surge speed 219 N / 31 kg ~ 7 m/s.
HOLOOCEAN_LINEAR_DAMPING_RATE = 1.0  # 1/s
HOLOOCEAN = Dynamics("holoocean",
                     np.concatenate([np.full(3, HOLOOCEAN_LINEAR_DAMPING_RATE * MASS), ANGULAR_DAMPING_RATE * INERTIA]),
                     np.zeros(6), np.zeros(6))
DYNAMICS = {d.name: d for d in (FOSSEN, HOLOOCEAN)}


def dynamics(name: str) -> Dynamics:
    if name not in DYNAMICS:
        raise ValueError(f"dynamics {name!r} is not known; allowed: {', '.join(DYNAMICS)}")
    return DYNAMICS[name]
