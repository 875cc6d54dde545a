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
    """Copy an exported policy folder plus the run's config and progress into ``out_dir``."""
    source, out_dir = Path(source), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    for name in (POLICY_FILE, "model.zip"):
        shutil.copyfile(source / name, out_dir / name)
    for name in ("config.json", "progress.csv"):
        shutil.copyfile(Path(run_dir) / name, out_dir / name)
    (out_dir / "summary.json").write_text(json.dumps(dict(summary), indent=2) + "\n")
    return out_dir
