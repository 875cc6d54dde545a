"""Parallel evaluation: the same records for 1 and 2 workers, spec order, clear errors."""

from __future__ import annotations

import dataclasses
import os
import random
import time

import numpy as np
import pytest

from paper_repro import cli
from paper_repro.experiments import parallel


@dataclasses.dataclass(frozen=True)
class Spec:
    name: str
    seed: int
    fail: str | None = None  # "raise" | "die"


class Counter:
    """A worker state that remembers how many episodes it ran (it must not leak into the results)."""

    def __init__(self, offset: int):
        self.offset, self.ran = offset, 0


def draw(state: Counter, spec: Spec) -> dict:
    """A toy episode: draws from the globally seeded generators, slower for early specs."""
    state.ran += 1
    if spec.fail == "raise":
        raise ValueError(f"bad goal in {spec.name}")
    if spec.fail == "die":
        os._exit(3)
    time.sleep(0.05 * (spec.seed % 3))
    return {"name": spec.name, "value": float(np.random.random()) + random.random() + state.offset}


SPECS = [Spec(f"episode {k}", 100 + k) for k in range(6)]


def test_workers_give_the_serial_records_in_spec_order():
    serial = parallel.run_episodes(draw, SPECS, Counter, (1,), workers=1, progress=False)
    assert [r["name"] for r in serial] == [s.name for s in SPECS]
    assert parallel.run_episodes(draw, SPECS, Counter, (1,), workers=2, progress=False) == serial
    reversed_order = parallel.run_episodes(draw, SPECS[::-1], Counter, (1,), workers=1, progress=False)
    assert reversed_order[::-1] == serial  # an episode depends on its seed, not on the episodes before it


def test_an_episode_that_raises_is_named():
    specs = [*SPECS[:2], Spec("the bad one", 7, fail="raise")]
    for workers in (1, 2):
        with pytest.raises(parallel.EpisodeError, match="episode the bad one failed") as error:
            parallel.run_episodes(draw, specs, Counter, (0,), workers=workers, progress=False,
                                  name=lambda s: s.name)
        assert "bad goal in the bad one" in str(error.value)


def test_a_worker_that_dies_names_its_episode():
    specs = [Spec("the crash", 5, fail="die")]
    with pytest.raises(parallel.EpisodeError, match="worker process died.*the crash"):
        parallel.run_episodes(draw, specs + SPECS[:1], Counter, (0,), workers=2, progress=False,
                              name=lambda s: s.name)


def broken_setup(offset: int) -> Counter:
    raise OSError("no env today")


def test_a_setup_that_fails_is_reported_with_the_episode():
    with pytest.raises(parallel.EpisodeError, match="episode episode [01] failed") as error:
        parallel.run_episodes(draw, SPECS[:2], broken_setup, (0,), workers=2, progress=False, name=lambda s: s.name)
    assert "broken_setup failed" in str(error.value) and "no env today" in str(error.value)
    assert parallel.run_episodes(draw, SPECS[:2], Counter, (0,), workers=2, progress=False)  # the pool still works


def test_bad_worker_counts_and_seedless_specs_fail_before_any_work():
    for bad in (0, -2, 1.5, True, "2"):
        with pytest.raises(ValueError, match=f"workers = {bad!r}"):
            parallel.check_workers(bad)
    assert parallel.check_workers(None) == parallel.default_workers() >= 1
    with pytest.raises(ValueError, match="no integer 'seed'"):
        parallel.run_episodes(draw, [{"name": "x"}], Counter, (0,), progress=False)


@pytest.mark.parametrize("value", ["0", "-1", "two"])
def test_the_cli_refuses_a_bad_workers_value_by_name(value, capsys):
    with pytest.raises(SystemExit) as stop:
        cli.main(["table-tests", "--workers", value])
    assert stop.value.code == 2
    assert f"'{value}'" in capsys.readouterr().err


def test_every_evaluation_command_takes_workers():
    commands = cli.all_commands()
    for name in ("table-tests", "table-noise", "table-fog", "table-trajectory", "table-ll", "expert-success",
                 "table-currents", "table-vehicles", "table-smoothness", "reproduce", "reproduce-check"):
        flags = [flag for flags, _ in commands[name].options for flag in flags]
        assert "--workers" in flags, name


# ---------------------------------------------------------------- the kit's evaluations, smoke scale


def _same(serial, parallel_records):
    as_dicts = [r.as_dict() if hasattr(r, "as_dict") else r for r in serial]
    assert as_dicts == [r.as_dict() if hasattr(r, "as_dict") else r for r in parallel_records]  # every field


def test_hl_evaluation_records_are_the_same_with_1_and_2_workers():
    from paper_repro.experiments import success_tables

    episodes = {"near_cube": 2, "behind_cone": 1}
    serial = success_tables.evaluate_episodes(episodes, noise="paper", workers=1, current=(0.0, 0.2, 0.0))
    _same(serial, success_tables.evaluate_episodes(episodes, noise="paper", workers=2, current=(0.0, 0.2, 0.0)))
    assert [(r.goal_area, r.index, r.seed) for r in serial] == [("near_cube", 0, 70_000), ("near_cube", 1, 70_001),
                                                                ("behind_cone", 0, 71_000)]


def test_ll_evaluation_and_tracking_records_are_the_same_with_1_and_2_workers():
    from paper_repro.experiments import table_ll, table_ll_tracking

    _same(table_ll.evaluate_checkpoint(workers=1), table_ll.evaluate_checkpoint(workers=2))
    serial = table_ll_tracking.measure(controllers=("pd",), workers=1)
    assert serial == table_ll_tracking.measure(controllers=("pd",), workers=2)


class _Asked(Exception):
    """Raised by the stand-in for run_episodes: carries the workers an evaluation asked for."""


@pytest.mark.parametrize("step", ["table-ll", "table-trajectory", "table-tests", "table-noise", "table-fog",
                                  "table-currents", "table-vehicles"])
def test_every_parallel_step_hands_its_workers_to_the_pool(step, tmp_path, monkeypatch):
    from paper_repro import paths
    from paper_repro.experiments import reproduce, table_vehicles

    def asked(*args, workers=1, **kwargs):
        raise _Asked(workers)

    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))
    monkeypatch.setattr(parallel, "run_episodes", asked)
    monkeypatch.setattr(table_vehicles, "step_response", lambda *args: {"terminal": 1.0, "rise_time_s": 1.0})
    monkeypatch.setattr(table_vehicles, "roll_settling_time", lambda *args: 1.0)
    (chosen,) = [s for s in reproduce.STEPS if s.name == step]
    assert chosen.parallel
    with pytest.raises(_Asked) as error:
        reproduce.run_step(chosen, workers=3)
    assert error.value.args == (3,)
