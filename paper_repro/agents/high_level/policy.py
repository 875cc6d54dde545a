"""The trained HL policy as a plain object: ``act(observation) -> subgoal`` in the env's bounds.

Observation in, action out, the way the env and the experiments use it: the frozen trunk
makes features of the camera and sonar (unshifted view), the critic's encoder heads and the
actor's MLP make tanh(mean) in [-1, 1]^4, and :func:`to_env_action` scales that to the HL
action box [-1.9, 1.9]^3 x [-pi, pi]. ``stochastic=True`` samples instead (training).
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path
from typing import Any, Mapping

import jax
import jax.numpy as jnp
import numpy as np

from paper_repro import manifest, paths
from paper_repro.agents.high_level import checkpoint, encoder
from paper_repro.agents.high_level.encoder import SHIPPED_DIR, FeatureExtractor
from paper_repro.agents.high_level.networks import tanh_gaussian_sample
from paper_repro.agents.high_level.rlpd import build_modules
from paper_repro.config import ConfigError, HighLevelEnvConfig, RLPDConfig, from_dict

STATE_SIZE = 21
ACTION_LOW = np.array([-1.9, -1.9, -1.9, -np.pi], np.float32)
ACTION_HIGH = np.array([1.9, 1.9, 1.9, np.pi], np.float32)


def to_env_action(normalised: np.ndarray, low: np.ndarray = ACTION_LOW, high: np.ndarray = ACTION_HIGH) -> np.ndarray:
    """[-1, 1]^A (the tanh policy) -> the env's box, affinely."""
    normalised = np.clip(np.asarray(normalised, np.float32), -1.0, 1.0)
    return (low + (normalised + 1.0) * 0.5 * (high - low)).astype(np.float32)


def to_normalised(action: np.ndarray, low: np.ndarray = ACTION_LOW, high: np.ndarray = ACTION_HIGH) -> np.ndarray:
    """The env's box -> [-1, 1]^A (demo actions into the agent's action space), clipped."""
    action = np.asarray(action, np.float32)
    return np.clip(2.0 * (action - low) / (high - low) - 1.0, -1.0, 1.0).astype(np.float32)


def check_state(observation: Mapping[str, np.ndarray]) -> np.ndarray:
    if "state" not in observation:
        raise ValueError(f"observation lacks 'state'; the HL observation has camera, sonar and state; got {sorted(observation)}")
    state = np.asarray(observation["state"], np.float32)
    if state.shape[-1:] != (STATE_SIZE,):
        raise ValueError(f"observation['state'] has shape {state.shape}; expected ({STATE_SIZE},) as the HL env makes it")
    return state


@functools.partial(jax.jit, static_argnums=0)
def _act(config: RLPDConfig, params: Any, features: dict, key: jax.Array):
    """(tanh(mean), a sample) of the policy for a batch of features; compiled once per config."""
    modules = build_modules(config, 4)
    encoding = modules.encoder.apply({"params": params["encoder"]}, features)
    mean, log_std = modules.actor.apply({"params": params["actor"]}, encoding)
    return jnp.tanh(mean), tanh_gaussian_sample(key, mean, log_std)[0]


class HLPolicy:
    """Trunk features -> encoder heads -> actor -> env action."""

    def __init__(self, rlpd: RLPDConfig, extractor: FeatureExtractor, params: Mapping[str, Any],
                 stochastic: bool = False, seed: int = 0, metadata: Mapping[str, Any] | None = None):
        if rlpd.trunk != extractor.config:
            raise ConfigError(f"policy trunk {rlpd.trunk} differs from the feature extractor's {extractor.config}")
        self.config = rlpd
        self.extractor = extractor
        self.params = jax.tree_util.tree_map(jnp.asarray, dict(params))
        self.stochastic = stochastic
        self.key = jax.random.PRNGKey(seed)
        self.metadata = dict(metadata or {})

    def features(self, observation: Mapping[str, np.ndarray]) -> dict:
        """Unshifted trunk features (view 0) and the state, batched: what the heads read."""
        batched = {k: np.asarray(observation[k])[None] for k in encoder.IMAGE_KEYS}
        feats = self.extractor(batched, views=1)
        return {"camera": feats["camera"][:, 0], "sonar": feats["sonar"][:, 0], "state": check_state(observation)[None]}

    def act_normalised(self, observation: Mapping[str, np.ndarray]) -> np.ndarray:
        self.key, sub = jax.random.split(self.key)
        mean, sampled = _act(self.config, self.params, self.features(observation), sub)
        return np.asarray(sampled if self.stochastic else mean)[0]

    def act(self, observation: Mapping[str, np.ndarray], info: Any = None) -> np.ndarray:
        """The subgoal [dx, dy, dz, dpsi] for one HL observation."""
        return to_env_action(self.act_normalised(observation))

    def reset(self, *args: Any) -> None:
        """Nothing to reset: the policy has no memory beyond the sonar stack in the observation."""

    @property
    def subgoal_reference(self) -> str:
        """The HL env's subgoal frame the policy was trained in (``HighLevelEnvConfig``): "pose" for
        policies from before the frame was a choice."""
        return str(self.metadata.get("subgoal_reference", "pose"))

    def env_config(self, config: HighLevelEnvConfig = HighLevelEnvConfig()) -> HighLevelEnvConfig:
        """``config`` in the subgoal frame this policy's actions mean: every evaluation builds its env so."""
        return dataclasses.replace(config, subgoal_reference=self.subgoal_reference)


def shipped_dir() -> Path:
    return paths.shipped_data_dir() / "checkpoints" / SHIPPED_DIR


def output_dir() -> Path:
    """Where ``make train-hl`` writes the policy it ships (``data/checkpoints/hl_rlpd``)."""
    return paths.checkpoints_dir() / SHIPPED_DIR


def load_policy(folder: str | Path | None = None, stochastic: bool = False, seed: int = 0) -> HLPolicy:
    """The HL policy in ``folder`` (default: the kit's output, else the shipped one): policy.npz + encoder.npz
    (or a ``trunk.json`` naming a shared trunk: ``checkpoint.trunk_file``)."""
    candidates = [Path(folder)] if folder else [output_dir(), shipped_dir()]
    for candidate in candidates:
        if (candidate / checkpoint.POLICY_FILE).exists():
            folder = candidate
            break
    else:
        raise FileNotFoundError(f"no trained HL policy ({checkpoint.POLICY_FILE}) in {[str(c) for c in candidates]}; "
                                "train one with `make train-hl`")
    if (Path(folder) / manifest.MANIFEST).exists():  # a shipped folder (ship-hl) or a run's checkpoint
        manifest.verify(folder, checkpoint.FIX)
    header, params = checkpoint.load_policy_arrays(folder / checkpoint.POLICY_FILE)
    rlpd = rlpd_config_from(header)
    trunk_params, _ = encoder.load_trunk(checkpoint.trunk_file(folder, encoder.ENCODER_FILE), rlpd.trunk)
    trained_on, found = header.get("trunk_weights_sha"), encoder.weights_digest(trunk_params)
    if trained_on is not None and trained_on != found:
        raise checkpoint.CheckpointError(
            f"{folder / checkpoint.POLICY_FILE} was trained on trunk weights {trained_on}, but "
            f"{folder / encoder.ENCODER_FILE} holds {found} (re-pretrained?): retrain with `make train-hl --fresh` "
            "or restore the trunk it was trained with")
    extractor = FeatureExtractor(rlpd.trunk, trunk_params, views=1, pad=rlpd.drq_pad, seed=seed)
    checkpoint.check_header(header, rlpd, extractor.shapes, str(folder / checkpoint.POLICY_FILE))
    return HLPolicy(rlpd, extractor, params, stochastic=stochastic, seed=seed, metadata=header)


def rlpd_config_from(header: Mapping[str, Any]) -> RLPDConfig:
    """Rebuild the RLPDConfig a checkpoint header describes (tuples restored from JSON lists)."""
    return from_dict(RLPDConfig, header["rlpd"])
