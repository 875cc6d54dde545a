"""``table-ensemble-draws`` (beyond the paper): is "three seeds of one intervention pipeline, flown by the
medoid" a recipe that meets issue 16's targets, or were the groups flown so far lucky ones?

``table-intervention-ensembles`` flies each intervention pipeline's seeds in disjoint groups of three in
seed order, two or three groups per pipeline; "2 of 2 groups meet every target" rests on two draws. This
table draws more groups of three from the same trained seeds (seeded, uniformly among the groups that table
did not fly), flies them the same way (``seed_ensemble_episodes``: each member proposes its subgoal, the
medoid flies) on the same episodes of sets (a)-(c), and counts per pipeline the groups of three that meet
all eight targets, the disjoint ones and the drawn ones apart. A drawn group shares members with the
others, so the draws are not new training runs: they measure how much the choice of three seeds matters,
given the seeds trained. Nothing is trained.

* ``table_ensemble_draws``: per pipeline, the groups of three meeting all eight targets and the targets
  each meets;
* ``table_ensemble_draws_detail``: each drawn group's success per target, beside its members' own.

Finished episodes are kept in ``build/`` as they end, so a killed run resumes; the records go to
``data/results/table_ensemble_draws.json`` at paper scale, and ``make figures`` redraws the tables from
them and the two tables they are set beside.

    figures/table_ensemble_draws{,_detail}.{md,csv,tex}
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from paper_repro.experiments import table_parts
from paper_repro.experiments import table_ensemble_sizes as tes
from paper_repro.experiments import table_intervention_ensembles as tie
from paper_repro.experiments import table_interventions as ti
from paper_repro.experiments import table_seed_ensembles as tse
from paper_repro.experiments.results_file import ResultsFile
from paper_repro.experiments.seed_ensemble_episodes import ENSEMBLE_SIZE, Ensemble

STEM = "table_ensemble_draws"
DETAIL = f"{STEM}_detail"
RESULTS = f"{STEM}.json"  # kept here, not in results.SCHEMAS (experiments/results_file.py says why)
RESULTS_FILE = ResultsFile(RESULTS, tse.SCHEMA, "table-ensemble-draws")
DRAWS_PER_PIPELINE = 2  # per pipeline: 8 groups of 360 episodes, about 40 min with 2 workers on 2 cores
DRAW_SEED = 16  # the RNG seed of the draws, fixed so that a rerun draws the same groups
HEADER = ["Pipeline", "Groups of three", "Groups", "Meeting all targets", "Targets met per group", "Mean"]


def read_results() -> dict[str, Any] | None:
    """The shipped records, validated; None when there are none yet."""
    return RESULTS_FILE.read()


def draws(per_pipeline: int = DRAWS_PER_PIPELINE, seed: int = DRAW_SEED) -> list[Ensemble]:
    """``per_pipeline`` groups of three of each intervention pipeline's trained seeds, drawn without replacement
    by one RNG seeded ``seed`` from the groups that table-intervention-ensembles does not fly; each group's seeds
    in order, the pipelines in table-interventions' order. Same trained seeds, same draws; one RNG draws for
    every pipeline in turn, so a seed trained for one pipeline changes the draws of the pipelines after it too."""
    if isinstance(per_pipeline, bool) or not isinstance(per_pipeline, int) or per_pipeline < 1:
        raise ValueError(f"per_pipeline = {per_pipeline!r} is not allowed: use a whole number >= 1")
    flown = {(e.variant, e.seeds) for e in tie.ensembles()}
    rng = np.random.default_rng(seed)
    out = []
    for label, module in ti.PIPELINES.items():
        found = module.seed_folders()
        candidates = [group for group in itertools.combinations(sorted(found), ENSEMBLE_SIZE)
                      if (label, group) not in flown]
        if not candidates:
            continue
        for index in sorted(rng.choice(len(candidates), size=min(per_pipeline, len(candidates)), replace=False)):
            group = candidates[int(index)]
            out.append(Ensemble(label, group, tuple(found[s] for s in group)))
    return out


def run(workers: int | None = None, episodes_per_area: int | None = None, layouts: int | None = None,
        fresh: bool = False) -> dict[str, Any]:
    """Fly every drawn group, write the tables and, at paper scale, the records."""
    per_area, n_layouts = table_parts.protocol(workers, episodes_per_area, layouts)
    found = draws()
    if not found:
        raise SystemExit(f"{STEM}: no intervention pipeline has a group of {ENSEMBLE_SIZE} trained RLPD seeds that "
                         "table-intervention-ensembles does not fly: make train-hl-interventions ARGS=\"--seed K\" "
                         "for K = 0 .. 3")
    return tse.measure_and_write(found, STEM, RESULTS_FILE, write, per_area, n_layouts, workers, fresh)


def targets_by_kind(raw: Mapping[str, Any], disjoint_raw: Mapping[str, Any] | None) -> dict[str, dict[str, list]]:
    """{pipeline: {"disjoint" / "drawn": [(targets met, targets) per group]}}: table-intervention-ensembles'
    groups (``disjoint_raw``, left out when made under another protocol than ``raw``'s) and this table's."""
    out: dict[str, dict[str, list]] = {label: {} for label in ti.PIPELINES}
    for kind, source in (("disjoint", disjoint_raw), ("drawn", raw)):
        for entry, met in tes.ensemble_targets(source, raw):
            if entry["variant"] in out:
                out[entry["variant"]].setdefault(kind, []).append(met)
    return {label: kinds for label, kinds in out.items() if kinds}


def kind_rows(by_kind: Mapping[str, Mapping[str, Sequence[tuple[int, int]]]]) -> list[list[Any]]:
    """Per pipeline: a row for its disjoint groups, one for its drawn groups and, with both, one for all."""
    rows = []
    for label, kinds in by_kind.items():
        rows += [tes.targets_row(label, kind, counts) for kind, counts in kinds.items()]
        if len(kinds) > 1:
            rows.append(tes.targets_row(label, "all", [c for counts in kinds.values() for c in counts]))
    return rows


def parts(raw: Mapping[str, Any]) -> list[table_parts.Part]:
    """Both tables (stem, header, rows, caption) from the drawn groups' records and those they are set beside."""
    detail = tse.rows(tse.records_by_ensemble(raw), tse.ensembles_of(raw), tse.members_in(raw, ti.read_results()))
    return [(STEM, HEADER, kind_rows(targets_by_kind(raw, tie.read_results())),
             "Intervention pipelines: groups of three seeds drawn at random, against the disjoint groups"),
            (DETAIL, tse.HEADER, detail, "Each drawn group of three intervention-trained seeds, per target")]


def notes(raw: Mapping[str, Any]) -> list[str]:
    protocol = raw["protocol"]
    members = "; ".join(f"{name} = {', '.join(e['members'])}" for name, e in raw["ensembles"].items())
    return [
        "Groups of three: disjoint, each pipeline's seeds in disjoint groups in seed order (table-intervention-"
        f"ensembles); drawn, {DRAWS_PER_PIPELINE} more per pipeline drawn uniformly without replacement from the "
        f"groups of its trained seeds that are not disjoint ones (RNG seed {DRAW_SEED}; this table); all, both. "
        f"Every group flies as one policy: at each HL step every member proposes its subgoal and the "
        f"{protocol['rule']} flies (agents/high_level/seed_ensemble.py). Drawn groups share members with the "
        f"others, so they are not new training runs. Drawn: {members}. Nothing is trained for them.",
        f"Episodes: table-colours' sets (a)-(c), {protocol['episodes_per_area']} episode(s) per area of the paper's "
        f"scene and {protocol['layouts']} held-out layouts per set, the same reset seeds and layouts as the tables "
        "set beside; groups whose records were made under another protocol are left out.",
        "Targets: issue 16's eight for a randomised policy, counted as table_interventions_seeds counts them "
        "(>= 59/60 seen, >= 18/20 on every unseen and occluded area of the paper's scene, >= 85 % on (b), >= 75 % on "
        "(c)). Mean: of the targets met per group. The detail table: each drawn group's own success per target beside "
        "its members' (data/results/table_interventions.json).",
    ]


def write(raw: Mapping[str, Any]) -> dict[str, Path]:
    """Both tables, printed and written under the shared notes."""
    return table_parts.write(STEM, parts(raw), notes(raw))


def from_results() -> dict[str, Path] | str:
    """The tables from the shipped records, or why not."""
    return table_parts.from_results(read_results(), write, RESULTS, "table-ensemble-draws")
