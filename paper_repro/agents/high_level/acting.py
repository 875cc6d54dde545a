"""What one HL env step hands the agent: a frame's cached trunk features, the batch it acts on,
and the evaluation recorder; shared by the sequential trainer and the actor process, which must
see frames exactly alike."""

from __future__ import annotations

import numpy as np

from paper_repro.agents.high_level import encoder
from paper_repro.agents.high_level.evaluate import EpisodeRecorder


def features_of(extractor: encoder.FeatureExtractor, obs: dict) -> dict:
    """One observation's trunk features (camera, sonar) beside its state vector, as the buffers store them."""
    feats = extractor({"camera": obs["camera"][None], "sonar": obs["sonar"][None]})
    return {"camera": feats["camera"][0], "sonar": feats["sonar"][0], "state": np.asarray(obs["state"], np.float32)}


def acting_batch(features: dict) -> dict:
    """A batch of one for the agent to act on: the first augmentation view of each image feature."""
    return {"camera": features["camera"][None, 0], "sonar": features["sonar"][None, 0], "state": features["state"][None]}


def evaluation_recorder(scenario, index: int):
    """``evaluate()``'s ``record``: a rerun recording of the first episode per area of evaluation ``index``."""
    return lambda area, i: EpisodeRecorder(f"hl_train_eval{index:03d}_{area}", scenario) if i == 0 else None
