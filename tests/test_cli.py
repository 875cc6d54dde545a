"""``python -m paper_repro``: lists its commands, runs them, and rejects unknown ones clearly."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from paper_repro import cli, targets


def kit(*args: str, **env: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "paper_repro", *args], capture_output=True,
                          text=True, timeout=300, env=dict(os.environ, **env))


def test_help_lists_every_command():
    result = kit("--help")
    assert result.returncode == 0, result.stderr
    for name in cli.all_commands():
        assert name in result.stdout


def test_help_imports_neither_torch_nor_jax():
    probe = ("import sys\nfrom paper_repro import cli\n"
             "try:\n    cli.main(['--help'])\nexcept SystemExit:\n    pass\n"
             "heavy = sorted({m.split('.')[0] for m in sys.modules} & {'torch', 'jax', 'flax'})\n"
             "print('heavy:', heavy)\n")
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert "heavy: []" in result.stdout, result.stdout + result.stderr


def test_every_built_command_resolves_to_a_function():
    for name, command in cli.all_commands().items():
        if cli.is_built(command):
            assert callable(targets.resolve(command.target)), name


def test_info_prints_versions_scale_and_paths():
    result = kit("info")
    assert result.returncode == 0, result.stderr
    for text in ("mujoco", "dm-control", "torch", "jax", "scale", "smoke", "MUJOCO_GL", "figures"):
        assert text in result.stdout


def test_unknown_command_is_a_usage_error_listing_the_commands():
    result = kit("no-such-command")
    assert result.returncode == 2
    assert "invalid choice: 'no-such-command'" in result.stderr
    assert "info" in result.stderr


def test_bad_scale_is_one_line_on_stderr():
    result = kit("info", PAPER_REPRO_SCALE="huge")
    assert result.returncode == 2
    assert result.stderr.strip().count("\n") == 0
    assert "'huge'" in result.stderr and "smoke, paper" in result.stderr


def test_a_command_not_built_yet_says_so(monkeypatch, capsys):
    monkeypatch.setitem(cli.COMMANDS, "future",
                        cli.Command("paper_repro.not_written_yet:run", "later", issue=99))
    assert cli.main(["future"]) == 1
    assert "not built yet: future (issue 99)" in capsys.readouterr().err


def test_options_reach_the_function_as_keywords(monkeypatch):
    received = {}
    monkeypatch.setattr(targets, "resolve", lambda target: lambda **kwargs: received.update(kwargs))
    monkeypatch.setitem(cli.COMMANDS, "echo", cli.Command(
        "paper_repro.config:scale", "records its arguments",
        (cli.option("--count", type=int, default=1), cli.option("names", nargs="*"))))
    assert cli.main(["echo", "--count", "3", "a", "b"]) == 0
    assert received == {"count": 3, "names": ["a", "b"]}


@pytest.mark.parametrize("command", ["table-ll", "figures", "reproduce", "table-tests"])
def test_a_bad_scale_stops_every_command_before_any_write(tmp_path, command):
    result = kit(command, PAPER_REPRO_SCALE="bogus", PAPER_REPRO_ROOT=str(tmp_path))
    assert result.returncode == 2, result.stdout + result.stderr
    assert "'bogus'" in result.stderr and "Traceback" not in result.stderr
    assert list(tmp_path.iterdir()) == []  # nothing written, not even a folder


@pytest.mark.parametrize(("args", "message"), [
    (["expert-success", "--episodes", "0"], "must be at least 1"),
    (["demos", "--n", "-3"], "must be at least 1"),
    (["demos", "--seed", "x"], "is not a whole number"),
    (["train-hl", "--max-minutes", "nan"], "finite number > 0"),
    (["train-hl", "--mode", "async"], "invalid choice: 'async' (choose from 'sequential', 'actor_learner')"),
])
def test_bad_options_are_usage_errors_before_any_write(tmp_path, args, message):
    result = kit(*args, PAPER_REPRO_ROOT=str(tmp_path))
    assert result.returncode == 2 and message in result.stderr, result.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_corrupt_input_file_is_one_line_without_traceback(monkeypatch, capsys):
    from paper_repro.validate import DataError

    def corrupt(**_):
        raise DataError("data/results/x.json: not valid JSON; regenerate it")

    monkeypatch.setattr(targets, "resolve", lambda target: corrupt)
    monkeypatch.setitem(cli.COMMANDS, "broken", cli.Command("paper_repro.config:scale", "raises a DataError"))
    assert cli.main(["broken"]) == 2
    assert capsys.readouterr().err == "error: data/results/x.json: not valid JSON; regenerate it\n"


def test_a_smoke_run_writes_only_under_build_smoke(tmp_path):
    """The issue's finding: a smoke table-ll rewrote the committed figures/ and data/results/."""
    result = kit("table-ll", PAPER_REPRO_SCALE="smoke", PAPER_REPRO_ROOT=str(tmp_path))
    assert result.returncode == 0, result.stdout + result.stderr
    written = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*") if p.is_file())
    assert "build/smoke/figures/table_ll.md" in written and "build/smoke/data/results/ll_eval.json" in written
    assert all(name.startswith("build/") for name in written), written


@pytest.mark.parametrize(("args", "message"), [
    (["table-tests", "--workers", "99999999999999999999"], "must be at most 256"),
    (["train-hl-randomised", "--boxes", "--capsule"], "boxes with capsule is not allowed"),
    (["train-hl-randomised", "--layouts", "4", "--colours"], "layouts = 4 with colours is not allowed"),
    (["train-hl-randomised", "--gaps"], "gaps without colours, or with plus_training, is not allowed"),
    (["train-hl-randomised", "--layouts", "2000000"], "is a held-out benchmark layout"),
    (["train-hl-randomised", "--seed", "3000000000"], "seed = 3000000000 is not allowed"),
])
def test_bad_option_values_are_one_line_before_any_write(tmp_path, args, message):
    """Values argparse cannot judge alone (combinations, ranges the command knows) still fail as one
    line naming the value, with nothing written."""
    result = kit(*args, PAPER_REPRO_ROOT=str(tmp_path))
    assert result.returncode == 2 and message in result.stderr, result.stderr
    assert "Traceback" not in result.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args", [["--demos", "/no/such/demos"], ["--encoder-weights", "/no/such/weights.pkl"]])
def test_train_hl_refuses_missing_sources_before_making_its_run(tmp_path, args):
    result = kit("train-hl", *args, "--no-ship", "--run-name", "missing_sources", PAPER_REPRO_ROOT=str(tmp_path))
    assert result.returncode != 0 and "/no/such/" in result.stderr and "Traceback" not in result.stderr
    assert not any(tmp_path.rglob("missing_sources*")), sorted(map(str, tmp_path.rglob("*")))
