"""Ship a trained SB3 model: the NumPy policy file the controller loads, plus the SB3 zip.

The shipped folder (``data/checkpoints/ll_sac_her/`` by default) holds:
  policy.npz     the actor's weights (``paper_repro.control.learned`` reads it; a few hundred kB)
  model.zip      the full SB3 model without its replay buffer (to fine-tune or inspect with SB3)
  config.json    the training configuration
  progress.csv   the run's learning curve
  summary.json   which run and step it came from and its validation figures
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any, Mapping

from paper_repro import atomic
from paper_repro.control.learned import POLICY_FILE, actor_layers, save_policy


def export_policy(model, out_dir: Path, metadata: Mapping[str, Any]) -> Path:
    """Write ``policy.npz`` and ``model.zip`` (no replay buffer) of ``model`` into ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    hidden, head = actor_layers(model)
    save_policy(out_dir / POLICY_FILE, hidden, head, dict(metadata))
    model.save(out_dir / "model.zip")  # SB3 never includes the replay buffer in save()
    return out_dir


def ship(source: Path, out_dir: Path, run_dir: Path, summary: Mapping[str, Any]) -> Path:
    """The exported policy plus the run's config, progress and summary as ``out_dir``: built in a
    temporary sibling and swapped in by one rename, so a kill never leaves a mixed shipped policy."""
    source, out_dir = Path(source), Path(out_dir)
    atomic.recover_dir(out_dir)
    with atomic.temporary_sibling(out_dir, directory=True) as staging:
        for name in (POLICY_FILE, "model.zip"):
            shutil.copyfile(source / name, staging / name)
        for name in ("config.json", "progress.csv"):
            shutil.copyfile(Path(run_dir) / name, staging / name)
        (staging / "summary.json").write_text(json.dumps(dict(summary), indent=2) + "\n")
        atomic.replace_dir(staging, out_dir)
    return out_dir
