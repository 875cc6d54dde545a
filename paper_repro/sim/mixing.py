"""The paper's 4-DOF thruster mixing: [Tx, Ty, Tz, Tpsi] -> 8 normalised thruster commands.

    T1..T4 = Tz
    T5 = Tx - Tpsi + Ty      T6 = Tx - Tpsi - Ty
    T7 = Tx + Tpsi - Ty      T8 = Tx + Tpsi + Ty

each clipped to [-1, 1]. Signs: +Tx forward, +Ty left, +Tz up, +Tpsi counter-clockwise
(seen from above). Which physical thruster each T_i drives is the vehicle's business
(``paper_repro.sim.auv``), where the mapping that makes this equation produce pure surge,
sway and yaw is documented.

The mixing is vehicle physics (which thrusters a command drives), so it lives in ``sim``: the
vehicle applies it, and ``sim`` imports nothing from ``control``. ``paper_repro.control.mixing``
re-exports it for the controllers' side.
"""

from __future__ import annotations

import numpy as np

# Rows: T1..T8; columns: Tx, Ty, Tz, Tpsi.
MIXING_MATRIX = np.array(
    [
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0, -1.0],
        [1.0, -1.0, 0.0, -1.0],
        [1.0, -1.0, 0.0, 1.0],
        [1.0, 1.0, 0.0, 1.0],
    ]
)


def mix(command: np.ndarray) -> np.ndarray:
    """Map a 4-DOF command (or a batch, shape (..., 4)) to 8 clipped thruster commands."""
    command = np.asarray(command, dtype=np.float64)
    if command.shape[-1] != 4:
        raise ValueError(f"thrust command must have 4 entries [Tx, Ty, Tz, Tpsi], got shape {command.shape}")
    return np.clip(command @ MIXING_MATRIX.T, -1.0, 1.0)
