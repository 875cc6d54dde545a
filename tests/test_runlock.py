"""Issue 12: one process per training run (the finding: two runs of one name interleaved a CSV)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest

from paper_repro import paths, runlock
from paper_repro.agents.high_level import train as train_lib
from paper_repro.config import HLTrainConfig

HOLD = "import sys, time\nfrom paper_repro import runlock\nwith runlock.hold(sys.argv[1]):\n    print('held', flush=True)\n    time.sleep(600)\n"


def test_a_second_holder_is_refused_naming_the_first(tmp_path):
    run = tmp_path / "runs" / "hl_seed0"
    with runlock.hold(run):
        with pytest.raises(runlock.RunLockedError, match=rf"another process is training this run .*{os.getpid()}"):
            with runlock.hold(run):
                pass
    with runlock.hold(run):  # released on exit
        pass


def test_a_killed_holder_leaves_no_stale_lock(tmp_path):
    run = tmp_path / "hl_seed0"
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(run)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(runlock.RunLockedError, match=str(holder.pid)):
            with runlock.hold(run):
                pass
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
    with runlock.hold(run):  # the kernel dropped the dead process's lock
        pass


def test_train_hl_refuses_a_run_that_is_being_trained_before_any_work(tmp_path, monkeypatch):
    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))
    config = HLTrainConfig.for_scale(run_name="hl_locked")
    run = paths.run_dir(config.run_name)
    with runlock.hold(run):
        with pytest.raises(runlock.RunLockedError, match="hl_locked"):
            train_lib.train(config, progress=False, allow_random_trunk=True)
    assert list(run.iterdir()) == []  # nothing written into the run
