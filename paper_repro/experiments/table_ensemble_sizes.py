"""``table-ensemble-sizes`` (beyond the paper): does a larger committee of one pipeline's RLPD seeds meet
issue 16's eight targets where three seeds together do not?

``table-intervention-ensembles`` flies each intervention pipeline's seeds three at a time, and some of those
ensembles still miss a target that most of their members meet. A vote among three has one seed to spare;
a committee of every trained seed of a pipeline (six or nine) has more. This table flies each intervention
pipeline's seeds all together (``seed_ensemble_episodes``: each member proposes its subgoal, the medoid
flies) on the same episodes of sets (a)-(c), and sets the committee beside its members alone
(``table-interventions``) and in threes (``table-intervention-ensembles``):

* ``table_ensemble_sizes``: per pipeline and committee size, how many committees meet all eight targets
  and the targets each meets;
* ``table_ensemble_sizes_detail``: each whole-pipeline committee's success per target, beside its members'.

Nothing is trained. Finished episodes are kept in ``build/`` as they end, so a killed run resumes; the
records go to ``data/results/table_ensemble_sizes.json`` at paper scale, and ``make figures`` redraws the
tables from them and the two tables they are set beside.

    figures/table_ensemble_sizes{,_detail}.{md,csv,tex}
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

from paper_repro.experiments import figure_targets, table_parts
from paper_repro.experiments import generalisation_seeds as gs
from paper_repro.experiments import table_intervention_ensembles as tie
from paper_repro.experiments import table_interventions as ti
from paper_repro.experiments import table_seed_ensembles as tse
from paper_repro.experiments.results_file import ResultsFile
from paper_repro.experiments.seed_ensemble_episodes import ENSEMBLE_SIZE, Ensemble
from paper_repro.report import seeds as stats

STEM = "table_ensemble_sizes"
DETAIL = f"{STEM}_detail"
RESULTS = f"{STEM}.json"  # kept here, not in results.SCHEMAS (experiments/results_file.py says why)
RESULTS_FILE = ResultsFile(RESULTS, tse.SCHEMA, "table-ensemble-sizes")
HEADER = ["Pipeline", "Seeds per policy", "Policies", "Meeting all targets", "Targets met per policy", "Mean"]


def read_results() -> dict[str, Any] | None:
    """The shipped records, validated; None when there are none yet."""
    return RESULTS_FILE.read()


def committees() -> list[Ensemble]:
    """Each intervention pipeline's trained seeds, all of them as one committee, for every pipeline with more
    seeds than an ensemble of ``table-intervention-ensembles`` holds; named by the pipeline's row label there."""
    out = []
    for label, module in ti.PIPELINES.items():
        found = list(module.seed_folders().items())
        if len(found) > ENSEMBLE_SIZE:
            out.append(Ensemble(label, tuple(s for s, _ in found), tuple(f for _, f in found)))
    return out


def run(workers: int | None = None, episodes_per_area: int | None = None, layouts: int | None = None,
        fresh: bool = False) -> dict[str, Any]:
    """Fly every committee, write the tables and, at paper scale, the records."""
    per_area, n_layouts = table_parts.protocol(workers, episodes_per_area, layouts)
    found = committees()
    if not found:
        raise SystemExit(f"{STEM}: no intervention pipeline has more than {ENSEMBLE_SIZE} trained RLPD seeds: make "
                         "train-hl-interventions ARGS=\"--seed K\" for K = 0 .. 3")
    return tse.measure_and_write(found, STEM, RESULTS_FILE, write, per_area, n_layouts, workers, fresh)


def targets_by_size(raw: Mapping[str, Any], singles: Mapping[str, Any] | None,
                    threes: Mapping[str, Any] | None) -> dict[str, dict[int, list[tuple[int, int]]]]:
    """{pipeline: {seeds per policy: [(targets met, targets) per policy]}}: its seeds alone (``singles``,
    table-interventions' records), three together (``threes``, table-intervention-ensembles') and all together
    (``raw``, this table's); a source made under another protocol than ``raw``'s is left out."""
    layout = ti.seeds_layout()
    out: dict[str, dict[int, list[tuple[int, int]]]] = {label: {} for label in ti.PIPELINES}
    if tse.same_protocol(singles, raw):
        for variant, runs in gs.by_variant(figure_targets.benchmark_records(singles), layout).items():
            if variant in out:
                out[variant][1] = [figure_targets.targets_met(records, layout) for _, records in runs]
    for source in (threes, raw):
        for entry, met in ensemble_targets(source, raw):
            if entry["variant"] in out:
                out[entry["variant"]].setdefault(len(entry["seeds"]), []).append(met)
    return {label: dict(sorted(sizes.items())) for label, sizes in out.items() if sizes}


def ensemble_targets(source: Mapping[str, Any] | None, raw: Mapping[str, Any]) -> list[tuple[dict, tuple[int, int]]]:
    """Each ensemble of ``source`` (an ensembles table's results file) that has records, with (targets met,
    targets); none when ``source`` is missing or was flown under another protocol than ``raw``."""
    if not tse.same_protocol(source, raw):
        return []
    layout = ti.seeds_layout()
    by_ensemble = tse.records_by_ensemble(source)
    return [(entry, figure_targets.targets_met(by_ensemble[name], layout))
            for name, entry in source["ensembles"].items() if by_ensemble.get(name)]


def size_rows(by_size: Mapping[str, Mapping[int, Sequence[tuple[int, int]]]]) -> list[list[Any]]:
    """One row per pipeline and committee size."""
    return [targets_row(label, size, counts) for label, sizes in by_size.items() for size, counts in sizes.items()]


def targets_row(label: str, kind: Any, counts: Sequence[tuple[int, int]]) -> list[Any]:
    """One pipeline's policies of one kind (``counts``: (targets met, targets) per policy): how many there are,
    how many meet every target, the targets each meets and their mean."""
    met = [m for m, _ in counts]
    every = sum(m == total for m, total in counts)
    return [label, kind, len(counts), f"{every} of {len(counts)}", ", ".join(str(m) for m in met),
            stats.format_number(sum(met) / len(met))]


def parts(raw: Mapping[str, Any]) -> list[table_parts.Part]:
    """Both tables (stem, header, rows, caption) from the committees' records and those they are set beside."""
    singles = ti.read_results()
    detail = tse.rows(tse.records_by_ensemble(raw), tse.ensembles_of(raw), tse.members_in(raw, singles))
    return [(STEM, HEADER, size_rows(targets_by_size(raw, singles, tie.read_results())),
             "Intervention pipelines: issue 16's targets against the seeds per policy"),
            (DETAIL, tse.HEADER, detail, "Every seed of an intervention pipeline flown as one committee, per target")]


def notes(raw: Mapping[str, Any]) -> list[str]:
    protocol = raw["protocol"]
    members = "; ".join(f"{name} = {', '.join(e['members'])}" for name, e in raw["ensembles"].items())
    return [
        "Seeds per policy: 1, a pipeline's RLPD seeds alone (table-interventions); 3, its seeds in disjoint groups of "
        "three in seed order (table-intervention-ensembles); more, every trained seed of the pipeline flown as one "
        f"committee (this table). A committee flies as an ensemble does: at each HL step every member proposes its "
        f"subgoal and the {protocol['rule']} flies (agents/high_level/seed_ensemble.py). Committees: {members}. "
        "Nothing is trained for them.",
        f"Episodes: table-colours' sets (a)-(c), {protocol['episodes_per_area']} episode(s) per area of the paper's "
        f"scene and {protocol['layouts']} held-out layouts per set, the same reset seeds and layouts as the tables "
        "set beside; a size whose records were made under another protocol is left out.",
        "Targets: issue 16's eight for a randomised policy, counted as table_interventions_seeds counts them "
        "(>= 59/60 seen, >= 18/20 on every unseen and occluded area of the paper's scene, >= 85 % on (b), >= 75 % on "
        "(c)). Mean: of the targets met per policy. The detail table: each committee's own success per target beside "
        "its members' (data/results/table_interventions.json).",
    ]


def write(raw: Mapping[str, Any]) -> dict[str, Path]:
    """Both tables, printed and written under the shared notes."""
    return table_parts.write(STEM, parts(raw), notes(raw))


def from_results() -> dict[str, Path] | str:
    """The tables from the shipped records, or why not."""
    return table_parts.from_results(read_results(), write, RESULTS, "table-ensemble-sizes")
