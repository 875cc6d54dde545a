"""Issue 12: HL training survives real kills (SIGKILL, SIGINT) at any point, saves included;
checkpoints are verified folders; nothing is shipped while training; bad weights are refused."""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from paper_repro import manifest, paths
from paper_repro.agents.high_level import checkpoint, encoder, ship
from paper_repro.agents.high_level import policy as policy_lib
from paper_repro.agents.high_level import train as train_lib
from paper_repro.validate import DataError
from test_high_level_agent import TINY_TRUNK, write_demos

# One tiny run: 3-step episodes, an evaluation and a checkpoint every 3 env steps, 6 in all, so
# the run saves twice (at 3 and at 6). ``kill`` sends ``signal`` to the process itself on the
# ``nth`` call of ``target`` (a save of the replay buffer: mid-checkpoint, the agent written).
RUN = """
import dataclasses, os, signal, sys
from paper_repro.agents.high_level import buffers, train as train_lib
from paper_repro.config import HighLevelEnvConfig, HLTrainConfig
from test_high_level_agent import TINY

def config(name, total=6):
    env = dataclasses.replace(HighLevelEnvConfig(), max_episode_steps=3)
    return HLTrainConfig(agent=dataclasses.replace(TINY, utd=2, batch_size=4), env=env, controller="pd",
                         total_env_steps=total, learning_starts=2, buffer_capacity=100, eval_every=3,
                         eval_episodes_per_area=1, checkpoint_every=3, demo_batch=4, run_name=name)

if __name__ == "__main__":
    name, demos, signal_name, nth = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
    signal.signal(signal.SIGINT, signal.default_int_handler)  # Ctrl-C as in a terminal, even if started ignored
    original, calls = buffers.FeatureBuffer.save, []

    def save(self, folder):
        if "online_buffer" in str(folder):
            calls.append(folder)
            if len(calls) == nth:
                os.kill(os.getpid(), getattr(signal, signal_name))
        return original(self, folder)

    buffers.FeatureBuffer.save = save
    train_lib.train(config(name), demo_path=demos, progress=False, allow_random_trunk=True, ship=False)
"""


@pytest.fixture
def root(tmp_path, monkeypatch):
    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))
    (tmp_path / "run_hl.py").write_text(RUN)
    write_demos(tmp_path / "demos")
    return tmp_path


def killed_run(root: Path, name: str, signal_name: str, nth: int) -> subprocess.CompletedProcess:
    tests = str(Path(__file__).parent)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([tests, os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, str(root / "run_hl.py"), name, str(root / "demos"), signal_name, str(nth)],
                          capture_output=True, text=True, env=env, timeout=600)


def resume(root: Path, name: str, **kwargs) -> dict:
    sys.path.insert(0, str(root))
    try:
        import run_hl
    finally:
        sys.path.remove(str(root))
    return train_lib.train(run_hl.config(name), demo_path=root / "demos", progress=False,
                           allow_random_trunk=True, **kwargs)


def progress_steps(run: Path) -> list[int]:
    with open(run / "progress.csv") as handle:
        return [int(float(row["env_steps"])) for row in csv.DictReader(handle)]


@pytest.mark.parametrize(("signal_name", "nth", "left"), [
    ("SIGKILL", 2, 3),     # killed during the second save: the first checkpoint (3 steps) survives
    ("SIGKILL", 1, None),  # killed during the first save, after an evaluation: nothing to resume yet
    ("SIGINT", 2, 3),      # Ctrl-C during a save: the half-built folder is discarded
])
def test_a_run_killed_at_any_point_resumes_and_finishes(root, monkeypatch, signal_name, nth, left):
    name = f"hl_kill_{signal_name}_{nth}"
    killed = killed_run(root, name, signal_name, nth)
    assert killed.returncode != 0, killed.stdout + killed.stderr
    run = paths.runs_dir() / name
    saved = train_lib.load_checkpoint(run)  # whatever the kill left verifies, or there is none
    assert (saved is None) == (left is None) and (saved is None or saved["step"] == left)
    shipped = policy_lib.output_dir()
    evaluate = train_lib.evaluation.evaluate

    def evaluate_checking_nothing_is_shipped(*args, **kwargs):
        assert not shipped.exists(), "a policy was shipped while training"
        return evaluate(*args, **kwargs)

    monkeypatch.setattr(train_lib.evaluation, "evaluate", evaluate_checking_nothing_is_shipped)
    summary = resume(root, name, ship=True)
    assert summary["env_steps"] == 6 and summary["stop_reason"] == "total_env_steps"
    assert progress_steps(run) == [3, 6]  # no row lost, none twice
    assert manifest.load_verified(run / train_lib.CHECKPOINT_DIR, "")["step"] == 6
    assert not list(run.glob(".tmp-*"))  # no half-built checkpoint left behind
    # Shipped once, at the end, as a verified folder that loads.
    assert (shipped / manifest.MANIFEST).exists() and policy_lib.load_policy(shipped) is not None


def test_ship_is_atomic_and_a_corrupt_checkpoint_is_refused_by_name(root, tmp_path, monkeypatch):
    name = "hl_ship"
    resume(root, name, ship=False)
    run = paths.runs_dir() / name
    target = tmp_path / "hl_rlpd"
    target.mkdir()
    (target / "policy.npz").write_bytes(b"old policy")
    write_manifest = manifest.write_manifest

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt  # as if interrupted mid-ship

    monkeypatch.setattr(manifest, "write_manifest", interrupted)
    with pytest.raises(KeyboardInterrupt):
        ship.ship(run, target)
    assert (target / "policy.npz").read_bytes() == b"old policy" and not list(tmp_path.glob(".tmp-*"))
    monkeypatch.setattr(manifest, "write_manifest", write_manifest)
    ship.ship(run, target)
    assert policy_lib.load_policy(target).metadata["env_steps"] in (3, 6)
    # A checkpoint truncated after its save: resume and ship refuse it, naming the file.
    agent = run / train_lib.CHECKPOINT_DIR / checkpoint.AGENT_FILE
    agent.write_bytes(agent.read_bytes()[:100])
    with pytest.raises(DataError, match=r"agent\.npz: does not match the checkpoint's manifest.*--fresh"):
        resume(root, name, ship=False)
    before = (target / checkpoint.POLICY_FILE).read_bytes()
    with pytest.raises(DataError, match=r"agent\.npz"):
        ship.ship(run, target)
    assert (target / checkpoint.POLICY_FILE).read_bytes() == before


def test_a_legacy_run_layout_is_refused_with_what_to_do(tmp_path):
    (tmp_path / checkpoint.AGENT_FILE).write_bytes(b"")
    with pytest.raises(checkpoint.CheckpointError, match="older kit layout.*--fresh"):
        train_lib.load_checkpoint(tmp_path)


# ---------------------------------------------------------------------- weight files


def test_a_truncated_encoder_names_the_file(tmp_path):
    path = encoder.save_trunk(tmp_path / "encoder.npz", encoder.init_trunk_params(TINY_TRUNK), TINY_TRUNK)
    path.write_bytes(path.read_bytes()[:300])
    with pytest.raises(encoder.EncoderError, match=r"encoder\.npz: not a readable \.npz.*truncated"):
        encoder.load_trunk(path, TINY_TRUNK)


def test_nan_weights_are_refused_by_name(tmp_path):
    params = encoder.init_trunk_params(TINY_TRUNK)
    flat = encoder.flatten(params)
    first = sorted(flat)[0]
    flat[first] = np.full_like(np.asarray(flat[first]), np.nan)
    path = encoder.save_trunk(tmp_path / "encoder.npz", encoder.unflatten(flat), TINY_TRUNK)
    with pytest.raises(encoder.EncoderError, match=rf"encoder\.npz: array '{first}' holds \d+ NaN/inf"):
        encoder.load_trunk(path, TINY_TRUNK)


def test_nan_ll_policy_weights_are_refused_by_name(tmp_path):
    from paper_repro.control import learned

    hidden = [(np.ones((4, 39), np.float32), np.zeros(4, np.float32))]
    head = (np.full((4, 4), np.inf, np.float32), np.zeros(4, np.float32))
    path = learned.save_policy(tmp_path / "policy.npz", hidden, head, {})
    with pytest.raises(learned.CheckpointError, match=r"policy\.npz: array 'head_weight' holds 16 NaN/inf"):
        learned.load_controller(path)
    assert isinstance(learned.CheckpointError("x"), DataError)  # printed by the CLI as one line



def test_a_garbage_run_config_is_refused_by_name(root):
    run = paths.run_dir("hl_garbage_config")
    (run / "config.json").write_text('{"config": {"seed": 1')  # truncated
    with pytest.raises(DataError, match=r"config\.json: not valid JSON.*--fresh"):
        resume(root, "hl_garbage_config", ship=False)


def test_ship_keeps_the_pretraining_report_when_only_the_trunk_metadata_differs(tmp_path):
    """Same weights, metadata naming another path (or lacking a digest): still the same trunk."""
    from paper_repro.agents.high_level.ship import weights_sha

    weights = {"conv": np.arange(6, dtype=np.float32)}
    np.savez(tmp_path / "a.npz", __metadata__=np.array('{"path": "/one/place"}'), **weights)
    np.savez(tmp_path / "b.npz", __metadata__=np.array('{"path": "/another", "weights_sha": "x"}'), **weights)
    np.savez(tmp_path / "c.npz", __metadata__=np.array('{"path": "/one/place"}'), conv=np.ones(6, np.float32))
    assert weights_sha(tmp_path / "a.npz") == weights_sha(tmp_path / "b.npz")
    assert weights_sha(tmp_path / "a.npz") != weights_sha(tmp_path / "c.npz")


def test_checkpoint_counters_round_trip_and_a_foreign_state_file_is_refused(tmp_path):
    from paper_repro.config import HLTrainConfig

    counters = train_lib.Counters.start(HLTrainConfig())
    counters.env_steps, counters.recent_returns, counters.first_target = 7, [1.5], {"env_steps": 7}
    rngs = {"rng": {"state": 1}, "extractor_rng": {"state": 2}}
    path = tmp_path / train_lib.STATE_FILE
    path.write_text(json.dumps({**dataclasses.asdict(counters), **rngs}))
    assert train_lib.read_state(path) == (counters, rngs)
    path.write_text(json.dumps({**dataclasses.asdict(counters), "surprise": 1, **rngs}))
    with pytest.raises(checkpoint.CheckpointError, match=f"{path}.*surprise.*--fresh"):
        train_lib.read_state(path)


def test_a_policy_folder_can_name_a_shared_trunk_and_a_changed_trunk_is_refused(root, tmp_path):
    """The sweep ships per-seed policies with a trunk.json naming the one shared trunk (not a copy)."""
    name = "hl_shared_trunk"
    resume(root, name, ship=False)
    run_policy = paths.runs_dir() / name / train_lib.CHECKPOINT_DIR
    own = policy_lib.load_policy(run_policy)
    trunk = root / "data" / "checkpoints" / "shared" / encoder.ENCODER_FILE
    trunk.parent.mkdir(parents=True)
    trunk.write_bytes((run_policy / encoder.ENCODER_FILE).read_bytes())
    folder = tmp_path / "seed_policy"
    folder.mkdir()
    (folder / checkpoint.POLICY_FILE).write_bytes((run_policy / checkpoint.POLICY_FILE).read_bytes())
    (folder / checkpoint.SHARED_TRUNK_FILE).write_text(json.dumps(
        {"trunk": "checkpoints/shared/encoder.npz", "sha256": manifest.sha256(trunk)}))
    assert checkpoint.trunk_file(folder, encoder.ENCODER_FILE) == trunk
    shared = policy_lib.load_policy(folder)
    observation = {"camera": np.full((84, 84, 3), 90, np.uint8), "sonar": np.full((100, 100, 3), 0.2, np.float32),
                   "state": np.linspace(-1, 1, 21).astype(np.float32)}
    np.testing.assert_array_equal(shared.act(observation), own.act(observation))
    trunk.write_bytes(trunk.read_bytes()[:-8] + b"\0" * 8)  # the shared trunk changed after shipping
    with pytest.raises(checkpoint.CheckpointError, match=r"trunk\.json: the trunk at .* is not the one"):
        policy_lib.load_policy(folder)
    trunk.unlink()
    with pytest.raises(checkpoint.CheckpointError, match="names the trunk checkpoints/shared/encoder.npz"):
        policy_lib.load_policy(folder)
