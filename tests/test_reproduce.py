"""``reproduce`` runs what is built, reports what is not, and fails only on real failures."""

from __future__ import annotations

import pytest

from paper_repro import cli, targets
from paper_repro.experiments import reproduce
from paper_repro.experiments.reproduce import Step


def test_every_step_names_a_kit_function_and_its_issue():
    names = [step.name for step in reproduce.STEPS]
    assert len(names) == len(set(names))
    for step in reproduce.STEPS:
        module, _ = targets.split(step.target)
        assert module.startswith("paper_repro.experiments."), step
        assert step.issue > 2


def test_steps_are_commands():
    commands = cli.all_commands()
    assert all(step.name in commands for step in reproduce.STEPS)


def test_missing_steps_are_reported_and_are_not_failures(monkeypatch, capsys):
    monkeypatch.setattr(reproduce, "STEPS", (
        Step("works", "paper_repro.config:is_smoke", 2, "a function that exists"),
        Step("later", "paper_repro.experiments.not_written_yet:run", 42, "not yet"),
    ))
    reproduce.main()
    out = capsys.readouterr().out
    assert "not built yet: later (issue 42)" in out
    assert "done: works" in out
    assert "1 done, 0 failed, 1 not built yet" in out


def test_a_failing_step_fails_the_run_after_the_others(monkeypatch, capsys):
    monkeypatch.setattr(reproduce, "STEPS", (
        Step("broken", "paper_repro.config:no_such_function", 2, "raises AttributeError"),
        Step("works", "paper_repro.config:is_smoke", 2, "a function that exists"),
    ))
    with pytest.raises(SystemExit) as raised:
        reproduce.main()
    assert "broken" in str(raised.value.code)
    out = capsys.readouterr().out
    assert "done: works" in out and "1 done, 1 failed" in out


def test_unknown_step_is_rejected():
    with pytest.raises(SystemExit) as raised:
        reproduce.main(["no-such-step"])
    assert "unknown step" in str(raised.value.code)
