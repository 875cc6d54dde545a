"""The frozen trunk outside the updates: feature extraction, saving, loading, SERL's weights.

Two ResNet-10 trunks, one for the camera and one for the sonar (SERL gives each image key its
own encoder, both started from ImageNet weights). Features are computed once per frame,
``views`` at a time (view 0 unshifted, the rest DrQ-shifted, see ``augment``), and stored
as float16 in the buffers.

Where trunk weights come from, in order of preference:
  * ``--encoder-weights PATH`` to SERL's pickled ImageNet ResNet-10 (``resnet10_params.pkl``;
    a pickle, so only load files you trust): its names match ``networks.ResNetTrunk``, the
    same parameters go into both trunks, and a ``reduce`` projection (not in SERL) is a fixed
    random orthogonal 1x1 convolution, a Johnson-Lindenstrauss projection of the 512 channels;
  * the kit's own pretrained trunk (``make pretrain-encoder``, ``pretrain.py``), shipped as
    ``data/checkpoints/hl_rlpd/encoder.npz`` (float16);
  * random initialisation (only for tests).
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import pickle
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, Mapping

import jax
import jax.numpy as jnp
import numpy as np

from paper_repro import atomic, paths
from paper_repro import config as config_lib
from paper_repro.agents.high_level import augment
from paper_repro.agents.high_level.networks import ResNetTrunk, trunk_output_shape
from paper_repro.config import TrunkConfig
from paper_repro.validate import DataError, read_npz

IMAGE_KEYS = ("camera", "sonar")
IMAGE_SHAPES = {"camera": (84, 84, 3), "sonar": (100, 100, 3)}
ENCODER_FILE = "encoder.npz"
SHIPPED_DIR = "hl_rlpd"


class EncoderError(DataError):
    """Trunk weights that do not fit or cannot be read, or images of the wrong shape."""


def make_trunk(config: TrunkConfig) -> ResNetTrunk:
    return ResNetTrunk(tuple(config.stage_sizes), config.num_filters, config.reduce_channels)


def feature_shapes(config: TrunkConfig, image_shapes: Mapping[str, tuple[int, ...]] = IMAGE_SHAPES) -> dict:
    """{camera: (h, w, c), sonar: (h, w, c)}: what the trunk makes of the env's images."""
    return {k: trunk_output_shape(image_shapes[k], config.stage_sizes, config.reduce_channels, config.num_filters)
            for k in IMAGE_KEYS}


def init_trunk_params(config: TrunkConfig, seed: int = 0) -> dict:
    """Randomly initialised parameters for both trunks (numpy; cached per config and seed)."""
    return jax.tree_util.tree_map(np.copy, _init_trunk_params(config, seed))


@functools.lru_cache(maxsize=8)
def _init_trunk_params(config: TrunkConfig, seed: int) -> dict:
    """He-normal convolutions, unit GroupNorm scales, zero biases, an orthogonal ``reduce``:
    the distributions of ``ResNetTrunk``'s initialisers, drawn with numpy from the abstract
    parameter shapes (Flax's eager init compiles hundreds of tiny kernels, ~30 s on this CPU)."""
    trunk = make_trunk(config)
    rng = np.random.default_rng(seed)
    out = {}
    for key in IMAGE_KEYS:
        shapes = jax.eval_shape(trunk.init, jax.random.PRNGKey(0), jnp.zeros((1, *IMAGE_SHAPES[key]), jnp.float32))
        flat = {}
        for name, leaf in flatten_shapes(shapes["params"]).items():
            if name.endswith("reduce/kernel"):
                flat[name] = random_projection(leaf[2], leaf[3], int(rng.integers(2**31)))
            elif name.endswith("kernel"):
                fan_in = int(np.prod(leaf[:-1]))
                flat[name] = (rng.standard_normal(leaf) * np.sqrt(2.0 / fan_in)).astype(np.float32)
            elif name.endswith("scale"):
                flat[name] = np.ones(leaf, np.float32)
            else:
                flat[name] = np.zeros(leaf, np.float32)
        out[key] = unflatten(flat)
    return out


def flatten_shapes(tree: Mapping[str, Any], prefix: str = "") -> dict[str, tuple[int, ...]]:
    out = {}
    for key, value in tree.items():
        if isinstance(value, Mapping):
            out.update(flatten_shapes(value, f"{prefix}{key}/"))
        else:
            out[f"{prefix}{key}"] = tuple(value.shape)
    return out


def random_projection(channels: int, reduced: int, seed: int = 0) -> np.ndarray:
    """A fixed orthogonal 1x1 projection (1, 1, channels, reduced): Johnson-Lindenstrauss style."""
    q, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal((channels, reduced)))
    return q.astype(np.float32)[None, None]


# ---------------------------------------------------------------------- feature extraction


@functools.partial(jax.jit, static_argnums=(0, 1))
def _trunk_views(config: TrunkConfig, pad: int, params: Any, images: jnp.ndarray, offsets: jnp.ndarray) -> jnp.ndarray:
    """images (B, H, W, C), offsets (B, V, 2) -> features (B, V, h, w, c) float16 (one compile per shape)."""
    b, v = offsets.shape[:2]
    repeated = jnp.repeat(images, v, axis=0)
    shifted = augment.shift(repeated, offsets.reshape(b * v, 2), pad) if pad else repeated
    out = make_trunk(config).apply({"params": params}, shifted)
    return out.reshape(b, v, *out.shape[1:]).astype(jnp.float16)


_POOL: dict[int, ThreadPoolExecutor] = {}  # per process (a forked worker must not reuse its parent's threads)


def _trunk_pool() -> ThreadPoolExecutor:
    """The threads that run the camera's and the sonar's trunk side by side (one per image key)."""
    pid = os.getpid()
    if pid not in _POOL:
        _POOL.clear()
        _POOL[pid] = ThreadPoolExecutor(max_workers=len(IMAGE_KEYS), thread_name_prefix="trunk")
    return _POOL[pid]


class FeatureExtractor:
    """Frozen-trunk features of camera and sonar frames, ``views`` per frame, float16.

    The two trunks run at once, each in a thread of its own (a compiled call releases the GIL):
    one frame's convolutions are too small for XLA to keep both cores busy, so side by side they
    take about three quarters of the time they take in turn (``make bench ARGS=hl-encoder``), with
    the same features bit for bit (each call is the same compiled program on the same inputs, and the
    views' offsets are drawn first, in the same order as before)."""

    def __init__(self, config: TrunkConfig, params: Mapping[str, Any], views: int = 1, pad: int = 4,
                 seed: int = 0):
        self.config = config
        self.views = int(views)
        self.pad = int(pad)
        self.shapes = feature_shapes(config)
        self.rng = np.random.default_rng(seed)
        self.params = {k: jax.tree_util.tree_map(lambda x: jnp.asarray(x, jnp.float32), params[k])
                       for k in IMAGE_KEYS}

    def check_images(self, images: Mapping[str, np.ndarray]) -> int:
        """The batch size, after checking that each image key has the env's shape."""
        rows = None
        for key in IMAGE_KEYS:
            if key not in images:
                raise EncoderError(f"observation lacks {key!r}; the HL observation has {list(IMAGE_SHAPES)} + 'state'")
            shape = tuple(np.shape(images[key]))
            if len(shape) != 4 or shape[1:] != IMAGE_SHAPES[key]:
                raise EncoderError(f"observation[{key!r}] has shape {shape}; expected (N, {', '.join(map(str, IMAGE_SHAPES[key]))})"
                                   f" as the HL env makes it")
            if rows is not None and shape[0] != rows:
                raise EncoderError(f"camera and sonar batches differ in length: {rows} vs {shape[0]}")
            rows = shape[0]
        return int(rows)

    def __call__(self, images: Mapping[str, np.ndarray], views: int | None = None) -> dict:
        """{camera: (N, V, h, w, c), sonar: ...} float16 for N frames (V = ``views``)."""
        rows = self.check_images(images)
        views = self.views if views is None else int(views)
        offsets = {key: np.stack([augment.view_offsets(self.rng, views, self.pad) for _ in range(rows)])
                   for key in IMAGE_KEYS}
        running = {key: _trunk_pool().submit(self._trunk, key, images[key], offsets[key]) for key in IMAGE_KEYS}
        return {key: running[key].result() for key in IMAGE_KEYS}

    def _trunk(self, key: str, images: np.ndarray, offsets: np.ndarray) -> np.ndarray:
        return np.asarray(_trunk_views(self.config, self.pad, self.params[key], jnp.asarray(images),
                                       jnp.asarray(offsets)))

    def batched(self, images: Mapping[str, np.ndarray], batch: int = 32, progress: str | None = None) -> dict:
        """Features of many frames, ``batch`` at a time (constant shapes: one compilation)."""
        from tqdm import tqdm

        rows = self.check_images(images)
        parts: dict[str, list] = {k: [] for k in IMAGE_KEYS}
        starts = range(0, rows, batch)
        for start in tqdm(starts, desc=progress, unit="batch", disable=progress is None, leave=False):
            chunk = {k: np.asarray(images[k][start:start + batch]) for k in IMAGE_KEYS}
            n = len(chunk["camera"])
            if n < batch:  # pad the last chunk to the compiled size
                chunk = {k: np.concatenate([v, np.repeat(v[-1:], batch - n, axis=0)]) for k, v in chunk.items()}
            feats = self(chunk)
            for k in IMAGE_KEYS:
                parts[k].append(feats[k][:n])
        return {k: np.concatenate(parts[k]) if parts[k] else np.zeros((0, self.views, *self.shapes[k]), np.float16)
                for k in IMAGE_KEYS}


# ---------------------------------------------------------------------- saving and loading


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, np.ndarray]:
    out = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, name + "/"))
        else:
            out[name] = np.asarray(value)
    return out


def unflatten(flat: Mapping[str, np.ndarray]) -> dict:
    tree: dict = {}
    for name, value in flat.items():
        node = tree
        *parents, leaf = name.split("/")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return tree


def config_hash(config: Any) -> str:
    """A short stable hash of a (dataclass or dict) configuration."""
    described = config if isinstance(config, dict) else config_lib.describe(config)
    text = json.dumps(described, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def weights_digest(params: Mapping[str, Any]) -> str:
    """A short fingerprint of both trunks' weights (as stored: float16), so a policy can check that
    the trunk beside it is the one it was trained on."""
    digest = hashlib.sha256()
    for name, value in sorted(flatten({k: params[k] for k in IMAGE_KEYS}).items()):
        digest.update(name.encode())
        digest.update(np.ascontiguousarray(np.asarray(value, np.float16)).tobytes())
    return digest.hexdigest()[:16]


def save_trunk(path: str | Path, params: Mapping[str, Any], config: TrunkConfig, **metadata: Any) -> Path:
    """Both trunks as float16 ``.npz`` with their config (and anything in ``metadata``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    flat = {k: v.astype(np.float16) for k, v in flatten({k: params[k] for k in IMAGE_KEYS}).items()}
    meta = {"trunk": config_lib.describe(config), "trunk_hash": config_hash(config),
            "weights_sha": weights_digest(params), **metadata}
    with atomic.replacing(path) as temporary, open(temporary, "wb") as handle:
        np.savez(handle, __metadata__=np.array(json.dumps(meta, default=str)), **flat)
    return path


def load_trunk(path: str | Path, config: TrunkConfig) -> tuple[dict, dict]:
    """(params, metadata) of a trunk file; an :class:`EncoderError` if it is for another trunk."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no trunk weights at {path}; run `make pretrain-encoder` or pass "
                                "--encoder-weights PATH to SERL's resnet10_params.pkl")
    fix = "run `make pretrain-encoder`, or restore the shipped trunk with git checkout"
    try:
        arrays = read_npz(path, fix)
        meta = json.loads(str(arrays.pop("__metadata__")))
    except (KeyError, json.JSONDecodeError):
        raise EncoderError(f"{path}: no readable trunk metadata; {fix}") from None
    except DataError as error:
        raise EncoderError(str(error)) from None
    flat = {k: np.asarray(v, np.float32) for k, v in arrays.items()}
    saved = meta.get("trunk", {})
    without_reduce = (config.reduce_channels == 0 and saved.get("reduce_channels", 0) > 0
                      and list(saved.get("stage_sizes", [])) == list(config.stage_sizes)
                      and saved.get("num_filters") == config.num_filters)
    if without_reduce:  # SERL's 512 channels: the same trunk without its projection
        flat = {k: v for k, v in flat.items() if "/reduce/" not in k}
    elif meta.get("trunk_hash") != config_hash(config):
        raise EncoderError(f"{path} holds a trunk for {meta.get('trunk')}; this configuration needs "
                           f"{config_lib.describe(config)} (hash {config_hash(config)} vs {meta.get('trunk_hash')})")
    params = unflatten(flat)
    check_params(params, config, str(path))
    return params, meta


def check_params(params: Mapping[str, Any], config: TrunkConfig, where: str) -> None:
    """Every trunk has exactly the names and shapes ``config``'s ResNetTrunk expects."""
    expected = flatten(_init_trunk_params(config, 0))
    found = flatten({k: params[k] for k in IMAGE_KEYS if k in params})
    missing = sorted(set(expected) - set(found))
    extra = sorted(set(found) - set(expected))
    wrong = sorted(k for k in set(expected) & set(found) if expected[k].shape != found[k].shape)
    if missing or extra or wrong:
        raise EncoderError(f"{where}: trunk parameters do not fit {config}: missing {missing[:4]}, "
                           f"unexpected {extra[:4]}, wrong shapes "
                           f"{[(k, found[k].shape, expected[k].shape) for k in wrong[:4]]}")


def shipped_encoder_path() -> Path:
    """The shipped pretrained trunk (read from the source checkout)."""
    return paths.shipped_data_dir() / "checkpoints" / SHIPPED_DIR / ENCODER_FILE


def output_encoder_path() -> Path:
    """Where ``make pretrain-encoder`` writes the trunk."""
    return paths.checkpoints_dir() / SHIPPED_DIR / ENCODER_FILE


# ---------------------------------------------------------------------- SERL's ImageNet ResNet-10

SERL_KEYS = ("conv_init", "norm_init", "ResNetBlock_0", "ResNetBlock_1", "ResNetBlock_2", "ResNetBlock_3")


def _plain(tree: Any) -> Any:
    """FrozenDicts and other mappings to plain dicts of numpy arrays."""
    if isinstance(tree, Mapping) or hasattr(tree, "items"):
        return {str(k): _plain(v) for k, v in tree.items()}
    return np.asarray(tree, np.float32)


def load_serl_params(path: str | Path, config: TrunkConfig, seed: int = 0) -> dict:
    """Trunk parameters for both image keys from SERL's pickled ImageNet ResNet-10 parameters.

    SERL's file is the ``pretrained_encoder`` sub-tree of its ResNetEncoder (keys
    ``conv_init``, ``norm_init``, ``ResNetBlock_0..3``); wrappers ``params`` /
    ``pretrained_encoder`` are unwrapped. Only a trusted file should be loaded (pickle).
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"--encoder-weights {path}: no such file (SERL's resnet10_params.pkl)")
    if tuple(config.stage_sizes) != (1, 1, 1, 1) or config.num_filters != 64:
        raise EncoderError(f"SERL's ImageNet weights are a ResNet-10 with stages (1, 1, 1, 1) and 64 filters; "
                           f"this trunk is {config}")
    with open(path, "rb") as handle:
        try:
            raw = pickle.load(handle)  # noqa: S301 - a user-supplied file of SERL's format
        except Exception as error:  # noqa: BLE001 - any unpickling failure is a bad file
            raise EncoderError(f"{path}: cannot unpickle SERL's parameter file: {type(error).__name__}: {error}") from None
    tree = _plain(raw)
    for wrapper in ("params", "pretrained_encoder"):
        if wrapper in tree and not any(k in tree for k in SERL_KEYS):
            tree = tree[wrapper]
    missing = [k for k in SERL_KEYS if k not in tree]
    if missing:
        raise EncoderError(f"{path}: not SERL's ResNet-10 parameters: missing {missing}; found keys {sorted(tree)[:8]}")
    trunk = {k: tree[k] for k in SERL_KEYS}
    if config.reduce_channels:
        trunk["reduce"] = {"kernel": random_projection(config.num_filters * 8, config.reduce_channels, seed)}
    params = {k: jax.tree_util.tree_map(np.array, trunk) for k in IMAGE_KEYS}
    check_params(params, config, str(path))
    return params


def resolve_trunk(config: TrunkConfig, encoder_weights: str | Path | None = None,
                  allow_random: bool = False, seed: int = 0, trunk_path: str | Path | None = None) -> tuple[dict, dict]:
    """(params, description) from SERL's file, else the kit's pretrained trunk (``trunk_path``: that
    one only, e.g. the trunk pretrained on randomised scenes), else (if allowed) random."""
    if encoder_weights:
        return load_serl_params(encoder_weights, config, seed), {"source": "serl-imagenet",
                                                                 "path": paths.portable(encoder_weights)}
    mismatch: EncoderError | None = None
    if trunk_path is not None and not Path(trunk_path).exists() and not allow_random:
        raise FileNotFoundError(f"no pretrained trunk at {trunk_path}: run `make pretrain-encoder` with its scenes")
    for candidate in ((Path(trunk_path),) if trunk_path is not None else (output_encoder_path(), shipped_encoder_path())):
        if candidate.exists():
            try:
                params, meta = load_trunk(candidate, config)
            except EncoderError as error:
                mismatch = error
                continue
            # A path relative to the checkout: shipped trunks must read the same in every clone.
            return params, {"source": meta.get("source", "pretrained"), "path": paths.portable(candidate)}
    if allow_random:
        return init_trunk_params(config, seed), {"source": "random", "path": None}
    if mismatch is not None:
        raise mismatch
    raise FileNotFoundError(f"no pretrained trunk at {output_encoder_path()}: run `make pretrain-encoder`, or pass "
                            "--encoder-weights PATH to SERL's resnet10_params.pkl")
