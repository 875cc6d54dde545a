"""Issue 15: HL training as SERL does it (``mode="actor_learner"``): an actor process beside the
learner, at most one update per env step, resumable after a SIGKILL like the sequential trainer,
and no actor left stepping when its learner is killed."""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from paper_repro import manifest, paths
from paper_repro.agents.high_level import actor_learner
from paper_repro.agents.high_level import policy as policy_lib
from paper_repro.agents.high_level import train as train_lib
from paper_repro.config import ConfigError, HLTrainConfig
from test_high_level_agent import write_demos

# The tiny run of test_hl_checkpoints (3-step episodes, an evaluation and a checkpoint every 3
# env steps, 6 in all) in actor/learner mode. The learner SIGKILLs itself during its second save
# of the online buffer, after writing its actor's pid where the test can see it.
RUN = """
import dataclasses, os, signal, sys
from pathlib import Path
from paper_repro.agents.high_level import actor_learner, buffers, train as train_lib
from paper_repro.config import HighLevelEnvConfig, HLTrainConfig
from test_high_level_agent import TINY

def config(name, total=6):
    env = dataclasses.replace(HighLevelEnvConfig(), max_episode_steps=3)
    return HLTrainConfig(agent=dataclasses.replace(TINY, utd=2, batch_size=4), env=env, controller="pd",
                         total_env_steps=total, learning_starts=2, buffer_capacity=100, eval_every=3,
                         eval_episodes_per_area=1, checkpoint_every=3, demo_batch=4, run_name=name,
                         mode="actor_learner", param_push_interval=2, actor_lead_limit=2)

if __name__ == "__main__":
    name, demos, nth = sys.argv[1], sys.argv[2], int(sys.argv[3])
    original_save, original_enter, calls = buffers.FeatureBuffer.save, actor_learner.ActorProcess.__enter__, []

    def save(self, folder):
        if "online_buffer" in str(folder):
            calls.append(folder)
            if len(calls) == nth:
                os.kill(os.getpid(), signal.SIGKILL)
        return original_save(self, folder)

    def enter(self):
        started = original_enter(self)
        (Path(demos).parent / "actor.pid").write_text(str(self.process.pid))
        return started

    buffers.FeatureBuffer.save, actor_learner.ActorProcess.__enter__ = save, enter
    train_lib.train(config(name), demo_path=demos, progress=False, allow_random_trunk=True, ship=False)
"""


@pytest.fixture
def root(tmp_path, monkeypatch):
    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))
    (tmp_path / "run_hl_al.py").write_text(RUN)
    write_demos(tmp_path / "demos")
    return tmp_path


def gone(pid: int) -> bool:
    """Whether process ``pid`` has exited (a zombie awaiting its reaper counts as exited)."""
    try:
        state = Path(f"/proc/{pid}/status").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return True
    return "\nState:\tZ" in state


def rows(run: Path) -> list[dict]:
    with open(run / "progress.csv") as handle:
        return list(csv.DictReader(handle))


def test_a_killed_actor_learner_run_leaves_no_actor_and_resumes_within_the_utd_bound(root):
    name = "hl_al_kill"
    tests = str(Path(__file__).parent)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([tests, os.environ.get("PYTHONPATH", "")]))
    killed = subprocess.run([sys.executable, str(root / "run_hl_al.py"), name, str(root / "demos"), "2"],
                            capture_output=True, text=True, env=env, timeout=900)
    assert killed.returncode == -signal.SIGKILL, killed.stdout + killed.stderr
    # The orphaned actor notices its learner is gone and exits (it checks once a second).
    pid = int((root / "actor.pid").read_text())
    deadline = time.monotonic() + 120
    while not gone(pid) and time.monotonic() < deadline:
        time.sleep(0.5)
    assert gone(pid), f"the actor process {pid} outlived its killed learner"
    run = paths.runs_dir() / name
    saved = train_lib.load_checkpoint(run)  # killed during the second save: the first one (3 steps) is left
    assert saved is not None and saved["step"] == 3
    state = json.loads((run / train_lib.CHECKPOINT_DIR / train_lib.STATE_FILE).read_text())
    assert state["env_steps"] == 3 and set(train_lib.RNG_KEYS) <= set(state)  # the actor's rng is saved too

    sys.path.insert(0, str(root))
    try:
        import run_hl_al
    finally:
        sys.path.remove(str(root))
    config = run_hl_al.config(name)
    summary = train_lib.train(config, demo_path=root / "demos", progress=False, allow_random_trunk=True, ship=False)
    assert summary["mode"] == "actor_learner" and summary["stop_reason"] == "total_env_steps"
    assert summary["env_steps"] == 6 and summary["episodes"] == 2
    assert [int(r["env_steps"]) for r in rows(run)] == [3, 6]  # no row lost, none twice
    # Never more than one update per env step from learning_starts, as the sequential trainer.
    for row in rows(run):
        assert 0 <= int(row["updates"]) <= actor_learner.allowed_updates(config, int(row["env_steps"]))
    assert 1 <= summary["updates"] <= actor_learner.allowed_updates(config, summary["env_steps"])
    assert manifest.load_verified(run / train_lib.CHECKPOINT_DIR, "")["step"] == 6
    assert not list(run.glob(".tmp-*"))
    # The best evaluated policy (the actor's parameters, sent back with its records) loads and acts.
    assert policy_lib.load_policy(run / train_lib.CHECKPOINT_DIR) is not None
    # A bigger budget continues the run in the same mode; another mode is another configuration.
    longer = train_lib.train(dataclasses.replace(config, total_env_steps=9), demo_path=root / "demos",
                             progress=False, allow_random_trunk=True, ship=False)
    assert longer["env_steps"] == 9 and longer["updates"] >= summary["updates"]
    with pytest.raises(ConfigError, match="mode"):
        train_lib.train(dataclasses.replace(config, mode="sequential"), demo_path=root / "demos", progress=False,
                        allow_random_trunk=True, ship=False)


def test_the_actor_learner_fields_leave_a_sequential_runs_hash_alone():
    sequential = HLTrainConfig()
    assert train_lib.run_hash(sequential) == train_lib.run_hash(
        dataclasses.replace(sequential, param_push_interval=3, actor_lead_limit=0))
    concurrent = dataclasses.replace(sequential, mode="actor_learner")
    assert train_lib.run_hash(concurrent) != train_lib.run_hash(sequential)
    assert train_lib.run_hash(concurrent) != train_lib.run_hash(dataclasses.replace(concurrent, param_push_interval=3))


@pytest.mark.parametrize(("field", "value", "message"), [
    ("mode", "async", "allowed: 'sequential', 'actor_learner'"),
    ("param_push_interval", 0, "param_push_interval"),
    ("actor_lead_limit", -1, "actor_lead_limit"),
])
def test_bad_actor_learner_settings_are_refused_by_name(field, value, message):
    with pytest.raises(ConfigError, match=message):
        HLTrainConfig(**{field: value})


def test_an_env_passed_to_the_actor_learner_mode_is_refused_before_any_work(tmp_path, monkeypatch):
    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))
    with pytest.raises(ConfigError, match="actor process"):
        train_lib.train(HLTrainConfig(mode="actor_learner", run_name="refused"), env=object())
    assert not (paths.runs_dir() / "refused" / "config.json").exists()


def test_the_utd_bound_counts_one_update_per_env_step_from_learning_starts():
    config = HLTrainConfig(learning_starts=500)
    assert [actor_learner.allowed_updates(config, n) for n in (0, 499, 500, 501, 16_000)] == [0, 0, 1, 2, 15_501]


def test_train_hl_passes_mode_run_name_and_no_ship_to_the_trainer(monkeypatch, capsys):
    seen = {}

    def train(config, **options):
        seen.update(config=config, **options)
        return {"first_target": None, "success_target": 0.95, "mode": config.mode, "stop_reason": "total_env_steps",
                "env_steps": 0, "updates": 0, "wall_clock_s": 0.0, "best_eval_success_rate": 0.0, "run": "x"}

    monkeypatch.setattr(train_lib, "train", train)
    train_lib.main(mode="actor_learner", run_name="hl_rlpd_actor_learner", no_ship=True)
    assert seen["config"].mode == "actor_learner" and seen["config"].run_name == "hl_rlpd_actor_learner"
    assert seen["ship"] is False and "(actor_learner)" in capsys.readouterr().out
    train_lib.main()
    assert seen["config"].mode == "sequential" and seen["ship"] is None  # the default: ship at paper scale
