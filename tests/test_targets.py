"""``targets``: the one reader of "module:function" strings (commands, steps, benchmarks)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from paper_repro import targets


def test_a_target_splits_into_module_and_function():
    assert targets.split("paper_repro.experiments.table_ll:run") == ("paper_repro.experiments.table_ll", "run")


@pytest.mark.parametrize("bad", ["paper_repro.config", "paper_repro.config:", ":scale", "a:b:c", "", None])
def test_a_malformed_target_is_an_error_naming_it(bad):
    with pytest.raises(ValueError, match="is not of the form 'package.module:function'") as error:
        targets.split(bad)
    assert repr(bad) in str(error.value)


def test_module_exists_finds_files_without_importing():
    assert targets.module_exists("paper_repro.cli")
    assert targets.module_exists("paper_repro.experiments")
    assert targets.module_exists("json")
    assert not targets.module_exists("paper_repro.experiments.not_written_yet")
    probe = ("import sys; from paper_repro import targets; "
             "print(targets.exists('paper_repro.experiments.table_ll:run'), 'paper_repro.experiments.table_ll' in sys.modules)")
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert result.stdout.split() == ["True", "False"], result.stdout + result.stderr


def test_resolve_returns_the_function_and_names_a_missing_one():
    from paper_repro import config

    assert targets.resolve("paper_repro.config:scale") is config.scale
    assert targets.module_of("paper_repro.config:scale") is config
    with pytest.raises(AttributeError, match="no_such_function"):
        targets.resolve("paper_repro.config:no_such_function")
