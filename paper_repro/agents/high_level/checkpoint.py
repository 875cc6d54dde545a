"""Saving and loading the HL agent (full state, for resume) and the HL policy (what ships).

An agent checkpoint holds every array of :class:`RLPDAgent` (parameters, target parameters,
Adam states, temperature, rng, update count) in float32 plus a JSON header with the agent's
configuration and its hash, the trunk's hash and the feature shapes. Loading compares them
with what the caller expects and refuses a checkpoint from another configuration, naming
what differs, instead of failing later with a shape error (or not at all).

A policy file holds only what acting needs, the critic's encoder heads and the actor, in
float16 (a few hundred kB for the CPU preset); the frozen trunk ships beside it
(``encoder.npz``).

Files are written atomically; reading one that is truncated, garbage or holds NaN/inf weights
raises :class:`CheckpointError` naming the file. A training run's checkpoint folder (these
files plus the buffer and counters) is built and verified by ``paper_repro.manifest``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping

import flax.serialization
import jax
import jax.numpy as jnp
import numpy as np

from paper_repro import atomic, manifest, paths
from paper_repro import config as config_lib
from paper_repro.agents.high_level.encoder import config_hash, flatten, unflatten
from paper_repro.agents.high_level.rlpd import RLPDAgent
from paper_repro.config import RLPDConfig
from paper_repro.validate import DataError, read_json, read_npz

AGENT_FILE = "agent.npz"
POLICY_FILE = "policy.npz"


class CheckpointError(DataError):
    """A checkpoint that is unreadable or does not belong to the configuration it is loaded into."""

SHARED_TRUNK_FILE = "trunk.json"  # in a policy folder without encoder.npz: the shared trunk it was trained on

FIX = "retrain with `make train-hl` (--fresh for a new run) or restore the shipped policy with git checkout"
CHECKPOINT_DIR = "checkpoint"  # a training run's last checkpoint folder, inside the run folder
RESUME_FIX = "pass --fresh to start the run over (or use another run name)"


def load_checkpoint(run: Path) -> dict[str, Any] | None:
    """A training run's last checkpoint, verified against its manifest (None before the first one).

    Here rather than in ``train`` so that ``ship`` reads a run without importing the trainer,
    which imports ``ship`` once a run has finished."""
    if (run / AGENT_FILE).exists() and not (run / CHECKPOINT_DIR).exists():
        raise CheckpointError(f"{run} is a run of an older kit layout (agent.npz beside config.json, "
                              f"no {CHECKPOINT_DIR}/ folder); {RESUME_FIX}")
    return manifest.load_verified(run / CHECKPOINT_DIR, RESUME_FIX)


def trunk_file(folder: str | Path, encoder_file: str) -> Path:
    """The frozen trunk a policy folder uses: its own ``encoder_file``, or the shared trunk that its
    ``trunk.json`` names (a path below ``data/`` and its sha256; the sweep's per-seed policies
    reference the one trunk instead of copying 19.7 MB per seed)."""
    folder = Path(folder)
    own = folder / encoder_file
    reference = folder / SHARED_TRUNK_FILE
    if own.exists() or not reference.exists():
        return own
    named = read_json(reference, {"trunk": str, "sha256": str}, fix=FIX)
    trunk = paths.shipped(named["trunk"])
    if not trunk.is_file():
        raise CheckpointError(f"{reference} names the trunk {named['trunk']}, which is not at {trunk}; "
                              "restore it with git checkout")
    if manifest.sha256(trunk) != named["sha256"]:
        raise CheckpointError(f"{reference}: the trunk at {trunk} is not the one this policy was trained on "
                              f"(sha256 {named['sha256'][:12]}...); restore that trunk or retrain the policy")
    return trunk


def _header(config: RLPDConfig, feature_shapes: Mapping[str, tuple[int, ...]], **extra: Any) -> dict:
    return {"rlpd": config_lib.describe(config), "config_hash": config_hash(config),
            "trunk_hash": config_hash(config.trunk),
            "feature_shapes": {k: list(v) for k, v in feature_shapes.items()}, **extra}


def _write(path: Path, header: dict, arrays: Mapping[str, np.ndarray]) -> Path:
    with atomic.replacing(path) as temporary, open(temporary, "wb") as handle:
        np.savez(handle, __header__=np.array(json.dumps(header, default=str)), **arrays)
    return path


def _read(path: Path) -> tuple[dict, dict]:
    if not path.exists():
        raise FileNotFoundError(f"no checkpoint at {path}")
    try:
        arrays = read_npz(path, FIX)
        header = json.loads(str(arrays.pop("__header__")))
    except DataError as error:
        raise CheckpointError(str(error)) from None
    except (KeyError, json.JSONDecodeError):
        raise CheckpointError(f"{path}: no readable checkpoint header; {FIX}") from None
    return header, arrays


def check_header(header: dict, config: RLPDConfig, feature_shapes: Mapping[str, tuple[int, ...]], where: str) -> None:
    """Refuse a checkpoint whose agent configuration or features differ from the expected ones."""
    if header.get("config_hash") != config_hash(config):
        saved, wanted = header.get("rlpd", {}), json.loads(json.dumps(config_lib.describe(config), default=str))
        diff = sorted(k for k in set(saved) | set(wanted) if saved.get(k) != wanted.get(k))
        raise CheckpointError(
            f"{where} was saved with another agent configuration (hash {header.get('config_hash')} vs "
            f"{config_hash(config)}); differing fields: "
            + ", ".join(f"{k}: saved {saved.get(k)!r}, expected {wanted.get(k)!r}" for k in diff))
    saved_shapes = {k: tuple(v) for k, v in header.get("feature_shapes", {}).items()}
    wanted_shapes = {k: tuple(v) for k, v in feature_shapes.items()}
    if saved_shapes != wanted_shapes:
        raise CheckpointError(f"{where} was saved for trunk features {saved_shapes}; this setup makes {wanted_shapes}")


def save_agent(path: str | Path, agent: RLPDAgent, feature_shapes: Mapping[str, tuple[int, ...]],
               **extra: Any) -> Path:
    """The whole agent state (float32) with its configuration header."""
    state = flax.serialization.to_state_dict(agent)
    state.pop("trunk_params", None)  # frozen and stored once, beside the run
    arrays = flatten(jax.tree_util.tree_map(np.asarray, state))
    return _write(Path(path), _header(agent.config, feature_shapes, kind="agent", **extra), arrays)


def load_agent(path: str | Path, template: RLPDAgent, feature_shapes: Mapping[str, tuple[int, ...]]) -> RLPDAgent:
    """Restore an agent saved by :func:`save_agent` into a freshly created ``template``."""
    path = Path(path)
    header, arrays = _read(path)
    if header.get("kind") != "agent":
        raise CheckpointError(f"{path} is a {header.get('kind')!r} checkpoint, not a full agent")
    check_header(header, template.config, feature_shapes, str(path))
    target = flax.serialization.to_state_dict(template)
    target.pop("trunk_params", None)
    expected, found = set(flatten(target)), set(arrays)
    if expected != found:
        raise CheckpointError(f"{path}: arrays differ from this agent's: missing {sorted(expected - found)[:4]}, "
                              f"unexpected {sorted(found - expected)[:4]}")
    state = _fill(target, arrays)
    state["trunk_params"] = flax.serialization.to_state_dict(template)["trunk_params"]
    restored = flax.serialization.from_state_dict(template, state)
    return jax.tree_util.tree_map(lambda x: jnp.asarray(x) if isinstance(x, np.ndarray) else x, restored)


def _fill(target: Any, arrays: Mapping[str, np.ndarray], prefix: str = "") -> Any:
    """``target``'s structure (empty optimiser states included) with leaves from ``arrays``,
    cast to the target's dtypes."""
    if isinstance(target, Mapping):
        return {k: _fill(v, arrays, f"{prefix}{k}/") for k, v in target.items()}
    return np.asarray(arrays[prefix[:-1]], dtype=np.asarray(target).dtype)


def policy_arrays(agent: RLPDAgent) -> dict[str, Any]:
    """What acting needs: the critic's encoder heads and the actor."""
    return {"encoder": agent.critic.params["encoder"], "actor": agent.actor.params}


def save_policy(path: str | Path, agent: RLPDAgent, feature_shapes: Mapping[str, tuple[int, ...]],
                **extra: Any) -> Path:
    """The acting parameters in float16 with the configuration header."""
    flat = {k: v.astype(np.float16) for k, v in flatten(jax.tree_util.tree_map(np.asarray, policy_arrays(agent))).items()}
    return _write(Path(path), _header(agent.config, feature_shapes, kind="policy", **extra), flat)


def load_policy_arrays(path: str | Path) -> tuple[dict, dict]:
    """(header, {"encoder": ..., "actor": ...}) of a policy file, parameters as float32."""
    path = Path(path)
    header, arrays = _read(path)
    if header.get("kind") != "policy":
        raise CheckpointError(f"{path} is a {header.get('kind')!r} checkpoint, not a policy")
    tree = unflatten({k: v.astype(np.float32) for k, v in arrays.items()})
    return header, tree
