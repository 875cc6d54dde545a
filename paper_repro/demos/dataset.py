"""The demonstration dataset: the :class:`Episode` record, its on-disk format and loader.

RLPD reads demonstrations as transitions (s, a, r, s', terminated, truncated); people and the
scripted expert record them as episodes. An episode of T HL steps holds T+1 observations
(the reset observation and one after each step) and T actions, rewards and flags.

On-disk format (version ``FORMAT``): a dataset is a **folder** of self-contained episode
files ``episode_NNNNN.npz`` (sorted by name), each written with ``np.savez_compressed``
through a temporary file and an atomic rename, so a recording interrupted at any moment
never leaves a half-written episode and can resume (``recorder``), and human and scripted
demos can be mixed by dropping files into one folder. Arrays in one episode file:

====================  =========  =====================  ==========================================
key                   dtype      shape                  meaning
====================  =========  =====================  ==========================================
``camera``            uint8      (T+1, 84, 84, 3)       RGB camera, as the HL env gives it
``sonar``             uint8      (T+1, 100, 100, 3)     FLS stack quantised: ``round(255 * x)``
``state``             float32    (T+1, 21)              HL proprioceptive state
``poses``             float32    (T+1, 6)               true world pose (figures only; not an obs)
``actions``           float32    (T, 4)                 HL action [dx, dy, dz, dpsi]
``rewards``           float32    (T,)                   HL env reward
``terminated``        bool       (T,)                   success or collision
``truncated``         bool       (T,)                   time limit
``metadata``          str (0-d)  ()                     JSON: see :func:`make_metadata`
``format``            str (0-d)  ()                     ``FORMAT``
====================  =========  =====================  ==========================================

The sonar is stored as uint8 (a quarter of float32's size, and it compresses well); the
quantisation error is at most 1/510. :class:`Episode` quantises on construction, so what a
recorder holds in memory is exactly what is saved and loaded (an exact round trip), and
:func:`load_dataset` returns the sonar as float32 in [0, 1] like the env. The loader checks
every array's presence, dtype and shape against the HL env's sizes and rejects a corrupt,
truncated or mismatched file with a :class:`DatasetError` naming the file, the array, and
the expected and found shape or dtype. Only successful expert episodes are recorded by
``make demos``; human episodes carry their ``success`` flag and
``load_dataset(..., successful_only=True)`` filters them.
"""

from __future__ import annotations

import dataclasses
import json
import os
import zipfile
import zlib
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from paper_repro import paths

FORMAT = "paper_repro.demos/1"
EPISODE_GLOB = "episode_*.npz"
DEFAULT_NAME = "expert_demos"
HUMAN_NAME = "human_demos"
OBSERVATION_KEYS = ("camera", "sonar", "state")
SOURCES = ("expert", "human")
# The HL env's sizes (HighLevelEnvConfig defaults): what a dataset file must hold.
DEFAULT_FRAME_SHAPES = {"camera": (84, 84, 3), "sonar": (100, 100, 3), "state": (21,)}
ACTION_SIZE = 4
POSE_SIZE = 6


class DatasetError(ValueError):
    """A demonstration file or episode is malformed; the message names file, array and expectation."""


def default_demo_path() -> Path:
    """Where ``make demos`` records the expert dataset: ``data/demos/expert_demos/``
    (``expert_demos_smoke/`` at smoke scale, so a quick run never touches the paper's)."""
    from paper_repro.config import by_scale

    return paths.demos_dir() / (DEFAULT_NAME + by_scale(smoke="_smoke", paper=""))


def default_human_path() -> Path:
    """Where the teleoperation tool saves a person's demos, beside the expert's:
    ``data/demos/human_demos/`` (``human_demos_smoke/`` at smoke scale, like the expert's)."""
    from paper_repro.config import by_scale

    return paths.demos_dir() / (HUMAN_NAME + by_scale(smoke="_smoke", paper=""))


def quantise_sonar(sonar: np.ndarray) -> np.ndarray:
    """Sonar intensities in [0, 1] to the stored uint8 code ``round(255 * x)`` (clipped)."""
    return np.round(np.clip(np.asarray(sonar, dtype=np.float32), 0.0, 1.0) * 255.0).astype(np.uint8)


def dequantise_sonar(code: np.ndarray) -> np.ndarray:
    """The stored uint8 code back to float32 intensities in [0, 1]."""
    return np.asarray(code, dtype=np.float32) / np.float32(255.0)


@dataclasses.dataclass(frozen=True, eq=False)
class Episode:
    """One demonstration: T+1 observations, T actions / rewards / flags, and its metadata.

    ``observations`` maps ``camera`` (uint8), ``sonar`` (float32 in [0, 1], quantised to
    1/255 steps on construction) and ``state`` (float32) to arrays with T+1 rows.
    ``poses`` (optional, float32 (T+1, 6)) is the true world pose for figures; it is not
    something a policy observes. Construction validates lengths and dtypes.
    """

    observations: Mapping[str, np.ndarray]
    actions: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    metadata: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    poses: np.ndarray | None = None

    def __post_init__(self) -> None:
        where = f"episode ({self._describe()})"
        if not isinstance(self.observations, Mapping) or set(self.observations) != set(OBSERVATION_KEYS):
            found = sorted(self.observations) if isinstance(self.observations, Mapping) else type(self.observations)
            raise DatasetError(f"{where}: observations must have exactly the keys {list(OBSERVATION_KEYS)}; "
                               f"found {found}")
        camera = np.asarray(self.observations["camera"])
        if camera.dtype != np.uint8:
            raise DatasetError(f"{where}: observations['camera'] must be uint8; found {camera.dtype}")
        sonar = dequantise_sonar(quantise_sonar(self.observations["sonar"]))
        state = _float32(self.observations["state"], where, "observations['state']")
        actions = _float32(self.actions, where, "actions")
        rewards = _float32(self.rewards, where, "rewards")
        terminated, truncated = (_bool(self.terminated, where, "terminated"),
                                 _bool(self.truncated, where, "truncated"))
        if actions.ndim != 2 or actions.shape[1] != ACTION_SIZE:
            raise DatasetError(f"{where}: actions must have shape (T, {ACTION_SIZE}); found {actions.shape}")
        steps = actions.shape[0]
        arrays = {"camera": camera, "sonar": sonar, "state": state}
        for key, array in arrays.items():
            if array.ndim < 2 or array.shape[0] != steps + 1:
                raise DatasetError(f"{where}: observations[{key!r}] must have T+1 = {steps + 1} rows (T = {steps} "
                                   f"actions); found shape {array.shape}")
        if camera.ndim != 4 or camera.shape[-1] != 3 or sonar.ndim != 4 or state.ndim != 2:
            raise DatasetError(f"{where}: expected camera (T+1, H, W, 3), sonar (T+1, R, A, S), state (T+1, N); "
                               f"found {camera.shape}, {sonar.shape}, {state.shape}")
        for key, array in (("rewards", rewards), ("terminated", terminated), ("truncated", truncated)):
            if array.shape != (steps,):
                raise DatasetError(f"{where}: {key} must have shape (T,) = ({steps},); found {array.shape}")
        poses = None
        if self.poses is not None:
            poses = _float32(self.poses, where, "poses")
            if poses.shape != (steps + 1, POSE_SIZE):
                raise DatasetError(f"{where}: poses must have shape (T+1, {POSE_SIZE}) = ({steps + 1}, {POSE_SIZE}); "
                                   f"found {poses.shape}")
        if not isinstance(self.metadata, Mapping):
            raise DatasetError(f"{where}: metadata must be a dict; found {type(self.metadata).__name__}")
        try:
            metadata = json.loads(json.dumps(dict(self.metadata)))
        except (TypeError, ValueError) as error:
            raise DatasetError(f"{where}: metadata must be JSON-serialisable ({error})") from None
        for name, value in (("actions", actions), ("rewards", rewards), ("state", state)):
            if not np.all(np.isfinite(value)):
                raise DatasetError(f"{where}: {name} contains NaN or inf")
        set_ = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731 - frozen
        set_("observations", arrays)
        set_("actions", actions)
        set_("rewards", rewards)
        set_("terminated", terminated)
        set_("truncated", truncated)
        set_("poses", poses)
        set_("metadata", metadata)

    def _describe(self) -> str:
        meta = self.metadata if isinstance(self.metadata, Mapping) else {}
        return ", ".join(f"{k}={meta[k]}" for k in ("source", "goal_area", "seed") if k in meta) or "no metadata"

    @property
    def length(self) -> int:
        """T, the number of transitions."""
        return int(self.actions.shape[0])

    @property
    def success(self) -> bool:
        return bool(self.metadata.get("success", False))

    def equals(self, other: "Episode") -> bool:
        """Exact equality of every array and the metadata (an Episode holds arrays, so no ``==``)."""
        if not isinstance(other, Episode) or self.metadata != other.metadata:
            return False
        if (self.poses is None) != (other.poses is None):
            return False
        pairs = [(self.observations[k], other.observations[k]) for k in OBSERVATION_KEYS]
        pairs += [(self.actions, other.actions), (self.rewards, other.rewards),
                  (self.terminated, other.terminated), (self.truncated, other.truncated)]
        if self.poses is not None:
            pairs.append((self.poses, other.poses))
        return all(a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b) for a, b in pairs)


def make_metadata(*, scenario: str, goal_area: str | None, goal: Sequence[float], seed: int, source: str,
                  fog_density: float, noise: str, success: bool, ll_controller: str, subgoal_reference: str,
                  **extra: Any) -> dict[str, Any]:
    """The per-episode metadata every recorder writes (extra keys are kept). ``subgoal_reference``:
    the HL env's (``HighLevelEnvConfig``), which says what the recorded actions mean."""
    from paper_repro.version import __version__

    if source not in SOURCES:
        raise DatasetError(f"source {source!r} is not allowed; allowed: {', '.join(SOURCES)}")
    return {
        "scenario": str(scenario),
        "goal_area": goal_area,
        "goal": [float(v) for v in goal],
        "seed": int(seed),
        "source": source,
        "fog_density": float(fog_density),
        "noise": str(noise),
        "success": bool(success),
        "ll_controller": str(ll_controller),
        "subgoal_reference": str(subgoal_reference),
        "kit_version": __version__,
        "format": FORMAT,
        **extra,
    }


# ---------------------------------------------------------------------- writing


def episode_path(folder: str | Path, index: int) -> Path:
    return Path(folder) / f"episode_{int(index):05d}.npz"


def write_episode(path: str | Path, episode: Episode) -> Path:
    """Write one episode file atomically (temporary file, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {
        "camera": episode.observations["camera"],
        "sonar": quantise_sonar(episode.observations["sonar"]),
        "state": episode.observations["state"],
        "actions": episode.actions,
        "rewards": episode.rewards,
        "terminated": episode.terminated,
        "truncated": episode.truncated,
        "metadata": np.array(json.dumps(episode.metadata, sort_keys=True)),
        "format": np.array(FORMAT),
    }
    if episode.poses is not None:
        arrays["poses"] = episode.poses
    temporary = path.with_name(path.name + ".tmp")
    with open(temporary, "wb") as handle:  # a handle keeps numpy from appending ".npz"
        np.savez_compressed(handle, **arrays)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(temporary, path)
    return path


def episode_files(folder: str | Path) -> list[Path]:
    """The dataset's episode files, sorted by name (temporary files are ignored)."""
    return sorted(Path(folder).glob(EPISODE_GLOB))


def save_dataset(path: str | Path, episodes: Iterable[Episode], overwrite: bool = False) -> Path:
    """Write ``episodes`` as the folder ``path`` (``episode_00000.npz`` ...); returns the folder.

    A folder that already holds episodes is refused unless ``overwrite`` (its episode files
    are then removed first); use :func:`append_episode` to add to a dataset.
    """
    folder = Path(path)
    if folder.suffix == ".npz":
        raise DatasetError(f"{folder}: a dataset is a folder of episode files; give a folder path, not a .npz file")
    existing = episode_files(folder) if folder.is_dir() else []
    if existing and not overwrite:
        raise DatasetError(f"{folder} already holds {len(existing)} episode files; pass overwrite=True to replace "
                           "them or use append_episode() to add to it")
    episodes = list(episodes)
    for episode in episodes:
        if not isinstance(episode, Episode):
            raise DatasetError(f"save_dataset takes Episode objects; got {type(episode).__name__}")
    folder.mkdir(parents=True, exist_ok=True)
    for old in existing:
        old.unlink()
    for index, episode in enumerate(episodes):
        write_episode(episode_path(folder, index), episode)
    return folder


def append_episode(path: str | Path, episode: Episode) -> Path:
    """Add one episode to the dataset folder ``path`` (created if needed); returns its file."""
    files = episode_files(path) if Path(path).is_dir() else []
    index = (int(files[-1].stem.split("_")[-1]) + 1) if files else 0
    return write_episode(episode_path(path, index), episode)


# ---------------------------------------------------------------------- reading


def load_episode(path: str | Path, frame_shapes: Mapping[str, tuple[int, ...]] | None = None) -> Episode:
    """Read and validate one episode file; :class:`DatasetError` if it is corrupt or mismatched."""
    path = Path(path)
    shapes = dict(DEFAULT_FRAME_SHAPES if frame_shapes is None else frame_shapes)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
    except FileNotFoundError:
        raise DatasetError(f"{path}: no such episode file") from None
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, KeyError, AttributeError) as error:
        raise DatasetError(f"{path}: cannot read the episode file (corrupt or truncated?): "
                           f"{type(error).__name__}: {error}") from None

    def need(key: str) -> np.ndarray:
        if key not in arrays:
            raise DatasetError(f"{path}: missing array {key!r}; found {sorted(arrays)}")
        return arrays[key]

    version = str(need("format"))
    if version != FORMAT:
        raise DatasetError(f"{path}: format {version!r} is not the supported {FORMAT!r}")
    actions = need("actions")
    _check(path, "actions", actions, np.float32, None, (ACTION_SIZE,))
    steps = actions.shape[0]
    rows = f" (T+1 rows for T = {steps} actions)"
    for key, dtype in (("camera", np.uint8), ("sonar", np.uint8), ("state", np.float32)):
        _check(path, key, need(key), dtype, steps + 1, tuple(shapes[key]), rows)
    for key, dtype in (("rewards", np.float32), ("terminated", np.bool_), ("truncated", np.bool_)):
        _check(path, key, need(key), dtype, steps, (), f" (one per action, T = {steps})")
    if "poses" in arrays:
        _check(path, "poses", arrays["poses"], np.float32, steps + 1, (POSE_SIZE,), rows)
    try:
        metadata = json.loads(str(need("metadata")))
    except json.JSONDecodeError as error:
        raise DatasetError(f"{path}: array 'metadata' is not valid JSON ({error})") from None
    if not isinstance(metadata, dict):
        raise DatasetError(f"{path}: array 'metadata' must hold a JSON object; found {type(metadata).__name__}")
    try:
        return Episode(
            observations={"camera": arrays["camera"], "sonar": dequantise_sonar(arrays["sonar"]),
                          "state": arrays["state"]},
            actions=actions, rewards=arrays["rewards"], terminated=arrays["terminated"],
            truncated=arrays["truncated"], metadata=metadata, poses=arrays.get("poses"),
        )
    except DatasetError as error:
        raise DatasetError(f"{path}: {error}") from None


def load_dataset(path: str | Path, successful_only: bool = False,
                 frame_shapes: Mapping[str, tuple[int, ...]] | None = None) -> list[Episode]:
    """All episodes of a dataset folder (or one episode file), validated, in file-name order.

    ``frame_shapes`` overrides the expected per-frame shapes (default: the HL env's
    camera (84, 84, 3), sonar (100, 100, 3), state (21,)).
    """
    path = Path(path)
    if path.is_file():
        files = [path]
    elif path.is_dir():
        files = episode_files(path)
    else:
        raise FileNotFoundError(f"no demonstration dataset at {path}; record one with `make demos` "
                                "(python -m paper_repro demos)")
    episodes = [load_episode(file, frame_shapes) for file in files]
    if successful_only:
        episodes = [episode for episode in episodes if episode.success]
    return episodes


def transitions(episodes: Sequence[Episode]) -> dict[str, Any]:
    """Stack episodes into one row per transition t -> t+1 (what RLPD's demo buffer takes).

    Returns ``observations`` and ``next_observations`` (dicts of camera uint8, sonar
    float32, state float32), ``actions`` float32 (N, 4), ``rewards`` float32 (N,),
    ``terminated`` and ``truncated`` bool (N,).
    """
    episodes = list(episodes)
    if not episodes:
        raise DatasetError("transitions() got no episodes: the demonstration dataset is empty; "
                           "record demos with `make demos` or check the path passed to load_dataset()")
    for episode in episodes:
        if not isinstance(episode, Episode):
            raise DatasetError(f"transitions() takes Episode objects; got {type(episode).__name__}")
    shapes = {key: {e.observations[key].shape[1:] for e in episodes} for key in OBSERVATION_KEYS}
    mixed = {key: sorted(s) for key, s in shapes.items() if len(s) > 1}
    if mixed:
        raise DatasetError(f"transitions(): episodes have different observation shapes: {mixed}")
    return {
        "observations": {k: np.concatenate([e.observations[k][:-1] for e in episodes]) for k in OBSERVATION_KEYS},
        "next_observations": {k: np.concatenate([e.observations[k][1:] for e in episodes])
                              for k in OBSERVATION_KEYS},
        "actions": np.concatenate([e.actions for e in episodes]),
        "rewards": np.concatenate([e.rewards for e in episodes]),
        "terminated": np.concatenate([e.terminated for e in episodes]),
        "truncated": np.concatenate([e.truncated for e in episodes]),
    }


def statistics(episodes: Sequence[Episode]) -> dict[str, Any]:
    """Counts for notebooks and reports: episodes, transitions, successes, lengths, per area and source."""
    lengths = np.array([e.length for e in episodes], dtype=int)
    by_area: dict[str, int] = {}
    by_source: dict[str, int] = {}
    for e in episodes:
        key = str(e.metadata.get("goal_area"))
        if e.metadata.get("goal_kind") == "nearby":
            key += " (nearby open water)"
        by_area[key] = by_area.get(key, 0) + 1
        source = str(e.metadata.get("source"))
        by_source[source] = by_source.get(source, 0) + 1
    return {
        "episodes": len(episodes),
        "transitions": int(lengths.sum()) if len(lengths) else 0,
        "successes": int(sum(e.success for e in episodes)),
        "length_min": int(lengths.min()) if len(lengths) else 0,
        "length_mean": float(lengths.mean()) if len(lengths) else 0.0,
        "length_max": int(lengths.max()) if len(lengths) else 0,
        "by_goal_area": dict(sorted(by_area.items())),
        "by_source": dict(sorted(by_source.items())),
        "ll_controllers": sorted({str(e.metadata.get("ll_controller")) for e in episodes}),
        "subgoal_references": sorted({subgoal_reference(e) for e in episodes}),
    }


def subgoal_reference(episode: Episode) -> str:
    """The HL env's subgoal frame the episode's actions are in ("pose" for recordings made before
    the kit had a choice)."""
    return str(episode.metadata.get("subgoal_reference", "pose"))


def dataset_size_bytes(path: str | Path) -> int:
    """Bytes on disk of a dataset folder's episode files (or of one file)."""
    path = Path(path)
    files = [path] if path.is_file() else episode_files(path)
    return int(sum(f.stat().st_size for f in files))


# ---------------------------------------------------------------------- helpers


def _check(path: Path, key: str, array: np.ndarray, dtype, rows: int | None, frame: tuple[int, ...],
           note: str = "") -> None:
    """Raise a DatasetError naming the file, the array and the expected vs. found dtype / shape."""
    dims = ["T" if rows is None else str(rows), *map(str, frame)]
    expected = f"({', '.join(dims)}{',' if len(dims) == 1 else ''}) {np.dtype(dtype).name}{note}"
    if array.dtype != dtype:
        raise DatasetError(f"{path}: array {key!r} has dtype {array.dtype.name}; expected {expected}")
    if array.ndim != 1 + len(frame) or tuple(array.shape[1:]) != tuple(frame) or \
            (rows is not None and array.shape[0] != rows):
        raise DatasetError(f"{path}: array {key!r} has shape {array.shape}; expected {expected}")


def _float32(value: Any, where: str, name: str) -> np.ndarray:
    array = np.asarray(value)
    if not (np.issubdtype(array.dtype, np.floating) or np.issubdtype(array.dtype, np.integer)):
        raise DatasetError(f"{where}: {name} must be numeric (stored as float32); found {array.dtype}")
    return array.astype(np.float32, copy=False)


def _bool(value: Any, where: str, name: str) -> np.ndarray:
    array = np.asarray(value)
    if array.dtype != np.bool_:
        raise DatasetError(f"{where}: {name} must be bool; found {array.dtype}")
    return array
