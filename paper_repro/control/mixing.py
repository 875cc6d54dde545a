"""The paper's thruster mixing, seen from the controllers: defined with the vehicle in ``sim.mixing``.

A controller's 4-DOF command [Tx, Ty, Tz, Tpsi] goes through this mixing to the 8 thrusters;
the mixing itself is vehicle physics, so ``paper_repro.sim.mixing`` holds it (``sim`` never
imports ``control``) and this module keeps the name controllers and notebooks use.
"""

from paper_repro.sim.mixing import MIXING_MATRIX, mix

__all__ = ["MIXING_MATRIX", "mix"]
