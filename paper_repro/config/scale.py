"""The one scale switch, ``PAPER_REPRO_SCALE=smoke|paper`` (default ``paper``), and ConfigError.

``smoke`` shrinks every experiment so that the tests and notebooks run the real code quickly;
``paper`` runs at the paper's episode counts and budgets. The switch is read here and nowhere else.
"""

from __future__ import annotations

import os
from typing import TypeVar

SCALE_ENV_VAR = "PAPER_REPRO_SCALE"
SCALES = ("smoke", "paper")
DEFAULT_SCALE = "paper"

T = TypeVar("T")


class ConfigError(ValueError):
    """A configuration value is not allowed. The message names field, value and the rule."""


def scale() -> str:
    """The current scale, read from ``PAPER_REPRO_SCALE`` on every call (default ``paper``)."""
    value = os.environ.get(SCALE_ENV_VAR, DEFAULT_SCALE).strip().lower()
    if value not in SCALES:
        raise ConfigError(
            f"{SCALE_ENV_VAR}={os.environ.get(SCALE_ENV_VAR)!r} is not a known scale; "
            f"allowed: {', '.join(SCALES)}"
        )
    return value


def is_smoke() -> bool:
    """True when running at smoke scale (tests, CI, quick notebook runs)."""
    return scale() == "smoke"


def by_scale(*, smoke: T, paper: T) -> T:
    """Pick a value by the current scale: ``n = by_scale(smoke=2, paper=20)``."""
    return smoke if is_smoke() else paper
