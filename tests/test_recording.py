"""Rerun recordings of episodes are written as .rrd files."""

import numpy as np

import paper_repro  # noqa: F401
from paper_repro import scenario
from paper_repro.report.recording import EpisodeRecording


def test_episode_recording_writes_an_rrd_file(tmp_path):
    recording = EpisodeRecording("unit", scenario.TRAINING, path=tmp_path / "unit.rrd")
    for step in range(3):
        recording.log_step(0.5 * step, np.array([step, 0.0, 2.0, 0.0, 0.0, 0.2 * step]),
                           camera=np.zeros((84, 84, 3), np.uint8), sonar=np.zeros((100, 100, 3), np.float32),
                           goal=np.array([15.0, 0.0, 2.0]), scalars={"reward": -1.0})
    path = recording.close()
    data = path.read_bytes()
    assert data[:4] == b"RRF2"  # rerun's file magic
    small = EpisodeRecording("empty", None, path=tmp_path / "empty.rrd").close()
    assert len(data) > len(small.read_bytes())  # the steps were written
