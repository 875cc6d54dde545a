"""paper_repro: a reproducibility kit for end-to-end hierarchical RL on an underwater vehicle.

Reproduces Shafer & Gal, "Towards End to End Motion Planning and Execution for Autonomous
Underwater Vehicles Using Reinforcement Learning", on open tools (MuJoCo / dm_control,
Gymnasium, Stable-Baselines3, JAX, OMPL). Importing the package registers the Gymnasium
environments ``paper_repro/LowLevel-v0`` and ``paper_repro/HighLevel-v0``.

The package's layers, and which may import which, are written down in ``paper_repro/layers.py``.
"""

from paper_repro import rendering as _rendering

_rendering.configure_headless_gl()

from paper_repro.version import __version__  # noqa: E402,F401 - also in paper_repro.version, for lower layers
from paper_repro.envs import registration as _registration  # noqa: E402

_registration.register_envs()
