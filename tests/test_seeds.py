"""Statistics over seeds (``report/seeds.py``) on inputs whose answers are known."""

from __future__ import annotations

import pytest

from paper_repro.report import seeds


def test_iqm_of_one_to_eight_is_the_mean_of_three_to_six():
    assert seeds.iqm([1, 2, 3, 4, 5, 6, 7, 8]) == pytest.approx((3 + 4 + 5 + 6) / 4)


def test_iqm_ignores_the_outer_quarters():
    assert seeds.iqm([0, 10, 10, 10, 10, 10, 10, 1000]) == pytest.approx(10.0)


def test_a_constant_gives_a_zero_width_interval():
    low, high = seeds.bootstrap_interval([0.7] * 6)
    assert low == pytest.approx(0.7) and high == pytest.approx(0.7)
    summary = seeds.summarize([0.7] * 6)
    assert summary.iqm_interval == pytest.approx((0.7, 0.7))


def test_the_interval_contains_the_mean_and_lies_within_the_values():
    values = [0.55, 0.9, 0.6, 1.0, 0.75, 0.8, 0.65]
    summary = seeds.summarize(values)
    low, high = summary.mean_interval
    assert min(values) <= low <= summary.mean <= high <= max(values)
    assert low < high
    ilow, ihigh = summary.iqm_interval
    assert ilow <= summary.iqm <= ihigh


def test_same_inputs_same_interval():
    values = [3.0, 1.0, 4.0, 1.0, 5.0, 9.0, 2.0, 6.0]
    assert seeds.bootstrap_interval(values, seeds.iqm) == seeds.bootstrap_interval(values, seeds.iqm)
    assert seeds.summarize(values) == seeds.summarize(values)


def test_iqm_only_from_five_runs():
    assert seeds.summarize([1.0, 2.0, 3.0, 4.0]).iqm is None
    assert seeds.summarize([1.0, 2.0, 3.0, 4.0]).statistic == "mean"
    five = seeds.summarize([1.0, 2.0, 3.0, 4.0, 5.0])
    assert five.iqm is not None and five.statistic == "IQM" and five.point == five.iqm


def test_stratified_resampling_keeps_each_task_apart():
    """Two tasks, constant within each: every resample of runs per task gives the same mean."""
    tasks = [[0.0, 1.0]] * 4
    summary = seeds.summarize([0.5] * 4, tasks=tasks)
    assert summary.mean_interval == pytest.approx((0.5, 0.5))


def test_bad_inputs_are_refused_by_name():
    with pytest.raises(ValueError, match="finite"):
        seeds.summarize([1.0, float("nan")])
    with pytest.raises(ValueError, match="at least one run"):
        seeds.summarize([])
    with pytest.raises(ValueError, match="runs"):
        seeds.summarize([1.0, 2.0], tasks=[[1.0, 2.0]])
