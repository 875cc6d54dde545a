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
    rows, failures = benchmarks.run(["broken", "render-84x84"])
    assert list(failures) == ["broken"] and len(rows) == 1


def test_table_is_aligned():
    table = benchmarks.format_table([benchmarks.Row("a", 1.0, "x/s", 2.0),
                                     benchmarks.Row("longer name", 12345.6, "y", None)])
    lines = table.splitlines()
    assert len(lines) == 4
    assert len({line.index("x/s") if "x/s" in line else None for line in lines} - {None}) == 1
