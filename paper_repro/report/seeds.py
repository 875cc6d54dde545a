"""Statistics over training seeds: mean, interquartile mean, stratified bootstrap intervals.

One training run says little about a method: the seed alone moves success rates by tens of
percent. Following Agarwal et al. 2021 ("Deep RL at the edge of the statistical precipice",
the ``rliable`` library), results over runs are summarised by

* the mean, and the **interquartile mean** (IQM: the mean of the middle 50 % of the runs,
  ``scipy.stats.trim_mean(x, 0.25)``) once there are at least :data:`IQM_MIN_RUNS` runs (below
  that, trimming a quarter from each end leaves too little to be worth a second number);
* **95 % stratified bootstrap intervals**: resample the runs with replacement, separately for each
  task (a goal area, a trajectory goal: the strata), recompute the statistic, take the 2.5 and
  97.5 percentiles. The bootstrap RNG has a fixed seed, so the same inputs give the same interval.

Values are plain floats (``None`` entries are refused: drop or count them before). A single run
gives a zero-width interval: the tables say how many runs there were.
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Sequence

import numpy as np

IQM_MIN_RUNS = 5
BOOTSTRAP_SEED = 20211  # fixed: same inputs, same interval
BOOTSTRAP_RESAMPLES = 2000
CONFIDENCE = 0.95


def _matrix(values: Sequence[float] | Sequence[Sequence[float]]) -> np.ndarray:
    """Runs x tasks, float; a flat sequence is one task."""
    array = np.asarray(values, dtype=np.float64)
    if array.ndim == 1:
        array = array[:, None]
    if array.ndim != 2 or array.shape[0] < 1 or array.shape[1] < 1:
        raise ValueError(f"need at least one run of at least one task (runs x tasks); got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"values must be finite numbers; got {array.tolist()}")
    return array


def mean(values: Sequence[float] | Sequence[Sequence[float]]) -> float:
    """The mean over runs (and tasks)."""
    return float(_matrix(values).mean())


def iqm(values: Sequence[float] | Sequence[Sequence[float]]) -> float:
    """The interquartile mean: sort every score (runs x tasks), drop a quarter (rounded down) from
    each end, average the rest (``scipy.stats.trim_mean(x, 0.25)``, as rliable computes it)."""
    flat = np.sort(_matrix(values).ravel())
    cut = int(0.25 * flat.size)
    return float(flat[cut:flat.size - cut].mean())


def bootstrap_interval(values: Sequence[float] | Sequence[Sequence[float]],
                       statistic: Callable[[np.ndarray], float] = mean, *,
                       resamples: int = BOOTSTRAP_RESAMPLES, confidence: float = CONFIDENCE,
                       seed: int = BOOTSTRAP_SEED) -> tuple[float, float]:
    """The percentile interval of ``statistic`` under the stratified bootstrap over runs: each
    task's column is resampled over runs with replacement, independently of the other tasks."""
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence!r} must be in (0, 1)")
    if resamples < 1:
        raise ValueError(f"resamples = {resamples!r} must be at least 1")
    scores = _matrix(values)
    runs, tasks = scores.shape
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, runs, size=(resamples, runs, tasks))
    estimates = np.array([statistic(np.take_along_axis(scores, pick, axis=0)) for pick in picks])
    tail = 100.0 * (1.0 - confidence) / 2.0
    low, high = np.percentile(estimates, [tail, 100.0 - tail])
    return float(low), float(high)


@dataclasses.dataclass(frozen=True)
class SeedSummary:
    """One quantity over seeds: the per-seed values and their summaries.

    ``point`` is what a verdict compares: the IQM where there are >= ``IQM_MIN_RUNS`` runs, else the mean."""

    values: tuple[float, ...]
    mean: float
    mean_interval: tuple[float, float]
    iqm: float | None
    iqm_interval: tuple[float, float] | None

    @property
    def runs(self) -> int:
        return len(self.values)

    @property
    def point(self) -> float:
        return self.iqm if self.iqm is not None else self.mean

    @property
    def interval(self) -> tuple[float, float]:
        return self.iqm_interval if self.iqm_interval is not None else self.mean_interval

    @property
    def statistic(self) -> str:
        return "IQM" if self.iqm is not None else "mean"


def summarize(values: Sequence[float], tasks: Sequence[Sequence[float]] | None = None) -> SeedSummary:
    """Summaries of per-seed ``values``. ``tasks`` (runs x tasks, optional): the per-task scores whose
    average per run is ``values``; given, the intervals resample runs within each task (stratified)."""
    if np.ndim(values) != 1:
        raise ValueError("values must be one number per seed; pass per-task scores as tasks=")
    flat = tuple(float(v) for v in _matrix(values)[:, 0])
    scores = _matrix(tasks) if tasks is not None else _matrix(flat)
    if scores.shape[0] != len(flat):
        raise ValueError(f"tasks has {scores.shape[0]} runs; values has {len(flat)}")
    per_run_mean = lambda m: float(m.mean())  # noqa: E731  (the mean over tasks and runs)
    enough = len(flat) >= IQM_MIN_RUNS
    return SeedSummary(values=flat, mean=float(np.mean(flat)),
                       mean_interval=bootstrap_interval(scores, per_run_mean),
                       iqm=iqm(scores) if enough else None,
                       iqm_interval=bootstrap_interval(scores, iqm) if enough else None)


def format_number(value: float | None, digits: int = 3) -> str:
    """``digits`` significant digits, whole numbers from 10**digits up (``150000``, not ``1.5e+05``);
    None as an em dash (a seed without a value)."""
    if value is None:
        return "—"
    return f"{value:.{digits}g}" if abs(value) < 10 ** digits else f"{value:.0f}"


def format_interval(interval: tuple[float, float] | None, digits: int = 3) -> str | None:
    """``"[0.85, 0.95]"`` (None stays None: the table shows a dash)."""
    if interval is None:
        return None
    return f"[{format_number(interval[0], digits)}, {format_number(interval[1], digits)}]"


def format_values(values: Sequence[float | None], digits: int = 3) -> str:
    """Per-seed values in seed order, ``"20, 19, 20"`` (a seed without a value: an em dash)."""
    return ", ".join(format_number(v, digits) for v in values)


def seed_cells(values: Sequence[float | None], tasks: Sequence[Sequence[float]] | None = None,
               scale: float = 1.0) -> list:
    """A table's [seeds, per seed, mean, IQM, interval] cells of per-seed ``values`` (None: the seed
    has no value), each number times ``scale``; ``tasks`` as for :func:`summarize`."""
    present = [v for v in values if v is not None]
    shown = format_values([None if v is None else scale * v for v in values])
    if not present:
        return [len(values), shown or None, None, None, None]
    summary = summarize(present, tasks if tasks is not None and len(present) == len(values) else None)
    interval = tuple(scale * x for x in summary.interval)
    return [len(values), shown, scale * summary.mean, None if summary.iqm is None else scale * summary.iqm,
            format_interval(interval)]
