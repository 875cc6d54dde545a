"""Issue 12: LL training survives real kills (SIGKILL, SIGINT) at any point, before the first
checkpoint and during a save included; the best policy lives in the checkpoint; one process per run."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import pytest

from paper_repro import paths, runlock
from paper_repro.agents.low_level import train

# A smoke run (400 steps, an evaluation and a checkpoint every 200) that sends ``signal`` to itself
# on the ``nth`` call of ``target``: the best policy's export (an evaluation, before any checkpoint
# on the first call) or a replay-buffer save (mid-checkpoint: the model written, state.json not).
RUN = """
import os, signal, sys
from paper_repro.agents.low_level import train

if __name__ == "__main__":
    name, target, signal_name, nth = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
    signal.signal(signal.SIGINT, signal.default_int_handler)
    calls = []
    if target == "export":
        original = train.export_policy

        def patched(*args, **kwargs):
            calls.append(1)
            if len(calls) == nth:
                os.kill(os.getpid(), getattr(signal, signal_name))
            return original(*args, **kwargs)

        train.export_policy = patched
    else:
        from stable_baselines3 import SAC
        original = SAC.save_replay_buffer

        def patched(self, *args, **kwargs):
            calls.append(1)
            if len(calls) == nth:
                os.kill(os.getpid(), getattr(signal, signal_name))
            return original(self, *args, **kwargs)

        SAC.save_replay_buffer = patched
    train.train(train.default_config(), run_name=name)
"""


@pytest.fixture
def root(tmp_path, monkeypatch):
    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))
    (tmp_path / "run_ll.py").write_text(RUN)
    return tmp_path


def killed_run(root: Path, name: str, target: str, signal_name: str, nth: int) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(root / "run_ll.py"), name, target, signal_name, str(nth)],
                          capture_output=True, text=True, env=dict(os.environ), timeout=600)


def progress_steps(run: Path) -> list[int]:
    with open(run / "progress.csv") as handle:
        return [int(float(row["env_steps"])) for row in csv.DictReader(handle)]


@pytest.mark.parametrize(("target", "signal_name", "nth", "checkpointed"), [
    ("export", "SIGKILL", 1, False),  # at the first evaluation, before any checkpoint
    ("buffer", "SIGKILL", 2, True),   # during the second save: the first checkpoint survives
    ("buffer", "SIGINT", 2, True),    # Ctrl-C during a save
])
def test_a_run_killed_at_any_point_resumes_and_finishes(root, target, signal_name, nth, checkpointed):
    name = f"ll_kill_{target}_{signal_name}"
    killed = killed_run(root, name, target, signal_name, nth)
    assert killed.returncode != 0, killed.stdout + killed.stderr
    run = paths.runs_dir() / name
    assert train.has_checkpoint(run) == checkpointed
    result = train.train(train.default_config(), run_name=name, resume=True)
    config = train.default_config()
    assert not result.interrupted and result.num_timesteps >= config.total_steps
    steps = progress_steps(run)
    assert steps == sorted(set(steps)) and steps[-1] >= config.total_steps  # no row lost, none twice
    best = result.best["env_steps"]
    saved = train.checkpoint_files(run)[0].parent / f"best_{result.num_timesteps}"
    assert (run / "best" / "policy.npz").exists() and saved.is_dir()  # the best policy is in the checkpoint
    assert best in steps


def test_a_second_process_on_the_same_run_is_refused(root):
    name = "ll_locked"
    with runlock.hold(paths.run_dir(name)):
        with pytest.raises(runlock.RunLockedError, match="another process"):
            train.train(train.default_config(), run_name=name)


def test_resuming_a_run_that_never_started_is_a_clear_error(root):
    with pytest.raises(SystemExit, match="nothing to resume"):
        train.train(train.default_config(), run_name="ll_never", resume=True)


def test_a_damaged_checkpoint_is_refused_by_name(root):
    name = "ll_damaged"
    killed = killed_run(root, name, "buffer", "SIGKILL", 2)  # leaves the first checkpoint
    assert killed.returncode != 0
    run = paths.runs_dir() / name
    model_file, _ = train.checkpoint_files(run)
    model_file.write_bytes(model_file.read_bytes()[:100])  # truncated
    with pytest.raises(SystemExit, match=r"model_\d+\.zip is missing or damaged"):
        train.train(train.default_config(), run_name=name, resume=True)
