"""The trained SAC+HER low-level policy as a controller: ``act(ll_observation) -> [Tx, Ty, Tz, Tpsi]``.

The shipped checkpoint (``data/checkpoints/ll_sac_her/``) holds the actor's weights in a small
NumPy file, ``policy.npz``, exported from the Stable-Baselines3 model that trained them
(``paper_repro.agents.low_level.export``). Inference is a plain NumPy MLP: the deterministic SAC
action ``tanh(mu(obs))``, made mirror-symmetric (below). This keeps the module light
(``paper_repro.control`` is imported by the envs, so neither torch nor SB3 is imported here) and
a call takes microseconds, where SB3's ``predict`` spends most of its time in per-call
conversions; the HL env calls ``act`` five times per HL step. An SB3 ``.zip`` model can be loaded too; SB3 is then imported inside
:func:`load_controller`, and only to copy the actor's weights out.

**Mirror symmetry.** The vehicle, its thrusters and open water are symmetric about the body's x-z
plane, so the ideal LL controller is too: reflect the goal in that plane and the ideal thrust is
the reflected thrust. A trained actor is only nearly so, and under the HL's use (the subgoal
re-issued every 0.5 s from the current pose) a small bias in its yaw or sway command accumulates:
a straight subgoal drifts by degrees per second. The deployed policy is therefore the actor made
equivariant by symmetrisation (as in Abdolhosseini et al. 2019, "On learning symmetric
locomotion"): ``tanh((mu(s) + M_a mu(M_s s)) / 2)``, where ``M_s`` and ``M_a`` flip the signs
the reflection flips (:data:`OBSERVATION_MIRROR`, :data:`ACTION_MIRROR`). It is exactly
equivariant for any weights, keeps a symmetric command exactly straight, and costs one more row
in the same matrix products. ``mirror=False`` gives the actor as trained.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from paper_repro import atomic, paths
from paper_repro.validate import DataError, check_finite_arrays

CHECKPOINT_NAME = "ll_sac_her"
POLICY_FILE = "policy.npz"
FORMAT = "paper_repro.ll_policy.v1"
# SB3's MultiInputPolicy flattens the Dict observation in the Dict space's (sorted) key order.
OBSERVATION_KEYS = ("achieved_goal", "desired_goal", "observation")
# Reflection in the body's x-z plane: y, roll and yaw change sign, and so do the lateral velocity v and
# the roll and yaw rates p, r (angular velocity is a pseudovector); x, z, pitch, u, w, q do not.
_POSE_TWIST_MIRROR = (1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1)  # x y z roll pitch yaw u v w p q r
OBSERVATION_MIRROR = {  # per key of envs.common.ll_observation (its layout)
    "achieved_goal": _POSE_TWIST_MIRROR,  # the pose and twist relative to the anchor
    "desired_goal": _POSE_TWIST_MIRROR,  # the goal pose, zero twist
    "observation": _POSE_TWIST_MIRROR + (1, -1, 1),  # pose, twist, linear acceleration
}
ACTION_MIRROR = (1, -1, 1, -1)  # Tx Ty Tz Tpsi: sway thrust and yaw torque change sign
HOW_TO_GET_ONE = ("train one with `make train-ll` (python -m paper_repro train-ll), "
                  "or restore data/checkpoints/ll_sac_her/ from the repository")


class CheckpointError(RuntimeError, DataError):
    """A low-level policy checkpoint is missing, unreadable or holds NaN/inf weights; the message
    says how to get one (a DataError, so the CLI prints it as one line)."""


def checkpoint_name(dynamics: str | None = None) -> str:
    """The shipped folder's name for a vehicle preset (None: the default, ``SimConfig().dynamics``):
    ``ll_sac_her`` for "fossen" (the kit's first vehicle), ``ll_sac_her_<preset>`` for any other;
    a policy only controls the vehicle it trained on."""
    from paper_repro.config import SimConfig

    dynamics = dynamics or SimConfig().dynamics
    return CHECKPOINT_NAME if dynamics == "fossen" else f"{CHECKPOINT_NAME}_{dynamics}"


def shipped_checkpoint_dir(dynamics: str | None = None) -> Path:
    """Where the trained low-level policy for a preset is shipped: ``data/checkpoints/<name>`` under the
    current root if one was retrained there, else the one in the source checkout (``paths.shipped``)."""
    return paths.shipped(f"checkpoints/{checkpoint_name(dynamics)}")


def shipped_checkpoint_exists(dynamics: str | None = None) -> bool:
    """Whether the shipped policy file is present (not whether it is valid: loading checks that)."""
    return (shipped_checkpoint_dir(dynamics) / POLICY_FILE).is_file()


def mirror_vector() -> np.ndarray:
    """The reflection's signs on the flattened observation (SB3's key order)."""
    return np.concatenate([OBSERVATION_MIRROR[key] for key in OBSERVATION_KEYS]).astype(np.float32)


class LearnedController:
    """A deterministic SAC actor as a NumPy MLP: ReLU hidden layers, then ``tanh`` of the mean head,
    mirror-symmetrised unless ``mirror=False`` (the module's docstring says why)."""

    def __init__(self, hidden: Sequence[tuple[np.ndarray, np.ndarray]], head: tuple[np.ndarray, np.ndarray],
                 metadata: Mapping[str, Any] | None = None, mirror: bool = True):
        self.mirror = bool(mirror)
        self.hidden = [(np.asarray(w, np.float32), np.asarray(b, np.float32)) for w, b in hidden]
        self.head = (np.asarray(head[0], np.float32), np.asarray(head[1], np.float32))
        self.metadata = dict(metadata or {})
        self.input_size = (self.hidden[0][0] if self.hidden else self.head[0]).shape[1]
        sizes = [self.input_size] + [w.shape[0] for w, _ in self.hidden]
        for (w, b), n_in in zip(self.hidden + [self.head], sizes):
            if w.ndim != 2 or w.shape[1] != n_in or b.shape != (w.shape[0],):
                raise CheckpointError(f"layer shapes do not chain: weight {w.shape}, bias {b.shape}, "
                                      f"input {n_in}; the checkpoint is corrupt, {HOW_TO_GET_ONE}")
        if self.head[0].shape[0] != 4:
            raise CheckpointError(f"the policy outputs {self.head[0].shape[0]} numbers, not the 4 of "
                                  f"[Tx, Ty, Tz, Tpsi]; {HOW_TO_GET_ONE}")
        if self.mirror and self.input_size != sum(len(v) for v in OBSERVATION_MIRROR.values()):
            raise CheckpointError(f"the policy reads {self.input_size} numbers, not the LL observation's "
                                  f"{sum(len(v) for v in OBSERVATION_MIRROR.values())}; it cannot be mirrored")
        # Transposed, contiguous copies: one observation is then a chain of vector @ matrix products.
        self._layers = [(np.ascontiguousarray(w.T), b) for w, b in self.hidden]
        self._head = (np.ascontiguousarray(self.head[0].T), self.head[1])
        self._mirror_in = mirror_vector() if self.mirror else None
        self._mirror_out = np.asarray(ACTION_MIRROR, np.float32)

    def flatten(self, observation: Mapping[str, Any]) -> np.ndarray:
        """The policy's input: the Dict observation's parts concatenated in SB3's key order."""
        try:
            flat = np.concatenate([np.ravel(observation[key]) for key in OBSERVATION_KEYS]).astype(np.float32, copy=False)
        except KeyError as error:
            raise ValueError(f"LL observation lacks {error.args[0]!r}; it needs the keys "
                             f"{', '.join(OBSERVATION_KEYS)}") from None
        if flat.shape != (self.input_size,):
            raise ValueError(f"LL observation has {flat.size} numbers; the policy expects {self.input_size}")
        return flat

    def _mean(self, x: np.ndarray) -> np.ndarray:
        """The actor's pre-tanh mean for a batch of flattened observations."""
        for w, b in self._layers:
            x = x @ w
            x += b
            np.maximum(x, 0.0, out=x)
        y = x @ self._head[0]
        y += self._head[1]
        return y

    def act_batch(self, inputs: np.ndarray) -> np.ndarray:
        """Actions for a batch of flattened observations, shape (n, input_size) -> (n, 4)."""
        x = np.asarray(inputs, np.float32)
        if not self.mirror:
            return np.tanh(self._mean(x))
        n = len(x)
        y = self._mean(np.concatenate([x, x * self._mirror_in]))
        return np.tanh(0.5 * (y[:n] + y[n:] * self._mirror_out))

    def act(self, observation: Mapping[str, Any]) -> np.ndarray:
        """Deterministic action [Tx, Ty, Tz, Tpsi] in [-1, 1]^4 (float64, shape (4,))."""
        return self.act_batch(self.flatten(observation)[None])[0].astype(np.float64)


def save_policy(path: Path, hidden: Sequence[tuple[np.ndarray, np.ndarray]],
                head: tuple[np.ndarray, np.ndarray], metadata: Mapping[str, Any]) -> Path:
    """Write a policy file in the format :func:`load_controller` reads."""
    arrays: dict[str, np.ndarray] = {}
    for i, (w, b) in enumerate(hidden):
        arrays[f"hidden_{i}_weight"], arrays[f"hidden_{i}_bias"] = np.asarray(w, np.float32), np.asarray(b, np.float32)
    arrays["head_weight"], arrays["head_bias"] = np.asarray(head[0], np.float32), np.asarray(head[1], np.float32)
    meta = {"format": FORMAT, "observation_keys": list(OBSERVATION_KEYS), "n_hidden": len(hidden), **metadata}
    arrays["metadata"] = np.array(json.dumps(meta))
    path = Path(path)
    with atomic.replacing(path) as temporary, open(temporary, "wb") as handle:  # a handle: no ".npz" appended
        np.savez_compressed(handle, **arrays)
    return path


def _finite(path: Path, hidden: Sequence[tuple[np.ndarray, np.ndarray]],
            head: tuple[np.ndarray, np.ndarray]) -> None:
    """Refuse NaN/inf weights by file and array name (they would act as NaN thrusts)."""
    arrays = {f"hidden_{i}_{kind}": a for i, layer in enumerate(hidden) for kind, a in zip(("weight", "bias"), layer)}
    arrays.update(head_weight=head[0], head_bias=head[1])
    try:
        check_finite_arrays(path, arrays, HOW_TO_GET_ONE)
    except DataError as error:
        raise CheckpointError(str(error)) from None


def actor_layers(model) -> tuple[list[tuple[np.ndarray, np.ndarray]], tuple[np.ndarray, np.ndarray]]:
    """The (weight, bias) arrays of an SB3 SAC actor: hidden ReLU layers and the mean head.

    Refuses actors this NumPy MLP cannot reproduce (another activation, a feature extractor
    with parameters, a non-unit action box), so an export never silently changes the policy.
    """
    import torch

    actor = model.actor
    linear = [m for m in actor.latent_pi if isinstance(m, torch.nn.Linear)]
    others = [m for m in actor.latent_pi if not isinstance(m, (torch.nn.Linear, torch.nn.ReLU))]
    if others or any(True for _ in actor.features_extractor.parameters()):
        raise CheckpointError(f"the actor has layers a ReLU MLP cannot reproduce: {others or 'feature extractor'}")
    space = model.action_space
    if not (np.all(space.low == -1.0) and np.all(space.high == 1.0)):
        raise CheckpointError(f"the action space {space} is not [-1, 1]^n; the export assumes it is")
    keys = tuple(model.observation_space.spaces)
    if keys != OBSERVATION_KEYS:
        raise CheckpointError(f"the observation keys {keys} differ from {OBSERVATION_KEYS}")
    as_numpy = lambda t: t.detach().cpu().numpy().astype(np.float32)  # noqa: E731
    hidden = [(as_numpy(m.weight), as_numpy(m.bias)) for m in linear]
    return hidden, (as_numpy(actor.mu.weight), as_numpy(actor.mu.bias))


def _load_npz(path: Path, mirror: bool = True) -> LearnedController:
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["metadata"]))
            if meta.get("format") != FORMAT:
                raise CheckpointError(f"{path} has format {meta.get('format')!r}, expected {FORMAT!r}; "
                                      f"{HOW_TO_GET_ONE}")
            hidden = [(data[f"hidden_{i}_weight"], data[f"hidden_{i}_bias"]) for i in range(int(meta["n_hidden"]))]
            head = (data["head_weight"], data["head_bias"])
    except CheckpointError:
        raise
    except Exception as error:  # noqa: BLE001 - any unreadable file gets the same advice
        raise CheckpointError(f"the low-level policy file {path} is corrupt or unreadable "
                              f"({type(error).__name__}: {error}); {HOW_TO_GET_ONE}") from error
    _finite(path, hidden, head)
    return LearnedController(hidden, head, meta, mirror=mirror)


def load_sb3_model(path: str | Path):
    """An SB3 SAC model zip for inference, without an env: HER's replay buffer (which needs the
    env) is swapped for a one-slot plain buffer, since inference never samples it."""
    from stable_baselines3 import SAC
    from stable_baselines3.common.buffers import DictReplayBuffer

    return SAC.load(path, device="cpu", custom_objects={
        "replay_buffer_class": DictReplayBuffer, "replay_buffer_kwargs": {}, "buffer_size": 1})


def _load_sb3_zip(path: Path, mirror: bool = True) -> LearnedController:
    """Copy the actor out of an SB3 SAC model zip (imports SB3 and torch)."""
    try:
        model = load_sb3_model(path)
    except Exception as error:  # noqa: BLE001
        raise CheckpointError(f"the SB3 model {path} is corrupt or unreadable ({type(error).__name__}: "
                              f"{error}); {HOW_TO_GET_ONE}") from error
    hidden, head = actor_layers(model)
    _finite(path, hidden, head)
    return LearnedController(hidden, head, {"source": str(path), "num_timesteps": int(model.num_timesteps)},
                             mirror=mirror)


def load_controller(path: str | Path | None = None, dynamics: str | None = None,
                    mirror: bool = True) -> LearnedController:
    """Load the low-level policy: the shipped one for ``dynamics`` by default, else a checkpoint
    folder, a ``policy.npz`` file or an SB3 ``model.zip``; mirror-symmetrised unless ``mirror=False``.
    Missing or corrupt: :class:`CheckpointError`."""
    path = Path(path) if path is not None else shipped_checkpoint_dir(dynamics)
    if path.is_dir():
        path = path / POLICY_FILE
    if not path.is_file():
        raise CheckpointError(f"no low-level policy at {path}; {HOW_TO_GET_ONE}")
    if path.suffix == ".zip" and zipfile.is_zipfile(path) and "policy.pth" in zipfile.ZipFile(path).namelist():
        return _load_sb3_zip(path, mirror)
    return _load_npz(path, mirror)
