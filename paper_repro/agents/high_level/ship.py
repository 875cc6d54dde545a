"""``make ship-hl``: the one step that replaces the shipped HL policy, explicitly and atomically.

Training never touches ``data/checkpoints/hl_rlpd/`` (git-tracked at paper scale): the best
policy stays inside the run's verified checkpoint. Shipping loads that policy first (header,
trunk digest, finite weights), then builds the new folder beside the old one (policy.npz,
encoder.npz, a manifest) and swaps it in with one rename, so an interrupted ship leaves the
old policy, never a mix. A finished ``train-hl`` run at paper scale ships itself this way.
"""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import numpy as np

from paper_repro import manifest, paths, runlock
from paper_repro.agents.high_level import checkpoint, encoder
from paper_repro.agents.high_level import policy as policy_lib
from paper_repro.agents.high_level.checkpoint import CHECKPOINT_DIR, load_checkpoint
from paper_repro.config import HLTrainConfig
from paper_repro.validate import read_npz

CARRIED = ("encoder.json",)  # the trunk's pretraining report, kept while the trunk is the same


def weights_sha(path: Path) -> str | None:
    """A digest of the trunk's weight arrays alone (not its metadata, which names paths), computed
    here so trunks written before metadata carried a digest compare too."""
    if not path.exists():
        return None
    arrays = read_npz(path, checkpoint.FIX)
    digest = hashlib.sha256()
    for key in sorted(k for k in arrays if k != "__metadata__"):
        digest.update(key.encode())
        digest.update(np.ascontiguousarray(arrays[key]).tobytes())
    return digest.hexdigest()


def ship(run: str | Path, target: str | Path | None = None) -> Path:
    """Replace ``target`` (default ``policy.output_dir()``) with the best policy of ``run``."""
    run = Path(run)
    saved = load_checkpoint(run)
    source = run / CHECKPOINT_DIR
    if saved is None or not (source / checkpoint.POLICY_FILE).exists():
        raise checkpoint.CheckpointError(f"{run}: no checkpoint with an evaluated policy yet; train longer "
                                         "(make train-hl resumes) before shipping")
    policy = policy_lib.load_policy(source)  # refuses a policy that would not load once shipped
    target = Path(target) if target is not None else policy_lib.output_dir()
    same_trunk = weights_sha(target / encoder.ENCODER_FILE) == weights_sha(source / encoder.ENCODER_FILE)
    with manifest.staged(target, int(policy.metadata.get("env_steps") or 0), run=paths.portable(run)) as folder:
        for name in (checkpoint.POLICY_FILE, encoder.ENCODER_FILE):
            shutil.copy2(source / name, folder / name)
        for name in CARRIED:
            if same_trunk and (target / name).is_file():
                shutil.copy2(target / name, folder / name)
    return target


def main(run_name: str | None = None) -> None:
    """``ship-hl`` command: ship the best policy of a run (default: the configured run)."""
    run = paths.runs_dir() / (run_name or HLTrainConfig.for_scale().run_name)
    if not run.is_dir():
        raise SystemExit(f"ship-hl: no run folder {run}; train one with `make train-hl`")
    with runlock.hold(run):  # not while a trainer swaps the run's checkpoint
        target = ship(run)
    header, _ = checkpoint.load_policy_arrays(target / checkpoint.POLICY_FILE)
    print(f"ship-hl: {target} now holds the best policy of {run} ({header.get('env_steps')} env steps, "
          f"evaluation success {header.get('eval_success_rate')})")
