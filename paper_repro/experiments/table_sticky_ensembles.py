"""``table-sticky-ensembles`` (beyond the paper): does an ensemble that keeps flying one member meet the
targets that the medoid's step-by-step vote misses?

The medoid rule hands the subgoal from member to member within an episode, and the ensembles of
``table-intervention-ensembles`` and ``table-ensemble-sizes`` miss some targets that most or all of their
members meet alone: the vote stitches several members' plans round an obstacle into a path none of them
flies. This table flies the same ensembles (each intervention pipeline's seeds all together, and three at a
time) by the sticky medoid rule (``agents.high_level.sticky_ensemble``: the
member flown keeps flying while it stays in the central half of the committee) on the same episodes of
sets (a)-(c), and sets each beside its medoid records from those two tables, target by target.

Nothing is trained. Finished episodes are kept in ``build/`` as they end, so a killed run resumes; the
records go to ``data/results/table_sticky_ensembles.json`` at paper scale, and ``make figures`` redraws
the table from them and the medoid records.

    figures/table_sticky_ensembles.{md,csv,tex}
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

from paper_repro.experiments import generalisation_seeds as gs
from paper_repro.experiments import sticky_ensemble_episodes, table_parts
from paper_repro.experiments import table_ensemble_sizes as tes
from paper_repro.experiments import table_intervention_ensembles as tie
from paper_repro.experiments import table_interventions as ti
from paper_repro.experiments import table_seed_ensembles as tse
from paper_repro.experiments.results_file import ResultsFile
from paper_repro.experiments.seed_ensemble_episodes import Ensemble
from paper_repro.experiments.success_tables import cell
from paper_repro.report import tables

STEM = "table_sticky_ensembles"
RESULTS = f"{STEM}.json"  # kept here, not in results.SCHEMAS (experiments/results_file.py says why)
RESULTS_FILE = ResultsFile(RESULTS, tse.SCHEMA, "table-sticky-ensembles")
HEADER = ["Set / area", "Ensemble", "Target", "Medoid", "Medoid at target", "Sticky medoid", "Sticky at target"]
MEDOID_SOURCES = ("table-intervention-ensembles", "table-ensemble-sizes")


def read_results() -> dict[str, Any] | None:
    """The shipped records, validated; None when there are none yet."""
    return RESULTS_FILE.read()


def ensembles() -> list[Ensemble]:
    """``table-ensemble-sizes``' committees (where the medoid's stitching showed first), then
    ``table-intervention-ensembles``' ensembles of three."""
    return [*tes.committees(), *tie.ensembles()]


def run(workers: int | None = None, episodes_per_area: int | None = None, layouts: int | None = None,
        fresh: bool = False) -> dict[str, Any]:
    """Fly every ensemble by the sticky rule, write the table and, at paper scale, the records."""
    per_area, n_layouts = table_parts.protocol(workers, episodes_per_area, layouts)
    found = ensembles()
    if not found:
        raise SystemExit(f"{STEM}: no intervention pipeline has three trained RLPD seeds: make "
                         "train-hl-interventions ARGS=\"--seed K\" for K = 0, 1, 2")
    return tse.measure_and_write(found, STEM, RESULTS_FILE, write, per_area, n_layouts, workers, fresh,
                                 flight=sticky_ensemble_episodes)


def medoid_records(raw: Mapping[str, Any], sources: Sequence[Mapping[str, Any] | None]) -> dict[str, list[dict]]:
    """{ensemble name: its medoid records} from ``sources`` (table-intervention-ensembles' and
    table-ensemble-sizes' results files), for the same members and protocol as ``raw``'s."""
    out: dict[str, list[dict]] = {}
    for source in sources:
        if not tse.same_protocol(source, raw):
            continue
        by_ensemble = tse.records_by_ensemble(source)
        for name, theirs in source["ensembles"].items():
            entry = raw["ensembles"].get(name)
            if entry is not None and entry["member_keys"] == theirs["member_keys"]:
                out[name] = by_ensemble[name]
    return out


def _success(key: str, records: Sequence[Mapping[str, Any]], layout: gs.Layout) -> tuple[int, int]:
    chosen = tse._records_of(key, layout.group(records), layout)  # generalisation_seeds' row selection
    return sum(bool(r["success"]) for r in chosen), len(chosen)


def rows(sticky: Mapping[str, Sequence[dict]], medoid: Mapping[str, Sequence[dict]]) -> list[list[Any]]:
    """Per target and ensemble: the medoid's success and the sticky rule's; then the targets each met."""
    layout = ti.seeds_layout()
    met: dict[str, tuple[list[bool], list[bool]]] = {}
    out = []
    for key in gs.keys(layout):
        target = gs.target_of(key, layout)
        label = f"(a) {gs.SEEN_GROUP}" if key == gs.SEEN_GROUP else layout.label(key)
        for name, records in sticky.items():
            cells = []
            for rule, own in enumerate((medoid.get(name), records)):
                successes, episodes = _success(key, own, layout) if own else (0, 0)
                hit = None if target is None or not episodes else successes / episodes >= target - 1e-12
                if hit is not None:
                    met.setdefault(name, ([], []))[rule].append(hit)
                cells += [cell(successes, episodes) if episodes else None,
                          None if hit is None else ("yes" if hit else "no")]
            if cells[2] is not None:
                out.append([label, name, None if target is None else f">= {100 * target:.3g} %", *cells])
    for name, (by_medoid, by_sticky) in met.items():
        out.append([gs.EVERY_TARGET, name, f"all {len(by_sticky)}", _share(by_medoid) if by_medoid else None,
                    ("yes" if all(by_medoid) else "no") if by_medoid else None,
                    _share(by_sticky), "yes" if all(by_sticky) else "no"])
    return out


def _share(hits: Sequence[bool]) -> str:
    return f"{sum(hits)} of {len(hits)} ({100 * sum(hits) / len(hits):.3g} %)"


def rows_from(raw: Mapping[str, Any]) -> list[list[Any]]:
    """The table's rows from a results file's records and the medoid's in its two source tables."""
    return rows(tse.records_by_ensemble(raw), medoid_records(raw, (tie.read_results(), tes.read_results())))


def notes(raw: Mapping[str, Any]) -> list[str]:
    protocol = raw["protocol"]
    by_ensemble = tse.records_by_ensemble(raw)
    switches = "; ".join(f"{name}: {sum(r['switches'] for r in recs) / len(recs):.2g}"
                         for name, recs in by_ensemble.items() if recs)
    return [
        "Each ensemble: RLPD seeds of one table-interventions pipeline (same demos, trunk and budget), three at a time "
        "in seed order (table-intervention-ensembles) or all of them (table-ensemble-sizes), flown as one policy. "
        "Medoid: at each HL step the member whose subgoal lies nearest the others' flies (those tables' records). "
        f"Sticky medoid ({protocol['rule']}, agents/high_level/sticky_ensemble.py): the first step flies the medoid; "
        "each later step flies the member flown before while its summed distance to the others' subgoals is at most "
        "the median member's, else that step's medoid, which is then followed. Nothing is trained.",
        f"Episodes: table-colours' sets (a)-(c), {protocol['episodes_per_area']} episode(s) per area of the paper's "
        f"scene and {protocol['layouts']} held-out layouts per set, the same reset seeds and layouts for both rules; "
        "successes / episodes, 95 % Wilson interval (a dash: no medoid record for these members and protocol; make "
        f"{' / make '.join(MEDOID_SOURCES)}).",
        "Target: issue 16's for a randomised policy (>= 59/60 seen, >= 18/20 on every unseen and occluded area of the "
        "paper's scene, >= 85 % on (b), >= 75 % on (c)); the last rows: the targets each rule meets. Changes of the "
        f"member followed per episode under the sticky rule, mean: {switches or 'none'}.",
    ]


def write(raw: Mapping[str, Any]) -> dict[str, Path]:
    """The table from the sticky records and the medoid's."""
    table_rows = rows_from(raw)
    print(tables.to_markdown(HEADER, table_rows))
    return tables.write_table(STEM, HEADER, table_rows, notes=notes(raw),
                              caption="Seed ensembles that commit to a member: the sticky medoid against the medoid")


def from_results() -> dict[str, Path] | str:
    """The table from the shipped records, or why not."""
    return table_parts.from_results(read_results(), write, RESULTS, "table-sticky-ensembles")
