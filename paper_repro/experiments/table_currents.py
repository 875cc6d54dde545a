"""``table-currents``: the shipped HL policy in cross-currents, the paper's "different water types" future work.

The policy trained in still water meets a steady current across its way to the goals (the start
looks down +x; the current flows along +y, to port) of 0.2 and 0.5 m/s. The current acts through
the relative velocity in the damping (``sim/hydrodynamics.py``). Protocol: ``table_tests``' goals
and seeds (the same goals in every condition), training fog 0.03, no sensor noise, 20 episodes
per area. Written:

  figures/table_currents.md|csv|tex        successes per area and current (95 % Wilson intervals)
  data/results/table_tests_currents.json   every episode
  figures/trajectories_currents.png        paths to the seen areas in the strongest current
"""

from __future__ import annotations

import dataclasses
from typing import Any, Sequence

from paper_repro import paths
from paper_repro.config import CROSS_CURRENTS, CURRENTS_PROTOCOL
from paper_repro.experiments import parallel, results, success_tables
from paper_repro.experiments.success_tables import SEEN, UNSEEN, cell, counts
from paper_repro.report import tables

STEM = "table_currents"
RESULTS_NAME = results.TABLE_TESTS_CURRENTS
PROTOCOL = CURRENTS_PROTOCOL  # CROSS_CURRENTS: m/s, along +y (world), across the start-to-goal direction (+x)


def current_vector(speed: float) -> tuple[float, float, float]:
    return (0.0, float(speed), 0.0)


def evaluate(speeds: Sequence[float] = CROSS_CURRENTS, episodes: int | None = None,
             workers: int | None = 1) -> list[dict[str, Any]]:
    """Episodes per area and current (``workers`` processes); each record carries its current."""
    protocol = PROTOCOL if episodes is None else dataclasses.replace(PROTOCOL, episodes_per_area=episodes,
                                                                      smoke_episodes_per_area=episodes)
    out = []
    for speed in speeds:
        records = success_tables.evaluate_protocol(protocol, current=current_vector(speed), workers=workers)
        out += [{**r.as_dict(), "current_m_s": list(current_vector(speed))} for r in records]
    return out


def rows(records: Sequence[dict[str, Any]], still: Sequence[dict[str, Any]] | None) -> list[list[Any]]:
    """One row per (current, seen/unseen): the areas' success cells; still water first if known."""
    conditions: list[tuple[str, Sequence[dict[str, Any]]]] = []
    if still:
        conditions.append(("none (table-tests)", still))
    for speed in sorted({r["current_m_s"][1] for r in records}):
        conditions.append((f"{speed:g} m/s across", [r for r in records if r["current_m_s"][1] == speed]))
    body = []
    for label, chosen in conditions:
        counted = counts(chosen)
        for kind, areas in (("seen", SEEN), ("unseen", UNSEEN)):
            body.append([label, kind] + [cell(*counted[a]) if a in counted else None for a in areas])
    return body


def run(workers: int | None = None) -> dict[str, Any]:
    """Evaluate in both currents (``workers`` processes, default one per core), write the table, the
    records and the figure."""
    parallel.check_workers(workers)
    records = evaluate(workers=workers)
    raw = {"protocol": {"seed": PROTOCOL.seed, **PROTOCOL.describe(),
                        "currents_m_s": [list(current_vector(s)) for s in CROSS_CURRENTS]},
           "ll_controller": success_tables.ll_controller_name(), "records": records}
    written_results = results.write(RESULTS_NAME, raw, default=str)
    still = (results.read(results.TABLE_TESTS) or {}).get("records")
    header = ["Current", "Goals", *[f"{a} / {b}" for a, b in zip(SEEN, UNSEEN)]]
    notes = ["Ours: the shipped HL policy (trained in still water); a steady current along +y (world), across the "
             "start-to-goal direction; goals and seeds of table_tests, fog 0.03, no sensor noise.",
             "Columns: seen area / unseen area in the same column (near cube / behind cube, behind cone / far behind "
             "cone, near cylinder / behind cylinder). Cells: successes/episodes (95 % Wilson score interval).",
             "The paper has no currents: this extends its 'different water types' future work."]
    written = tables.write_table(STEM, header, rows(records, still), caption="HL success rates in cross-currents",
                                 notes=notes)
    strongest = max(CROSS_CURRENTS)
    picture = success_tables.trajectory_figure([r for r in records if r["current_m_s"][1] == strongest],
                                               SEEN, f"Seen goal areas, {strongest:g} m/s cross-current",
                                               paths.figures_dir() / "trajectories_currents.png")
    for label, *cells in rows(records, None):
        print(f"  {label}: {cells}")
    for path in [*written.values(), written_results, picture]:
        print(f"  wrote {path}")
    return {"records": written_results, "table": written, "figure": picture}
