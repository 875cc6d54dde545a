"""What the tables flown on ``table-colours``' episodes share: their protocol's defaults and checks, and
writing a module's several tables from one results file, each printed, then written as
``figures/<stem>.{md,csv,tex}`` under the shared notes (``report.tables``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from paper_repro.config import by_scale
from paper_repro.experiments import parallel
from paper_repro.experiments import table_colours as tc
from paper_repro.report import tables

Part = tuple[str, list[str], list[list[Any]], str]  # (stem, header, rows, caption)


def protocol(workers: int | None, episodes_per_area: int | None, layouts: int | None) -> tuple[int, int]:
    """(episodes per area, layouts per set): ``table-colours``' at this scale unless given, checked with the
    workers before any work."""
    parallel.check_workers(workers)
    per_area = by_scale(smoke=1, paper=20) if episodes_per_area is None else episodes_per_area
    n_layouts = by_scale(smoke=1, paper=100) if layouts is None else layouts
    tc.check_protocol(per_area, n_layouts)
    return per_area, n_layouts


def write(stem: str, parts: Sequence[Part], notes: Sequence[str]) -> dict[str, Path]:
    """Every part's files, keyed as ``report.tables.write_table`` keys them, prefixed by the part's stem
    after ``stem`` (the first part, named ``stem``, unprefixed: ``md``, then ``seeds_md``, ...)."""
    written: dict[str, Path] = {}
    for part_stem, header, rows, caption in parts:
        print(tables.to_markdown(header, rows))
        prefix = part_stem.removeprefix(stem).lstrip("_")
        written.update({f"{prefix}_{k}" if prefix else k: v for k, v in tables.write_table(
            part_stem, header, rows, notes=list(notes), caption=caption).items()})
    return written


def from_results(raw: Mapping[str, Any] | None, write_tables: Callable[[Mapping[str, Any]], dict[str, Path]],
                 results_name: str, command: str) -> dict[str, Path] | str:
    """``write_tables(raw)``, or why not when there are no shipped records."""
    if raw is None:
        return f"skipped: no data/results/{results_name} (run make {command})"
    return write_tables(raw)
