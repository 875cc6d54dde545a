"""Table-generalisation over RLPD seeds: each randomised policy trained with more than one seed.

One training run of a randomised policy says little: two seeds of the capsule policy, on the same
demos, trunk and budget, differ behind the paper's cylinder by every run against nearly none. This
table puts each variant's seeds side by side, per area of the paper's scene and per layout set, as
success rates over seeds (mean, stratified bootstrap interval, as the sweep's tables), and counts
the seeds that meet issue 16's targets for a randomised policy. It is drawn from table-generalisation's
records (``table_generalisation.run``, or ``make figures`` from ``data/results``): no episode is run.

    figures/table_seeds_generalisation.{md,csv,tex}
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, Mapping, Sequence

from paper_repro.experiments import results
from paper_repro.report import seeds as stats
from paper_repro.report import tables

Records = Sequence[Mapping[str, Any]]


@dataclasses.dataclass(frozen=True)
class Layout:
    """What this table takes from table-generalisation's (``table_generalisation.seeds_layout``), passed
    in so that the imports point one way: its variants, its row keys, and how records group into rows."""

    variants: Sequence[str]  # the randomised policies' row names (seed 0)
    seed_mark: str  # between a policy's name and its RLPD seed in another seed's row name
    seen: Sequence[str]  # row keys of the paper scene's seen areas
    unseen: Sequence[str]  # row keys of its unseen and occluded areas
    layout_sets: Sequence[str]  # row keys of the held-out layout sets
    label: Callable[[str], str]  # a row key's label
    group: Callable[[Records], Mapping[str, Records]]  # records by row key


STEM = "table_seeds_generalisation"
SEEN_GROUP = "seen (3 areas)"
HEADER = ["Set / area", "Policy", "Target", "Seeds", "Per seed (%)", "Mean (%)", "IQM (%)", "95 % interval (%)",
          "Seeds at target"]
# Issue 16's targets for a randomised policy, as success fractions: >= 59/60 on the seen areas
# together, >= 18/20 on every unseen area of the paper's scene (the occluded ones too), >= 85 % on
# (b), >= 75 % on (c). (d) is beyond the issue and has none.
UNSEEN_TARGET = 18 / 20
TARGETS = {SEEN_GROUP: 59 / 60, "held_out": 0.85, "held_out_capsule": 0.75}


def seed_of(name: str, variant: str, seed_mark: str) -> int | None:
    """The RLPD seed of a table row's policy name if it is ``variant`` (seed 0) or one of its seed
    rows (``table_generalisation.seed_label``), else None."""
    if name == variant:
        return 0
    prefix = f"{variant}{seed_mark}"
    tail = name[len(prefix):] if name.startswith(prefix) else ""
    return int(tail) if tail.isdigit() else None


def by_variant(by_policy: Mapping[str, Records | None], layout: Layout) -> dict[str, list[tuple[int, Records]]]:
    """{variant: [(seed, records), ...] in seed order} for each variant with records of two or more seeds."""
    out = {}
    for variant in layout.variants:
        found = [(seed, records) for name, records in by_policy.items() if records
                 for seed in [seed_of(name, variant, layout.seed_mark)] if seed is not None]
        if len(found) >= 2:
            out[variant] = sorted(found, key=lambda pair: pair[0])
    return out


def keys(layout: Layout) -> list[str]:
    """The rows' keys in order: every area of the paper's scene, the seen areas together after them,
    each layout set."""
    return [*layout.seen, SEEN_GROUP, *layout.unseen, *layout.layout_sets]


def _records_of(key: str, grouped: Mapping[str, Records], layout: Layout) -> list[Mapping[str, Any]]:
    """A row's records from one seed's records grouped by row key (the seen areas together for SEEN_GROUP)."""
    if key == SEEN_GROUP:
        return [r for area in layout.seen for r in grouped.get(area, [])]
    return list(grouped.get(key, []))


def target_of(key: str, layout: Layout) -> float | None:
    """The success fraction issue 16 asks of a randomised policy on a row (None: no target)."""
    if key in TARGETS:
        return TARGETS[key]
    return UNSEEN_TARGET if key in layout.unseen else None


EVERY_TARGET = "every target (% of targets met)"


def rows(by_policy: Mapping[str, Records | None], layout: Layout) -> list[list[Any]]:
    """One row per key and variant with several seeds: its target, per-seed success (%), the seeds'
    summary and how many seeds meet the target; then per variant the share of targets each seed meets."""
    out = []
    variants = by_variant(by_policy, layout)
    met_by: dict[str, list[list[bool]]] = {variant: [[] for _ in runs] for variant, runs in variants.items()}
    grouped = {variant: [layout.group(records) for _, records in runs] for variant, runs in variants.items()}
    for key in keys(layout):
        target = target_of(key, layout)
        label = f"(a) {SEEN_GROUP}" if key == SEEN_GROUP else layout.label(key)
        for variant in variants:
            counts = []
            for by_key in grouped[variant]:
                chosen = _records_of(key, by_key, layout)
                counts.append((sum(bool(r["success"]) for r in chosen), len(chosen)))
            if not any(n for _, n in counts):
                continue
            rates = [s / n if n else None for s, n in counts]
            hits = [n > 0 and s / n >= target - 1e-12 for s, n in counts] if target is not None else None
            for seed_hits, hit in zip(met_by[variant], hits or []):
                seed_hits.append(hit)
            out.append([label, variant, None if target is None else f">= {100 * target:.3g} %",
                        *stats.seed_cells(rates, scale=100.0),
                        None if hits is None else f"{sum(hits)} of {len(hits)}"])
    for variant, per_seed in met_by.items():
        if per_seed and per_seed[0]:
            shares = [sum(hits) / len(hits) for hits in per_seed]
            out.append([EVERY_TARGET, variant, f"all {len(per_seed[0])}", *stats.seed_cells(shares, scale=100.0),
                        f"{sum(all(hits) for hits in per_seed)} of {len(per_seed)}"])
    return out


def notes(variants: Mapping[str, Sequence[tuple[int, Records]]]) -> list[str]:
    seeds = "; ".join(f"{variant}: seeds {', '.join(str(s) for s, _ in runs)}" for variant, runs in variants.items())
    return [f"Each variant's RLPD seeds on the same demos, trunk and budget (make train-hl-randomised "
            f"ARGS=\"--seed K\"), seed 0 the shipped policy; per seed in seed order "
            f"({seeds or 'none with two seeds'}). "
            "Per seed: successes / episodes of its table-generalisation row, in %; (a) seen (3 areas): the three "
            "seen areas together.",
            "Target: issue 16's for a randomised policy (>= 59/60 seen, >= 18/20 on every unseen and occluded area "
            "of the paper's scene, >= 85 % on (b), >= 75 % on (c)); for randomised + capsule, (c) is its own "
            "family's held-out seeds, not a new shape.",
            "IQM: interquartile mean, shown with >= 5 seeds. 95 % interval: stratified bootstrap over seeds "
            "(Agarwal et al. 2021; 2000 resamples, fixed RNG seed), of the IQM where shown, else of the mean. "
            "Episodes and protocol: table_generalisation's."]


def write(by_policy: Mapping[str, Records | None], layout: Layout) -> dict[str, Any] | None:
    """Write the table from table-generalisation's records per policy (None: no variant has two seeds)."""
    variants = by_variant(by_policy, layout)
    if not variants:
        return None
    caption = "HL generalisation over RLPD seeds: the randomised policies trained more than once"
    return tables.write_table(STEM, HEADER, rows(by_policy, layout), notes=notes(variants), caption=caption)


def from_results(layout: Layout) -> dict[str, Any] | str:
    """The table from ``data/results``' table-generalisation records (or why it was skipped)."""
    raw = results.read(results.TABLE_GENERALISATION)
    if raw is None:
        return f"skipped: no data/results/{results.TABLE_GENERALISATION} (run make table-generalisation)"
    return write(records_by_policy(raw), layout) or "skipped: no randomised policy with two or more seeds in the records"


def records_by_policy(raw: Mapping[str, Any]) -> dict[str, list[dict]]:
    """A table-generalisation results file's records grouped by policy, in the order the file has them."""
    out: dict[str, list[dict]] = {}
    for record in raw["records"]:
        out.setdefault(record["policy"], []).append(record)
    return out
