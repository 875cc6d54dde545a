"""The episodes of ``table-clearance``: the clearance-shaped pipeline's seeds on table-colours' sets (a)-(c).

Kept apart from the table, which draws rows and notes from these records: the records' code key
(``table_generalisation.code_key``) hashes this module's import closure, the code that decides an
episode, so an edit to how the table reads does not throw the episodes away. The episodes and their
flight are table-colours' (``table_colours.evaluate``), so a record here and the colour twin's there
differ only by the policy that flew.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

from paper_repro.experiments import table_colours as tc
from paper_repro.experiments import table_generalisation as tg
from paper_repro.experiments.seed_ensemble_episodes import episodes  # table-colours' sets (a)-(c)

STEM = "clearance_episodes"


def measure(folders: Mapping[str, Path], per_area: int, layouts: int, workers: int | None, checkpoint: Path,
            fresh: bool = False, committed: Mapping[str, Any] | None = None) -> tuple[dict, str, dict[str, list[dict]]]:
    """Every policy of ``folders`` ({row name: folder}) on the episodes, reusing finished ones (``checkpoint``,
    ``committed``): (protocol, the records' fingerprint, {row name: records})."""
    specs = episodes(per_area, layouts)
    protocol = {**tg.protocol_of(per_area, layouts), "sets": list(specs)}
    store = tg.Checkpoint(protocol, path=checkpoint, fresh=fresh, code=tg.code_key(STEM), committed=committed)
    return protocol, store.fingerprint, {name: tc.evaluate(folder, specs, workers, store)
                                         for name, folder in folders.items()}
