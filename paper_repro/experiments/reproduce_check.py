"""``make reproduce-check``: rerun the evaluations and compare each table cell with the committed one.

What reproduces how (also in the README):

* On one machine, a rerun gives identical tables: every evaluation is seeded and the simulator,
  the policies and the planners are deterministic for a given CPU and library build.
* Across CPUs only within tolerance: OpenBLAS (behind NumPy, and MuJoCo's linear algebra)
  picks its kernels per CPU, so floating-point sums differ in the last bits; over hundreds of
  steps that can move a vehicle across a success radius (a success count changes by one
  episode) or a path length in its later digits. ``OPENBLAS_CORETYPE=Haswell`` selects the
  OpenBLAS kernels that made the shipped numbers, but XLA and Mesa's llvmpipe pick code per CPU
  too, so on some machines only this check's tolerances hold.

The tolerances of this check, per cell of the committed table:

* a success count ``k/n``: with the same ``n``, the rerun's rate must lie in the committed
  count's 95 % Wilson interval, or the committed rate in the rerun's (either way round: at the
  edge, 1/20's interval starts at 0.9 % and would call a rerun's 0/20 a change, while 1/20 lies
  well inside 0/20's 0-16 %);
* a number: within 1 % of the committed one (relative; exactly equal when it is 0);
* any other text: identical.

The reruns write into ``build/reproduce-check/`` (a separate root), never over the committed
tables; the verdict of every cell goes to ``build/reproduce-check/verdict.md`` and the command
exits non-zero when a cell is outside its tolerance.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import os
import re
from pathlib import Path
from typing import Iterator, Sequence

from paper_repro import atomic, paths
from paper_repro.report.stats import wilson_interval
from paper_repro.validate import fail

RELATIVE_TOLERANCE = 0.01  # numbers: within 1 %
COUNT = re.compile(r"^(\d+)/(\d+)(?:\s*\(.*\))?$")  # "19/20" or "19/20 (76-99 %)"
TABLE_STEPS = ("table-ll", "table-trajectory", "table-tests", "table-noise", "table-fog")


@dataclasses.dataclass(frozen=True)
class Cell:
    """The verdict on one cell: ``same``, ``within`` (its tolerance) or ``outside``."""

    table: str
    row: int
    column: str
    committed: str
    rerun: str
    verdict: str
    rule: str


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def judge(committed: str, rerun: str) -> tuple[str, str]:
    """(verdict, rule) for one cell, by the tolerances in the module docstring."""
    if committed == rerun:
        return "same", "identical"
    old, new = COUNT.match(committed.strip()), COUNT.match(rerun.strip())
    if old and new:
        (k, n), (k2, n2) = (int(g) for g in old.groups()), (int(g) for g in new.groups())
        low, high = wilson_interval(k, n)
        low2, high2 = wilson_interval(k2, n2)
        ok = n2 == n and (low <= k2 / n2 <= high or low2 <= k / n <= high2)
        return ("within" if ok else "outside"), (f"{k2}/{n2} (95 % interval {100 * low2:.0f}-{100 * high2:.0f} %) vs "
                                                 f"{k}/{n} ({100 * low:.0f}-{100 * high:.0f} %)")
    a, b = _number(committed), _number(rerun)
    if a is not None and b is not None:
        scale = max(abs(a), abs(b))
        apart = abs(a - b) / scale if scale else 0.0
        return ("within" if apart <= RELATIVE_TOLERANCE else "outside"), f"{apart:.2%} apart (tolerance 1 %)"
    return "outside", "text differs"


def _rows(path: Path) -> list[list[str]]:
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            return list(csv.reader(handle))
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise fail(path, f"unreadable table ({error})", "regenerate it with its make target") from None


def compare(committed: Path, rerun: Path) -> list[Cell]:
    """Every cell of ``committed`` judged against the same cell of ``rerun`` (same header, rows)."""
    old, new = _rows(committed), _rows(rerun)
    if not old or not new or old[0] != new[0] or len(old) != len(new):
        raise fail(rerun, f"its header or row count differs from {committed}; the tables are not comparable",
                   "rerun at the committed tables' scale")
    header, cells = old[0], []
    for number, (before, after) in enumerate(zip(old[1:], new[1:]), start=1):
        for column, a, b in zip(header, before, after):
            cells.append(Cell(committed.stem, number, column, a, b, *judge(a, b)))
    return cells


@contextlib.contextmanager
def scratch_root(folder: Path) -> Iterator[Path]:
    """Outputs go under ``folder`` for the block (shipped checkpoints are still found)."""
    before = os.environ.get(paths.ROOT_ENV_VAR)
    os.environ[paths.ROOT_ENV_VAR] = str(folder)
    try:
        yield folder
    finally:
        if before is None:
            os.environ.pop(paths.ROOT_ENV_VAR)
        else:
            os.environ[paths.ROOT_ENV_VAR] = before


def verdict_markdown(cells: Sequence[Cell]) -> str:
    from paper_repro.report import tables

    rows = [[c.table, c.row, c.column, c.committed, c.rerun, c.verdict, c.rule] for c in cells if c.committed or c.rerun]
    return tables.to_markdown(["Table", "Row", "Column", "Committed", "Rerun", "Verdict", "Rule"], rows,
                              caption="reproduce-check: every cell of the committed tables against a rerun")


def main(steps: Sequence[str] | None = None, workers: int | None = None) -> list[Cell]:
    """Rerun the table steps (default: all; episodes in ``workers`` processes, default one per core)
    into build/reproduce-check and judge every cell."""
    from paper_repro.experiments import reproduce

    unknown = [s for s in steps or () if s not in TABLE_STEPS]
    if unknown:
        raise SystemExit(f"reproduce-check: unknown step(s) {', '.join(unknown)}; known: {', '.join(TABLE_STEPS)}")
    reference = paths.figures_dir()  # the committed tables at this scale (figures/ at paper scale)
    chosen = [step for step in reproduce.STEPS if step.name in (steps or TABLE_STEPS)]
    with scratch_root(paths.build_dir() / "reproduce-check") as folder:
        for step in chosen:
            print(f"reproduce-check: rerunning {step.name}")
            reproduce.run_step(step, workers)
        rerun = paths.figures_dir()
    cells = []
    for table in sorted(rerun.glob("*.csv")):
        if (reference / table.name).exists():
            cells += compare(reference / table.name, table)
        else:
            print(f"  {table.name}: no committed table in {reference} to compare with")
    report = atomic.write_text(folder / "verdict.md", verdict_markdown(cells))
    counts = {v: sum(c.verdict == v for c in cells) for v in ("same", "within", "outside")}
    for cell in cells:
        if cell.verdict == "outside":
            print(f"  OUTSIDE {cell.table} row {cell.row} [{cell.column}]: {cell.committed!r} -> {cell.rerun!r} "
                  f"({cell.rule})")
    print(f"reproduce-check: {counts['same']} cells identical, {counts['within']} within tolerance, "
          f"{counts['outside']} outside; every cell in {report}")
    if counts["outside"]:
        raise SystemExit(f"reproduce-check: {counts['outside']} cell(s) outside their tolerance (see {report})")
    return cells
