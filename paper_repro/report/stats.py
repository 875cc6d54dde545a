"""Small statistics for the report: confidence intervals of success rates.

A success rate from 20 episodes is uncertain by tens of percent; every table that shows one
also shows its 95 % Wilson score interval, which (unlike the normal approximation) stays in
[0, 1] and is sensible at 0/20 and 20/20 (Wilson 1927; Brown, Cai & DasGupta 2001).
"""

from __future__ import annotations

import math
from statistics import NormalDist


def wilson_interval(successes: int, trials: int, confidence: float = 0.95) -> tuple[float, float]:
    """The Wilson score interval (low, high) for ``successes`` out of ``trials``."""
    if not isinstance(trials, int) or trials < 1:
        raise ValueError(f"trials = {trials!r} must be a positive integer")
    if not isinstance(successes, int) or not 0 <= successes <= trials:
        raise ValueError(f"successes = {successes!r} must be an integer in [0, trials={trials}]")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence!r} must be in (0, 1)")
    z = NormalDist().inv_cdf(0.5 + confidence / 2.0)
    p = successes / trials
    denominator = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denominator
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denominator
    low, high = max(0.0, centre - half), min(1.0, centre + half)
    if successes == 0:
        low = 0.0
    if successes == trials:
        high = 1.0
    return low, high


def format_rate(successes: int, trials: int, confidence: float = 0.95) -> str:
    """``"19/20 (75-99 %)"``: the count and its Wilson interval in percent."""
    low, high = wilson_interval(successes, trials, confidence)
    return f"{successes}/{trials} ({100 * low:.0f}-{100 * high:.0f} %)"
