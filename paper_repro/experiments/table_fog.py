"""``table-fog``: HL success rates in fog 0.1 with noise on every sensor but the sonar.

Protocol (``config.FOG_PROTOCOL``): fog 0.1 (training saw 0.03) and the paper's noise preset
without its sonar noise; the paper ran 22 episodes to the seen areas and far behind the cone,
20 elsewhere, and so do we, on ``table_tests``' goals (``success_tables``). Writes

  figures/table_tests_fog.md|csv|tex   successes per area (95 % Wilson intervals), paper beside ours
  data/results/table_tests_fog.json    the per-episode records
  figures/trajectories_seen_fog.png    top-down paths to the seen goal areas
"""

from __future__ import annotations

from typing import Any

from paper_repro.config import FOG_PROTOCOL
from paper_repro.experiments import paper_numbers, parallel, results, success_tables

STEM = "table_tests_fog"
RESULTS_NAME = results.TABLE_TESTS_FOG
PROTOCOL = FOG_PROTOCOL


def run(record: bool = False, workers: int | None = None) -> dict[str, Any]:
    """``table-fog``: the success table in fog 0.1 and noise (``workers``: as table-noise)."""
    parallel.check_workers(workers)
    records = success_tables.evaluate_protocol(PROTOCOL, STEM if record else None, workers=workers)
    out = success_tables.write_condition(STEM, RESULTS_NAME, PROTOCOL, records, paper_numbers.TESTS_FOG,
                                         "HL success rates with fog 0.1 and sensor noise except the sonar's (paper vs ours)",
                                         "trajectories_seen_fog.png", "Seen goal areas, fog 0.1 + noise")
    success_tables.print_counts(out["counts"])
    return out
