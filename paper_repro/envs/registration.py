"""Gymnasium registration of the kit's environments (lazy: nothing heavy is imported)."""

from __future__ import annotations

import gymnasium

LOW_LEVEL_ID = "paper_repro/LowLevel-v0"
HIGH_LEVEL_ID = "paper_repro/HighLevel-v0"


def register_envs() -> None:
    """Register both environments once; entry points are strings, so this stays cheap."""
    registry = gymnasium.envs.registration.registry
    if LOW_LEVEL_ID not in registry:
        gymnasium.register(LOW_LEVEL_ID, entry_point="paper_repro.envs.low_level:LowLevelEnv")
    if HIGH_LEVEL_ID not in registry:
        gymnasium.register(HIGH_LEVEL_ID, entry_point="paper_repro.envs.high_level:HighLevelEnv")
