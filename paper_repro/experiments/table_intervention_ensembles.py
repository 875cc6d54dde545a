"""``table-intervention-ensembles`` (beyond the paper): do the intervention-trained seeds, flown three
together, meet issue 16's targets on every ensemble?

``table-interventions`` shows the intervention pipelines meeting all eight targets on some seeds and
not others, and the seeds that miss mostly miss different areas of the paper's scene. Where the
misses of a pipeline's seeds do not overlap, a vote among three of them should fly past each one's.
This table flies every
``table_interventions.PIPELINES`` pipeline's seeds as ``table-seed-ensembles`` flies the colour
pipelines' (``seed_ensemble_episodes``: each member proposes its subgoal, the medoid flies; the seeds
in disjoint groups of three in seed order, the rest left out) on the same episodes of sets (a)-(c),
and sets each ensemble beside its members' own records from ``table-interventions``. Nothing is
trained: an ensemble costs its members' RLPD runs.

Finished episodes are kept in ``build/`` as they end, so a killed run resumes; the records go to
``data/results/table_intervention_ensembles.json`` at paper scale, and ``make figures`` redraws the
table from them.

    figures/table_intervention_ensembles.{md,csv,tex}
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

from paper_repro.experiments import table_interventions as ti
from paper_repro.experiments import table_parts
from paper_repro.experiments import table_seed_ensembles as tse
from paper_repro.experiments.results_file import ResultsFile
from paper_repro.experiments.seed_ensemble_episodes import ENSEMBLE_SIZE, Ensemble
from paper_repro.report import tables

STEM = "table_intervention_ensembles"
SOURCE = "table-interventions"  # the command whose records hold the members' own flights
RESULTS = f"{STEM}.json"  # kept here, not in results.SCHEMAS (experiments/results_file.py says why)
RESULTS_FILE = ResultsFile(RESULTS, tse.SCHEMA, "table-intervention-ensembles")


def read_results() -> dict[str, Any] | None:
    """The shipped records, validated; None when there are none yet."""
    return RESULTS_FILE.read()


def ensembles(size: int = ENSEMBLE_SIZE) -> list[Ensemble]:
    """Every intervention pipeline's trained seeds in disjoint groups of ``size``, in seed order; each named by
    the pipeline's row label in table-interventions, so its members' names are their rows there."""
    out = []
    for label, module in ti.PIPELINES.items():
        found = list(module.seed_folders().items())
        for start in range(0, len(found) - size + 1, size):
            group = found[start:start + size]
            out.append(Ensemble(label, tuple(s for s, _ in group), tuple(f for _, f in group)))
    return out


def run(workers: int | None = None, episodes_per_area: int | None = None, layouts: int | None = None,
        fresh: bool = False) -> dict[str, Any]:
    """Evaluate every ensemble whose members are trained, write the table and, at paper scale, the records."""
    per_area, n_layouts = table_parts.protocol(workers, episodes_per_area, layouts)
    found = ensembles()
    if not found:
        raise SystemExit(f"{STEM}: no intervention pipeline has {ENSEMBLE_SIZE} trained RLPD seeds: make "
                         "train-hl-interventions ARGS=\"--seed K\" for K = 0, 1, 2")
    return tse.measure_and_write(found, STEM, RESULTS_FILE, write, per_area, n_layouts, workers, fresh)


def members_of(raw: Mapping[str, Any]) -> dict[str, list[dict] | None]:
    """Each member's own records in table-interventions' results file, by its row name there (None: not in it,
    made under another protocol, or of other weights)."""
    return tse.members_in(raw, ti.read_results())


def rows_from(raw: Mapping[str, Any]) -> list[list[Any]]:
    """The table's rows from a results file's records and the members' in table-interventions'."""
    return tse.rows(tse.records_by_ensemble(raw), tse.ensembles_of(raw), members_of(raw))


def write(raw: Mapping[str, Any]) -> dict[str, Path]:
    """The table from the ensembles' records and their members' (table-interventions')."""
    table_rows = rows_from(raw)
    print(tables.to_markdown(tse.HEADER, table_rows))
    return tables.write_table(STEM, tse.HEADER, table_rows, notes=tse.notes(raw, SOURCE),
                              caption="Intervention-trained seeds flown together, on issue 16's targets")


def from_results() -> dict[str, Path] | str:
    """The table from the shipped records, or why not."""
    return table_parts.from_results(read_results(), write, RESULTS, "table-intervention-ensembles")
