"""``figures/generalisation_targets.png`` (beyond the paper): how many of issue 16's eight targets each
RLPD seed of every randomised pipeline meets.

Four tables list the targets seed by seed (``table_seeds_generalisation``, ``table_colours_seeds``,
``table_clearance_seeds``, ``table_interventions_seeds``), one per results file. Issue 16 turns on one number per seed, the targets
met, and on its spread over seeds; this figure puts every pipeline trained with two or more seeds
side by side on it: a dot per seed, the mean (IQM from five seeds) and its 95 % bootstrap interval.
It reads the shipped records only (``make figures``) and counts the targets as the tables do
(``generalisation_seeds.target_of``).
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from paper_repro import paths
from paper_repro.experiments import generalisation_seeds as gs
from paper_repro.experiments import results, table_clearance, table_interventions
from paper_repro.experiments import table_colours as tc
from paper_repro.experiments import table_generalisation as tg
from paper_repro.report import plots, seeds

FIGURE = "generalisation_targets.png"
OWN_FAMILY = tg.CAPSULES  # trained on (c)'s family: the capsule is not a new shape to it

Source = tuple[Mapping[str, Any] | None, Callable[[Mapping[str, Any]], Mapping[str, Sequence[dict]]], gs.Layout]


def benchmark_records(raw: Mapping[str, Any]) -> dict[str, list[dict]]:
    """A table-colours-style file's records by policy, on sets (a)-(c) only (its diagnostics left out)."""
    return {name: [r for r in records if r["set"] in tc.SETS]
            for name, records in tc.by_policy_of(raw).items() if records}


def sources() -> list[Source]:
    """(results, records by policy, layout) of each table over seeds, in the order their pipelines were built."""
    return [(results.read(results.TABLE_GENERALISATION), gs.records_by_policy, tg.seeds_layout()),
            (results.read(results.TABLE_COLOURS), benchmark_records, tc.seeds_layout()),
            (table_clearance.read_results(), benchmark_records, table_clearance.seeds_layout()),
            (table_interventions.read_results(), benchmark_records, table_interventions.seeds_layout())]


def targets_met(records: Sequence[Mapping[str, Any]], layout: gs.Layout) -> tuple[int, int]:
    """(targets met, targets) of one seed's records: each row key with a target, the seen areas together."""
    grouped = layout.group(records)
    met = total = 0
    for key in gs.keys(layout):
        target = gs.target_of(key, layout)
        if target is None:
            continue
        chosen = [r for area in layout.seen for r in grouped.get(area, [])] if key == gs.SEEN_GROUP \
            else list(grouped.get(key, []))
        total += 1
        met += bool(chosen) and sum(bool(r["success"]) for r in chosen) / len(chosen) >= target - 1e-12
    return met, total


def pipelines(found: Sequence[Source] | None = None) -> dict[str, list[tuple[int, int]]]:
    """{pipeline: [(targets met, targets) per seed, in seed order]} of every pipeline with two or more
    seeds; a pipeline in two results files is taken from the first."""
    out: dict[str, list[tuple[int, int]]] = {}
    for raw, by_policy_of, layout in sources() if found is None else found:
        if raw is None:
            continue
        for variant, runs in gs.by_variant(by_policy_of(raw), layout).items():
            if variant not in out:
                out[variant] = [targets_met(records, layout) for _, records in runs]
    return out


NAME_WIDTH = 26  # characters of a name line that fit a column at the labels' text scale


def _name_lines(name: str) -> list[str]:
    """A pipeline's name on one line per part, each change after the first ' + ' on its own and wrapped at
    ``NAME_WIDTH`` characters (the column is narrow)."""
    head, *changes = name.split(" + ")
    parts = [head, *(f"+ {change}" for change in changes)]
    return [line for part in parts for line in textwrap.wrap(part, NAME_WIDTH, subsequent_indent="  ")]


def draw(by_pipeline: Mapping[str, Sequence[tuple[int, int]]]) -> np.ndarray | None:
    """The figure as a BGR image (None: no pipeline has two seeds)."""
    if not by_pipeline:
        return None
    totals = {total for per_seed in by_pipeline.values() for _, total in per_seed}
    if len(totals) != 1:
        raise ValueError(f"every seed must be counted on the same targets; got totals {sorted(totals)}")
    total = totals.pop()
    width, height = 190 * len(by_pipeline) + 90, 400
    image = plots.canvas(width, height)
    ax = plots.Axes(image, (0, 0, width, height), (-0.5, len(by_pipeline) - 0.5), (0.0, total + 0.5),
                    ylabel="targets met")
    lines = max(len(_name_lines(name)) for name in by_pipeline)
    labels = plots.canvas(width, 17 * lines + 28)  # the pipelines' names above their columns, out of the data's way
    ax.hline(total, plots.RED, thickness=1)
    for column, (name, per_seed) in enumerate(by_pipeline.items()):
        values = [float(met) for met, _ in per_seed]
        summary = seeds.summarize(values)
        low, high = summary.interval
        ax.line([column, column], [low, high], plots.BLUE, thickness=2)
        ax.line([column - 0.25, column + 0.25], [summary.point] * 2, plots.BLUE, thickness=3)
        for k, value in enumerate(values):
            ax.marker(column - 0.2 + 0.4 * (k + 0.5) / len(values), value, plots.GREY, size=4)
        left = int(ax.to_px(column - 0.47, 0.0)[0, 0])
        for row, line in enumerate(_name_lines(name + (" *" if name == OWN_FAMILY else ""))):
            plots.put_text(labels, line, (left, 16 + 17 * row), scale=0.38)
        plots.put_text(labels, f"{len(values)} seeds, {summary.statistic} {seeds.format_number(summary.point)}",
                       (left, 17 * lines + 18), scale=0.36, color_=plots.GREY)
    legend = plots.legend_band([("per seed", plots.GREY), ("mean (IQM from 5 seeds) + 95 % interval", plots.BLUE),
                                ("every target", plots.RED)], width, kinds=["o", "line", "line"])
    note = plots.canvas(width, 26)
    if OWN_FAMILY in by_pipeline:
        plots.put_text(note, f"* {OWN_FAMILY}: its set (c) is its own family's held-out layouts, not a new shape.",
                       (12, 18), scale=0.4)
    title = f"Issue 16's targets met per RLPD seed (of {total})"
    return plots.titled(plots.stack([labels, image, legend, note]), title)


def figure(by_pipeline: Mapping[str, Sequence[tuple[int, int]]]) -> Path | None:
    """Draw the figure into ``figures/`` (None: no pipeline has two seeds)."""
    image = draw(by_pipeline)
    return None if image is None else plots.save_png(image, paths.figures_dir() / FIGURE)


def from_results() -> Path | str:
    """The figure from the shipped records, or why not."""
    return figure(pipelines()) or "skipped: no randomised pipeline with two or more seeds in data/results/"
