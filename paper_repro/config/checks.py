"""Validation helpers for the configs' ``__post_init__``: each raises ConfigError naming the field.

The message reads ``"<Class>.<field> = <value> is not allowed: <rule>"``, so a bad value is found
where it was written, not later as a shape error.
"""

from __future__ import annotations

import math
from typing import Any, Iterable

from paper_repro.config.scale import ConfigError


def reject(obj: Any, name: str, rule: str) -> None:
    """Raise ConfigError naming ``obj``'s class, the field, its value and the ``rule`` it breaks."""
    value = getattr(obj, name)
    raise ConfigError(f"{type(obj).__name__}.{name} = {value!r} is not allowed: {rule}")


def check_number(obj: Any, name: str, *, low: float | None = None, high: float | None = None,
                 low_open: bool = False, high_open: bool = False, integer: bool = False) -> None:
    """Check that ``obj.name`` is a finite number in the given (closed or open) interval."""
    value = getattr(obj, name)
    kind = "an integer" if integer else "a number"
    ok_type = isinstance(value, int) if integer else isinstance(value, (int, float))
    if isinstance(value, bool) or not ok_type or not math.isfinite(value):
        reject(obj, name, f"must be {kind}")
    lo = "" if low is None else (f"> {low}" if low_open else f">= {low}")
    hi = "" if high is None else (f"< {high}" if high_open else f"<= {high}")
    rule = f"must be {kind} " + " and ".join(part for part in (lo, hi) if part)
    if low is not None and (value < low or (low_open and value == low)):
        reject(obj, name, rule)
    if high is not None and (value > high or (high_open and value == high)):
        reject(obj, name, rule)


# "default": the learned SAC+HER policy (mirror-symmetrised) when shipped, else PD; "learned_as_trained": its actor
# without the symmetrisation (control/learned.py says why it is there).
LL_CONTROLLERS = ("default", "learned", "learned_as_trained", "pd")
DYNAMICS_PRESETS = ("fossen", "holoocean")  # sim/vehicle.DYNAMICS; config stays free of sim imports


def is_run_name(name: Any) -> bool:
    """A run folder's name under ``data/runs``: a plain folder, or plain folders below one another
    (``sweep/ll_seed1``: the sweep keeps its runs in one folder); nothing absolute, hidden or ``..``."""
    if not isinstance(name, str) or not name or name.startswith("/"):
        return False
    return all(part and not part.startswith(".") for part in name.split("/"))


def check_choice(obj: Any, name: str, allowed: Iterable[Any]) -> None:
    """Check that ``obj.name`` is one of ``allowed``."""
    allowed = tuple(allowed)
    if getattr(obj, name) not in allowed:
        reject(obj, name, "allowed: " + ", ".join(repr(a) for a in allowed))


def check_shape(obj: Any, name: str, length: int) -> None:
    """Check that ``obj.name`` is a sequence of ``length`` finite numbers."""
    value = getattr(obj, name)
    try:
        ok = len(value) == length and all(math.isfinite(float(v)) for v in value)
    except TypeError:
        ok = False
    if not ok:
        reject(obj, name, f"must be a sequence of {length} finite numbers")


def check_names(obj: Any, name: str) -> None:
    """Check that ``obj.name`` is a non-empty tuple of strings (e.g. goal-area names)."""
    value = getattr(obj, name)
    if not isinstance(value, tuple) or not value or not all(isinstance(v, str) for v in value):
        reject(obj, name, "must be a non-empty tuple of names (strings)")
