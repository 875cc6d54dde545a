"""Issue 12: outputs keyed by scale, atomic writes, and every file read back checked first."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from paper_repro import atomic, paths
from paper_repro.experiments import figures, results, table_tests
from paper_repro.report import readme, tables
from paper_repro.validate import DataError


@pytest.fixture
def root(tmp_path, monkeypatch):
    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))
    monkeypatch.setenv("PAPER_REPRO_SCALE", "smoke")
    return tmp_path


# ------------------------------------------------------------------------- atomic writes


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = atomic.write_text(tmp_path / "table.md", "old\n")
    with pytest.raises(RuntimeError):
        with atomic.replacing(target) as temporary:
            temporary.write_text("half a ta")
            raise RuntimeError("killed mid-write")
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["table.md"]


def test_a_sigkill_during_a_write_never_leaves_a_truncated_file(tmp_path):
    """A real process killed while it rewrites the file over and over: the file always parses."""
    target = tmp_path / "results.json"
    atomic.write_json(target, {"records": list(range(10))})
    script = ("import sys\nfrom paper_repro import atomic\n"
              "for i in range(100000):\n"
              "    atomic.write_json(sys.argv[1], {'records': list(range(20000)), 'i': i})\n")
    process = subprocess.Popen([sys.executable, "-c", script, str(target)], env=dict(os.environ))
    for _ in range(20):
        value = json.loads(target.read_text())  # a reader never sees a half-written file
        assert value["records"][:10] == list(range(10))
    process.kill()
    process.wait()
    assert json.loads(target.read_text())["records"][:10] == list(range(10))


def test_atomic_outputs_get_the_permissions_a_plain_write_would(tmp_path):
    """Not mkstemp's owner-only 0600: a table or a checkpoint folder is readable as the umask allows."""
    previous = os.umask(0o022)
    try:
        assert (atomic.write_text(tmp_path / "t.md", "x\n").stat().st_mode & 0o777) == 0o644
        with atomic.temporary_sibling(tmp_path / "checkpoint", directory=True) as folder:  # a checkpoint's build
            assert (atomic.replace_dir(folder, tmp_path / "checkpoint").stat().st_mode & 0o777) == 0o755
        os.umask(0o077)
        assert (atomic.write_text(tmp_path / "private.md", "x\n").stat().st_mode & 0o777) == 0o600
    finally:
        os.umask(previous)


def test_png_writes_are_atomic_and_refuse_other_suffixes(tmp_path):
    import numpy as np

    path = atomic.write_png(tmp_path / "f.png", np.zeros((4, 4, 3), np.uint8))
    assert path.read_bytes().startswith(b"\x89PNG")
    with pytest.raises(ValueError):
        atomic.write_png(tmp_path / "f.jpg", np.zeros((4, 4, 3), np.uint8))


def test_replace_dir_swaps_a_folder_and_recovers_a_kill_between_renames(tmp_path):
    target = tmp_path / "ckpt"
    target.mkdir()
    (target / "a").write_text("old")
    new = tmp_path / "new"
    new.mkdir()
    (new / "a").write_text("new")
    atomic.replace_dir(new, target)
    assert (target / "a").read_text() == "new" and not new.exists()
    os.replace(target, tmp_path / "ckpt.old")  # as if killed after the first rename
    atomic.recover_dir(target)
    assert (target / "a").read_text() == "new"


# ------------------------------------------------------------------------- tables


def test_csv_carries_the_precision_the_markdown_shows(root):
    written = tables.write_table("t_precision", ["Method", "Length (m)"], [["ours", 12.3456789012]], digits=4)
    assert "12.35" in written["md"].read_text()
    assert written["csv"].read_text() == "Method,Length (m)\nours,12.35\n"


def test_a_garbage_table_is_refused_by_name(root):
    path = paths.tables_dir() / "table_ll.md"
    for text in ("garbage\x00 not a table", "| a | b |\n|---|---|\n| 1 |", "| a | b |\n|---|---|\n| 1 | 2 | 3 |\n"):
        path.write_text(text)
        with pytest.raises(DataError, match="table_ll.md"):
            tables.read_markdown(path)


def test_readme_is_not_touched_when_a_table_is_garbage(root):
    folder = paths.figures_dir()
    (folder / "table_ll.md").write_text("| a | b |\n|---|---|\n| 1 | 2 |\n")
    (folder / "table_tests.md").write_text("<html>garbage</html>\n")
    path = root / "README.md"
    path.write_text("# Title\n")
    with pytest.raises(DataError, match="table_tests.md"):
        readme.update(path, folder)
    assert path.read_text() == "# Title\n"


# ------------------------------------------------------------------------- results files


def test_a_truncated_results_file_names_the_file_and_the_fix(root):
    good = {"protocol": {}, "records": [{"success": True}]}
    path = results.write("table_tests.json", good)
    assert path == paths.results_dir() / "table_tests.json" and "build/smoke" in str(path)
    assert results.read("table_tests.json") == good
    path.write_text(json.dumps(good)[:20])
    with pytest.raises(DataError, match=r"table_tests\.json.*truncated or corrupt.*regenerate"):
        results.read("table_tests.json")
    path.write_text(json.dumps({"records": []}))
    with pytest.raises(DataError, match="'protocol' is missing"):
        results.read("table_tests.json")


def test_a_results_file_that_breaks_its_schema_is_never_written(root):
    with pytest.raises(DataError, match="'records' is dict, expected list"):
        results.write("table_tests.json", {"protocol": {}, "records": {}})  # dict where a list is due
    assert not (paths.results_dir() / "table_tests.json").exists()


def test_figures_check_every_input_before_drawing_anything(root):
    (paths.results_dir() / "ll_eval.json").write_text('{"protocol": {"episodes": 2')  # truncated
    with pytest.raises(DataError, match="ll_eval.json"):
        figures.run()
    assert list(paths.figures_dir().iterdir()) == []  # not one figure rewritten


def test_a_truncated_progress_csv_is_refused_by_name(root):
    path = paths.results_dir() / "progress.csv"
    path.write_text("env_steps,success_rate,wall_clock_s\n2500,0.0,16.1\n5000,0.")
    with pytest.raises(DataError, match=r"progress\.csv: line 3 is truncated"):
        results.ll_progress(path)
    path.write_text("env_steps,success_rate\n2500,0.0\n")
    with pytest.raises(DataError, match="wall_clock_s"):
        results.ll_progress(path)


# ------------------------------------------------------------------------- captions


def test_table_tests_caption_says_what_ran(root, monkeypatch):
    from paper_repro.agents.high_level import policy as policy_lib

    class Policy:
        metadata = {"env_steps": 5}

    record = lambda area: type("R", (), {"as_dict": lambda self: {  # noqa: E731
        "goal_area": area, "success": True, "goal": [3.0, 0.0, 2.0], "path": [[0.0, 0.0, 2.0], [3.0, 0.0, 2.0]]}})()
    monkeypatch.setattr(policy_lib, "load_policy", lambda: Policy())
    monkeypatch.setattr(table_tests, "evaluate_policy", lambda episodes, **_: [
        record(a) for a in table_tests.SEEN + table_tests.UNSEEN for _ in range(episodes)])
    monkeypatch.setattr(table_tests, "trajectory_figure", lambda *args: None)
    out = table_tests.run()
    text = out["table"]["md"].read_text()
    assert "1 episode(s) per area" in text and "20 episodes" not in text
    assert out["table"]["md"].parent == root.resolve() / "build" / "smoke" / "figures"
    assert json.loads(out["records"].read_text())["protocol"]["episodes_per_area"] == 1


def test_reproduce_reports_a_corrupt_input_as_one_line(monkeypatch):
    from paper_repro.experiments import reproduce

    def corrupt(step, workers=None):
        raise DataError("data/results/table_tests.json: not valid JSON; regenerate it")

    monkeypatch.setattr(reproduce, "run_step", corrupt)
    assert reproduce.attempt(reproduce.STEPS[0]) == "error: data/results/table_tests.json: not valid JSON; regenerate it"


def test_table_ll_refuses_a_truncated_progress_csv_before_evaluating_or_writing(root, monkeypatch):
    import shutil

    from paper_repro.control import learned
    from paper_repro.experiments import table_ll

    shipped = paths.shipped_data_dir() / "checkpoints" / learned.CHECKPOINT_NAME
    copy = paths.checkpoints_dir() / learned.CHECKPOINT_NAME  # this scale's copy wins over the shipped one
    copy.mkdir()
    for name in ("policy.npz", "summary.json"):
        shutil.copy2(shipped / name, copy / name)
    text = (shipped / "progress.csv").read_text()
    half = text[: len(text) // 2]
    (copy / "progress.csv").write_text(half[: half.rindex(",")])  # a write cut short mid-row
    monkeypatch.setattr(table_ll, "evaluate_checkpoint", lambda **_: pytest.fail("evaluated a corrupt input"))
    with pytest.raises(DataError, match=r"progress\.csv: line \d+ is truncated"):
        table_ll.run()
    assert list(paths.figures_dir().iterdir()) == [] and list(paths.results_dir().iterdir()) == []
