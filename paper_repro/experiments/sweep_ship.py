"""Ship the sweep's per-seed policies: ``data/checkpoints/sweep/<kind>_seed<k>/``, small enough to commit.

A sweep trial trains in ``data/runs/sweep/<kind>_seed<k>/`` (ignored by git: replay buffers,
agent states, demos). What a reader needs to check a per-seed number is the policy that
produced it, so each finished trial's evaluated policy is copied here:

* ``ll``: the run's best actor (``best/policy.npz``, ~85 kB; the NumPy controller of
  ``control.learned`` loads it) with the run's ``config.json`` and ``progress.csv``.
* ``hl``: the run's policy (``policy.npz``, ~80 kB) and a ``trunk.json`` naming the shared
  frozen trunk (``data/checkpoints/hl_rlpd/encoder.npz``) and its sha256, instead of a 19.7 MB
  copy of it per seed (every HL seed trains on that one trunk: ``sweep.py`` says why).
  ``agents.high_level.policy.load_policy`` follows the reference and refuses a trunk whose
  sha256 differs.

Each folder is built aside and swapped in whole with its manifest (``manifest.staged``), so a
kill leaves the previous copy or the new one. Only paper-scale runs write under ``data/``;
other scales write under ``build/<scale>/`` (``paths.checkpoints_dir``).
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

from paper_repro import atomic, manifest, paths
from paper_repro.agents.high_level import checkpoint as hl_checkpoint
from paper_repro.agents.high_level import encoder
from paper_repro.control import learned
from paper_repro.experiments import sweep_trials

SHIPPED_TRUNK = f"checkpoints/{encoder.SHIPPED_DIR}/{encoder.ENCODER_FILE}"  # below data/, as paths.shipped reads it
LL_RUN_FILES = ("config.json", "progress.csv")  # beside the policy: what trained it, and its learning curve


def shipped_dir(kind: str, seed: int) -> Path:
    return paths.checkpoints_dir() / "sweep" / sweep_trials.trial_name(kind, seed)


def _resolve(portable: str) -> Path:
    """A path the trial recorded with ``paths.portable`` (relative to the root), as a path here."""
    path = Path(portable)
    return path if path.is_absolute() else paths.root() / path


def ship_ll(seed: int, result: dict[str, Any]) -> Path:
    run = _resolve(result["training"]["run"])
    source = run / "best" / learned.POLICY_FILE
    if not source.is_file():
        raise FileNotFoundError(f"sweep ship: {source} is missing; the trial's run folder is not on this machine "
                                "(a cluster node keeps it) or was removed")
    with manifest.staged(shipped_dir("ll", seed), int(result["training"]["best_env_steps"] or 0),
                         trial=result["trial"]) as folder:
        shutil.copy2(source, folder / learned.POLICY_FILE)
        for name in LL_RUN_FILES:
            if (run / name).is_file():
                shutil.copy2(run / name, folder / name)
    return shipped_dir("ll", seed)


def ship_hl(seed: int, result: dict[str, Any]) -> Path:
    policy_dir = _resolve(result["hl"]["policy"])
    source = policy_dir / hl_checkpoint.POLICY_FILE
    if not source.is_file():
        raise FileNotFoundError(f"sweep ship: {source} is missing; the trial's run folder is not on this machine "
                                "(a cluster node keeps it) or was removed")
    trunk = paths.shipped(SHIPPED_TRUNK)
    run_trunk = policy_dir / encoder.ENCODER_FILE
    if run_trunk.is_file() and manifest.sha256(run_trunk) != manifest.sha256(trunk):
        raise hl_checkpoint.CheckpointError(
            f"sweep ship: {run_trunk} is not the shared trunk {trunk} (re-pretrained since the sweep ran?); "
            "ship this seed with its own trunk by hand or rerun it")
    with manifest.staged(shipped_dir("hl", seed), int(result["training"].get("env_steps") or 0),
                         trial=result["trial"]) as folder:
        shutil.copy2(source, folder / hl_checkpoint.POLICY_FILE)
        atomic.write_json(folder / hl_checkpoint.SHARED_TRUNK_FILE,
                          {"trunk": SHIPPED_TRUNK, "sha256": manifest.sha256(trunk)}, indent=1)
    return shipped_dir("hl", seed)


SHIPPERS = {"ll": ship_ll, "hl": ship_hl}


def ship(kind: str, seed: int, result: dict[str, Any]) -> Path:
    """Copy one finished trial's evaluated policy into ``checkpoints/sweep/``."""
    return SHIPPERS[kind](seed, result)
