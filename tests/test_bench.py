"""``bench``: registered benchmarks resolve, return rows, and the runner writes JSON."""

from __future__ import annotations

import json

from paper_repro import benchmarks, paths, targets


def test_every_registered_benchmark_resolves():
    for name, target in benchmarks.BENCHMARKS.items():
        assert callable(targets.resolve(target)), name


def test_render_benchmark_returns_a_positive_rate():
    (row,) = benchmarks.render_throughput()
    assert row.unit == "frames/s" and row.value > 0


def test_runner_prints_a_table_and_writes_json(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))
    benchmarks.main(["render-84x84"])
    out = capsys.readouterr().out
    assert "render 84x84" in out and "frames/s" in out
    record = json.loads((tmp_path / "build" / "benchmarks.json").read_text())
    assert record["rows"][0]["unit"] == "frames/s" and record["failures"] == {}


def test_a_broken_benchmark_is_reported_not_hidden(monkeypatch):
    monkeypatch.setitem(benchmarks.BENCHMARKS, "broken", "paper_repro.config:no_such_function")
    rows, curves, failures = benchmarks.run(["broken", "render-84x84"])
    assert list(failures) == ["broken"] and len(rows) == 1 and curves == []


def test_table_is_aligned():
    table = benchmarks.format_table([benchmarks.Row("a", 1.0, "x/s", 2.0),
                                     benchmarks.Row("longer name", 12345.6, "y", None)])
    lines = table.splitlines()
    assert len(lines) == 4
    assert len({line.index("x/s") if "x/s" in line else None for line in lines} - {None}) == 1


def test_scaling_curves_are_written_as_json_and_png(tmp_path, monkeypatch):
    import cv2

    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))
    monkeypatch.setenv("PAPER_REPRO_SCALE", "smoke")
    benchmarks.main(["scaling-sonar-rays"])
    figures = tmp_path / "build" / "smoke" / "figures"
    record = json.loads((figures / "bench_scaling.json").read_text())
    assert {"when", "cpus", "scale", "loadavg_start", "loadavg_end", "curves"} <= set(record)
    curve = record["curves"]["sonar_rays"]
    assert {"title", "xlabel", "ylabel", "note", "series"} <= set(curve)
    (series,) = curve["series"]
    assert len(series["x"]) == len(series["y"]) >= 2 and series["x"] == sorted(series["x"])
    assert all(y > 0 for y in series["y"])
    image = cv2.imread(str(figures / "bench_sonar_rays.png"))
    assert image is not None and image.shape[1] == 640 and image.shape[0] > 380
    assert not (tmp_path / "figures").exists()  # a smoke run never writes the paper-scale figures


def test_scaling_curves_merge_by_name(tmp_path, monkeypatch):
    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))
    monkeypatch.setenv("PAPER_REPRO_SCALE", "smoke")
    first = benchmarks.Curve("a", "A", "x", "y", (("s", (1, 2), (3.0, 4.0)),), "measured")
    second = benchmarks.Curve("b", "B", "x", "y", (("s", (1,), (5.0,)),))
    benchmarks.write_curves([first], {"scale": "smoke"})
    benchmarks.write_curves([second, first._replace(series=(("s", (1, 2), (6.0, 7.0)),))], {"scale": "smoke"})
    record = json.loads(paths.bench_scaling_path().read_text())
    assert set(record["curves"]) == {"a", "b"} and record["curves"]["a"]["series"][0]["y"] == [6.0, 7.0]
    assert (paths.figures_dir() / "bench_b.png").exists()


def test_env_workers_curve_has_one_point_per_worker_count():
    from paper_repro.experiments import benchmarks as experiment_benchmarks

    assert experiment_benchmarks.worker_counts(2) == (1, 2, 4)
    assert experiment_benchmarks.worker_counts(1) == (1, 2)
    (curve,) = experiment_benchmarks.env_workers_curve()
    (label, workers, rates), = curve.series
    assert len(workers) == len(rates) >= 1 and all(r > 0 for r in rates)


def test_reproduce_curve_times_the_success_table_evaluation_and_marks_its_extrapolation():
    from paper_repro.benchmarks import Curve, Row
    from paper_repro.experiments import benchmarks as experiment_benchmarks

    curve, row = experiment_benchmarks.reproduce_curve()
    assert isinstance(curve, Curve) and isinstance(row, Row)
    (measured, counts, seconds), (fit, line_x, line_y) = curve.series
    assert measured == "measured" and counts == (1, 2) and all(s > 0 for s in seconds)
    assert "extrapolated" in fit and line_x == tuple(range(1, 21)) and row.value == line_y[-1]


def test_the_critic_step_profile_names_every_piece(monkeypatch):
    import math

    from paper_repro.agents.high_level import benchmarks as hl_benchmarks

    monkeypatch.setenv("PAPER_REPRO_SCALE", "smoke")
    rows = hl_benchmarks.update_profile()
    pieces = [r for r in rows if r.unit == "ms"]
    assert [r.name.split(": ", 1)[1] for r in pieces] == [
        "encoder forward (heads + proprio)", "target: actor on s' + 2 target critics",
        "target + critic loss and gradient", "Adam + Polyak update", "whole critic step"]
    assert all(math.isfinite(r.value) and r.value > 0 for r in rows)
    assert {r.unit for r in rows} == {"ms", "GFLOP/s"}
