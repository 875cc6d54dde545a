"""A training variant's own settings kept in its run folder, so a resume cannot change them midway.

A run's ``config.json`` hash covers ``HLTrainConfig``; a variant that trains with something outside
it (clearance shaping, an intervention rule) writes that to a file of its own at the start and
refuses a resume with other numbers.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping

from paper_repro import atomic
from paper_repro.config import ConfigError


def keep(path: Path, wanted: Mapping[str, Any], what: str, fresh: bool) -> None:
    """Refuse to resume a run whose ``path`` holds other settings than ``wanted`` (``what`` names them in
    the error); write them for a new run, or with ``fresh``."""
    wanted = dict(wanted)
    if path.exists() and not fresh:
        found = json.loads(path.read_text())
        if found != wanted:
            raise ConfigError(f"{path.parent} was trained with {what} {found}, not {wanted}: resume it "
                              "with those numbers or start over (--fresh)")
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic.write_json(path, wanted)
