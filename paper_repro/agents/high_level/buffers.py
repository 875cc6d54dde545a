"""Replay buffers of cached trunk features, and RLPD's symmetric demo/online sampling.

A :class:`FeatureBuffer` stores transitions whose image observations are the frozen trunk's
feature maps (float16), ``views`` per frame (view 0 unshifted, the rest DrQ-shifted; see
``augment``), and the 21-number proprioceptive state (float32). Demonstrations go into one
buffer, the agent's own transitions into another. ``symmetric_batch`` draws half of every
batch from each and *interleaves* them row by row (demo, online, demo, ...), so any split of
the batch into UTD minibatches of even size keeps the half-and-half ratio; SERL's
concatenation would give the first minibatches only demos.

Buffers save and load themselves in fixed-size chunks: a checkpoint writes only the chunks
that changed since the last one, so saving a large online buffer every few thousand steps
stays cheap.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Mapping

import numpy as np

from paper_repro import atomic

IMAGE_KEYS = ("camera", "sonar")
STATE_KEY = "state"
OBS_KEYS = IMAGE_KEYS + (STATE_KEY,)
CHUNK_ROWS = 4096


class BufferError(ValueError):
    """Wrong shapes going into a buffer, or a saved buffer that does not match."""


class FeatureBuffer:
    """A ring buffer of (features, action, reward, terminated, next features) rows."""

    def __init__(self, capacity: int, feature_shapes: Mapping[str, tuple[int, ...]], views: int,
                 state_size: int = 21, action_dim: int = 4, name: str = "buffer"):
        if int(capacity) < 1:
            raise BufferError(f"{name}: capacity = {capacity!r} must be >= 1")
        if int(views) < 1:
            raise BufferError(f"{name}: views = {views!r} must be >= 1")
        missing = [k for k in IMAGE_KEYS if k not in feature_shapes]
        if missing:
            raise BufferError(f"{name}: feature_shapes lacks {missing}; needs {list(IMAGE_KEYS)}")
        self.name = name
        self.capacity = int(capacity)
        self.views = int(views)
        self.feature_shapes = {k: tuple(int(d) for d in feature_shapes[k]) for k in IMAGE_KEYS}
        self.state_size = int(state_size)
        self.action_dim = int(action_dim)
        self.size = 0
        self.pointer = 0
        self._dirty: set[int] = set()
        self._saved_chunks = 0
        n = self.capacity
        self.arrays: dict[str, np.ndarray] = {}
        for prefix in ("obs", "next"):
            for key in IMAGE_KEYS:  # np.zeros: pages are only touched when written
                self.arrays[f"{prefix}/{key}"] = np.zeros((n, self.views, *self.feature_shapes[key]), np.float16)
            self.arrays[f"{prefix}/{STATE_KEY}"] = np.zeros((n, self.state_size), np.float32)
        self.arrays["actions"] = np.zeros((n, self.action_dim), np.float32)
        self.arrays["rewards"] = np.zeros((n,), np.float32)
        self.arrays["terminated"] = np.zeros((n,), np.bool_)

    def __len__(self) -> int:
        return self.size

    # ------------------------------------------------------------------ writing

    def _check(self, observations: Mapping[str, np.ndarray], rows: int, what: str) -> None:
        for key in IMAGE_KEYS:
            if key not in observations:
                raise BufferError(f"{self.name}: {what} lacks {key!r}; needs {list(OBS_KEYS)}")
            expected = (rows, self.views, *self.feature_shapes[key])
            found = tuple(np.shape(observations[key]))
            if found != expected:
                raise BufferError(f"{self.name}: {what}[{key!r}] has shape {found}; expected {expected} "
                                  "(rows, views, trunk feature map): features from another trunk or view count?")
        found = tuple(np.shape(observations[STATE_KEY])) if STATE_KEY in observations else None
        if found != (rows, self.state_size):
            raise BufferError(f"{self.name}: {what}['state'] has shape {found}; expected {(rows, self.state_size)}")

    def add_batch(self, observations: Mapping[str, np.ndarray], actions: np.ndarray, rewards: np.ndarray,
                  terminated: np.ndarray, next_observations: Mapping[str, np.ndarray]) -> None:
        """Append rows (the oldest are overwritten when full). Image features: (N, views, h, w, c)."""
        actions = np.asarray(actions, np.float32)
        rows = actions.shape[0] if actions.ndim == 2 else -1
        if actions.shape != (rows, self.action_dim):
            raise BufferError(f"{self.name}: actions have shape {actions.shape}; expected (N, {self.action_dim})")
        self._check(observations, rows, "observations")
        self._check(next_observations, rows, "next_observations")
        rewards, terminated = np.asarray(rewards, np.float32), np.asarray(terminated, np.bool_)
        if rewards.shape != (rows,) or terminated.shape != (rows,):
            raise BufferError(f"{self.name}: rewards {rewards.shape} and terminated {terminated.shape} must be ({rows},)")
        index = (self.pointer + np.arange(rows)) % self.capacity
        for key in OBS_KEYS:
            self.arrays[f"obs/{key}"][index] = observations[key]
            self.arrays[f"next/{key}"][index] = next_observations[key]
        self.arrays["actions"][index] = actions
        self.arrays["rewards"][index] = rewards
        self.arrays["terminated"][index] = terminated
        self._dirty.update(np.unique(index // CHUNK_ROWS).tolist())
        self.pointer = int((self.pointer + rows) % self.capacity)
        self.size = int(min(self.size + rows, self.capacity))

    def add(self, observation: Mapping[str, np.ndarray], action: np.ndarray, reward: float, terminated: bool,
            next_observation: Mapping[str, np.ndarray]) -> None:
        """Append one transition (features without the leading row axis)."""
        batch = lambda obs: {k: np.asarray(obs[k])[None] for k in OBS_KEYS if k in obs}  # noqa: E731
        self.add_batch(batch(observation), np.asarray(action, np.float32)[None], np.array([reward], np.float32),
                       np.array([terminated]), batch(next_observation))

    # ------------------------------------------------------------------ reading

    def sample_indices(self, rng: np.random.Generator, n: int) -> np.ndarray:
        if self.size == 0:
            raise BufferError(f"{self.name} is empty: nothing to sample")
        return rng.integers(0, self.size, size=n)

    def gather(self, indices: np.ndarray, rng: np.random.Generator) -> dict:
        """Rows as an update batch; one view drawn per row, separately for obs and next obs."""
        n = len(indices)
        batch: dict = {}
        for prefix, name in (("obs", "observations"), ("next", "next_observations")):
            view = rng.integers(0, self.views, size=n) if self.views > 1 else np.zeros(n, np.int64)
            obs = {key: self.arrays[f"{prefix}/{key}"][indices, view] for key in IMAGE_KEYS}
            obs[STATE_KEY] = self.arrays[f"{prefix}/{STATE_KEY}"][indices]
            batch[name] = obs
        batch["actions"] = self.arrays["actions"][indices]
        batch["rewards"] = self.arrays["rewards"][indices]
        batch["masks"] = 1.0 - self.arrays["terminated"][indices].astype(np.float32)
        return batch

    def sample(self, rng: np.random.Generator, n: int) -> dict:
        return self.gather(self.sample_indices(rng, n), rng)

    # ------------------------------------------------------------------ saving

    def _meta(self) -> dict:
        return {"capacity": self.capacity, "views": self.views, "state_size": self.state_size,
                "action_dim": self.action_dim, "feature_shapes": {k: list(v) for k, v in self.feature_shapes.items()},
                "size": self.size, "pointer": self.pointer, "chunk_rows": CHUNK_ROWS}

    def save(self, folder: str | Path) -> Path:
        """Write changed chunks and the bookkeeping into ``folder`` (atomic per file)."""
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        used_chunks = -(-self.size // CHUNK_ROWS)
        for chunk in sorted(c for c in self._dirty if c < used_chunks):
            start, stop = chunk * CHUNK_ROWS, min((chunk + 1) * CHUNK_ROWS, self.capacity)
            stop = min(stop, self.size) if self.size < self.capacity else stop
            with atomic.replacing(folder / f"chunk_{chunk:05d}.npz") as temporary, open(temporary, "wb") as handle:
                np.savez(handle, **{k.replace("/", "__"): v[start:stop] for k, v in self.arrays.items()})
        self._dirty.clear()
        atomic.write_json(folder / "buffer.json", self._meta(), indent=1)
        return folder

    @classmethod
    def load(cls, folder: str | Path, name: str = "buffer", capacity: int | None = None) -> "FeatureBuffer":
        """A buffer saved by :meth:`save` (optionally with a larger capacity)."""
        folder = Path(folder)
        meta_path = folder / "buffer.json"
        if not meta_path.exists():
            raise BufferError(f"{folder}: no saved buffer (buffer.json missing)")
        meta = json.loads(meta_path.read_text())
        if meta.get("chunk_rows") != CHUNK_ROWS:
            raise BufferError(f"{folder}: saved with chunk_rows={meta.get('chunk_rows')}; this code uses {CHUNK_ROWS}")
        if capacity is not None and capacity != meta["capacity"] and meta["size"] == meta["capacity"]:
            raise BufferError(f"{folder}: a full ring buffer cannot change capacity ({meta['capacity']} -> {capacity})")
        buffer = cls(capacity or meta["capacity"], meta["feature_shapes"], meta["views"], meta["state_size"],
                     meta["action_dim"], name)
        size = int(meta["size"])
        for chunk in range(-(-size // CHUNK_ROWS)):
            path = folder / f"chunk_{chunk:05d}.npz"
            if not path.exists():
                raise BufferError(f"{folder}: chunk file {path.name} is missing (size {size})")
            with np.load(path) as data:
                start = chunk * CHUNK_ROWS
                for key, array in buffer.arrays.items():
                    part = data[key.replace("/", "__")]
                    array[start:start + len(part)] = part
        buffer.size = size
        buffer.pointer = int(meta["pointer"]) if buffer.capacity == meta["capacity"] else size % buffer.capacity
        buffer._dirty.clear()
        return buffer


def interleave(first: dict, second: dict) -> dict:
    """Rows alternate first, second, first, ... (both batches of the same structure and size)."""

    def merge(a, b):
        if isinstance(a, dict):
            return {k: merge(a[k], b[k]) for k in a}
        out = np.empty((a.shape[0] + b.shape[0],) + a.shape[1:], a.dtype)
        out[0::2], out[1::2] = a, b
        return out

    return merge(first, second)


def symmetric_batch(demos: FeatureBuffer, online: FeatureBuffer, rng: np.random.Generator, rows: int) -> dict:
    """RLPD's symmetric sampling: ``rows / 2`` demo rows and as many online rows, interleaved."""
    if rows % 2:
        raise BufferError(f"symmetric_batch: rows = {rows} must be even (half demos, half online)")
    return interleave(demos.sample(rng, rows // 2), online.sample(rng, rows // 2))
