"""Tables of the kit: one header, rows of cells, written as Markdown, CSV and LaTeX side by side.

Every experiment that makes a table calls :func:`write_table` once; the three files land in
``paths.tables_dir()`` as ``<stem>.md``, ``<stem>.csv`` and ``<stem>.tex``. Cells may be
strings or numbers; numbers are formatted by :func:`format_cell`, in the CSV too: it carries
the precision the Markdown shows, no more, so floating-point noise below that precision (BLAS
kernels differ per CPU) never changes a committed table. The per-episode records in
``data/results/`` hold the full values to compute with. Each file is written atomically; a
table read back (:func:`read_markdown`) is checked to be one. Keep the paper's figures in their own rows or
columns beside ours, so a reader compares them at a glance.

Example::

    write_table("table_ll", ["Source", "Successes"], [["Paper", "20/20"], ["Ours", "19/20"]],
                caption="Low-level policy on 20 random goals")
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any, Sequence

from paper_repro import atomic, paths
from paper_repro.validate import fail

Cell = Any


def format_cell(value: Cell, digits: int = 3) -> str:
    """A cell as text: floats with ``digits`` significant digits, None as an em dash."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        return f"{value:.{digits}g}" if abs(value) < 10 ** digits else f"{value:.0f}"
    return str(value)


def _check(header: Sequence[str], rows: Sequence[Sequence[Cell]]) -> None:
    if not header:
        raise ValueError("a table needs at least one column")
    for i, row in enumerate(rows):
        if len(row) != len(header):
            raise ValueError(f"row {i} has {len(row)} cells; the header has {len(header)}: {list(header)}")


def to_markdown(header: Sequence[str], rows: Sequence[Sequence[Cell]], *, caption: str = "",
                notes: Sequence[str] = (), digits: int = 3) -> str:
    """A GitHub-flavoured Markdown table, with the caption above and notes below."""
    _check(header, rows)
    escape = lambda text: str(text).replace("|", "\\|")  # noqa: E731
    lines = [f"**{caption}**", ""] if caption else []
    lines.append("| " + " | ".join(escape(h) for h in header) + " |")
    lines.append("|" + "|".join("---" for _ in header) + "|")
    lines += ["| " + " | ".join(escape(format_cell(c, digits)) for c in row) + " |" for row in rows]
    if notes:
        lines += [""] + [f"{note}" for note in notes]
    return "\n".join(lines) + "\n"


def _csv_cell(value: Cell, digits: int) -> Cell:
    if value is None:
        return ""
    return format_cell(value, digits) if isinstance(value, float) else value


def to_csv(header: Sequence[str], rows: Sequence[Sequence[Cell]], *, digits: int = 3) -> str:
    """CSV text; floats at the Markdown's precision (``digits``), None as an empty cell."""
    _check(header, rows)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows([[_csv_cell(c, digits) for c in row] for row in rows])
    return buffer.getvalue()


_LATEX_SPECIAL = {"&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_", "{": r"\{", "}": r"\}",
                  "~": r"\textasciitilde{}", "^": r"\textasciicircum{}", "\\": r"\textbackslash{}", "—": "--"}


def latex_escape(text: str) -> str:
    return "".join(_LATEX_SPECIAL.get(ch, ch) for ch in str(text))


def to_latex(header: Sequence[str], rows: Sequence[Sequence[Cell]], *, caption: str = "", label: str = "",
             digits: int = 3) -> str:
    """A booktabs ``table`` environment (needs ``\\usepackage{booktabs}``)."""
    _check(header, rows)
    lines = [r"\begin{table}[ht]", r"\centering"]
    if caption:
        lines.append(r"\caption{" + latex_escape(caption) + "}")
    if label:
        lines.append(r"\label{" + label + "}")
    lines += [r"\begin{tabular}{l" + "r" * (len(header) - 1) + "}", r"\toprule",
              " & ".join(latex_escape(h) for h in header) + r" \\", r"\midrule"]
    lines += [" & ".join(latex_escape(format_cell(c, digits)) for c in row) + r" \\" for row in rows]
    lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}"]
    return "\n".join(lines) + "\n"


def write_table(stem: str, header: Sequence[str], rows: Sequence[Sequence[Cell]], *, caption: str = "",
                notes: Sequence[str] = (), digits: int = 3, folder: Path | None = None) -> dict[str, Path]:
    """Write ``<stem>.md``, ``.csv`` and ``.tex`` into ``folder`` (default ``paths.tables_dir()``)."""
    if not stem or "/" in stem or "." in stem:
        raise ValueError(f"table stem {stem!r} is not allowed: use a plain name such as 'table_ll'")
    folder = Path(folder) if folder is not None else paths.tables_dir()
    folder.mkdir(parents=True, exist_ok=True)
    written = {
        "md": to_markdown(header, rows, caption=caption, notes=notes, digits=digits),
        "csv": to_csv(header, rows, digits=digits),
        "tex": to_latex(header, rows, caption=caption, label=f"tab:{stem}", digits=digits),
    }
    out = {}
    for suffix, text in written.items():
        out[suffix] = folder / f"{stem}.{suffix}"
        atomic.write_text(out[suffix], text)
    return out


def read_markdown(path: str | Path) -> str:
    """A table's ``.md`` as written by :func:`write_table`, refused if it is not a table
    (truncated or garbage: no header row with its ``|---|`` separator and one row of cells)."""
    path = Path(path)
    fix = "regenerate it with its make target (or restore it with git checkout)"
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise fail(path, "not UTF-8 text", fix) from None
    lines = [line for line in text.splitlines() if line.startswith("|")]
    if len(lines) < 3 or not lines[1].startswith("|---") or not text.endswith("\n"):
        raise fail(path, "not a Markdown table (no header, separator and rows, or truncated)", fix)
    bars = [line.replace("\\|", "").count("|") for line in lines]
    ragged = [line for line, count in zip(lines, bars) if count != bars[0]]
    if ragged:
        raise fail(path, f"row {ragged[0]!r} does not have the header's columns", fix)
    return text
