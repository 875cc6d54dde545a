"""Checks on the files the kit reads back: results JSON, progress CSV, weight arrays.

A loader that finds a truncated, garbage or incomplete file raises :class:`DataError` whose
message names the file, says what is wrong and what to do; the CLI prints it as one line
(no traceback). Checks run before anything is written, so a bad input never leaves half the
outputs rewritten.
"""

from __future__ import annotations

import csv
import json
import math
import zipfile
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

Schema = Mapping[str, type | tuple[type, ...]]  # required key -> allowed type(s)


class DataError(ValueError):
    """A file the kit reads is missing, corrupt or malformed: the message names it and the fix."""


def fail(path: str | Path, problem: str, fix: str) -> DataError:
    """The kit's one message shape: ``<file>: <what is wrong>; <what to do>``."""
    return DataError(f"{path}: {problem}; {fix}")


def check_schema(value: Any, schema: Schema, path: str | Path, fix: str) -> Any:
    """``value`` must be an object holding every key of ``schema`` with a value of its type."""
    if not isinstance(value, dict):
        raise fail(path, f"expected a JSON object, found {type(value).__name__}", fix)
    for key, kinds in schema.items():
        if key not in value:
            raise fail(path, f"required key {key!r} is missing", fix)
        item = value[key]
        if isinstance(item, bool) and bool not in (kinds if isinstance(kinds, tuple) else (kinds,)):
            raise fail(path, f"key {key!r} is a bool, expected {_names(kinds)}", fix)
        if not isinstance(item, kinds):
            raise fail(path, f"key {key!r} is {type(item).__name__}, expected {_names(kinds)}", fix)
    return value


def _names(kinds: type | tuple[type, ...]) -> str:
    return " or ".join(k.__name__ for k in (kinds if isinstance(kinds, tuple) else (kinds,)))


def read_json(path: str | Path, schema: Schema | None = None, *, fix: str) -> Any:
    """Parse a JSON file the kit wrote; refuse a truncated or garbage one, or one missing keys."""
    path = Path(path)
    try:
        value = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise fail(path, "file not found", fix) from None
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise fail(path, f"not valid JSON ({error}); the file is truncated or corrupt", fix) from None
    return check_schema(value, schema, path, fix) if schema is not None else value


def read_numeric_csv(path: str | Path, required: Iterable[str], *, fix: str) -> list[dict[str, float]]:
    """Rows of a numeric CSV (a training ``progress.csv``): every required column present and
    every cell a finite number, or one empty cell only on the last row (a write cut short)."""
    path = Path(path)
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            reader = csv.DictReader(handle)
            rows = list(reader)
            header = reader.fieldnames or []
    except FileNotFoundError:
        raise fail(path, "file not found", fix) from None
    except (UnicodeDecodeError, csv.Error) as error:
        raise fail(path, f"not a readable CSV ({error})", fix) from None
    missing = [name for name in required if name not in header]
    if missing:
        raise fail(path, f"columns {missing} are missing (found {header})", fix)
    out = []
    for number, row in enumerate(rows, start=2):
        try:
            values = {k: float(v) for k, v in row.items() if k is not None}
        except (TypeError, ValueError):
            raise fail(path, f"line {number} is truncated or not numeric: {row}", fix) from None
        if not all(math.isfinite(v) for v in values.values()):
            raise fail(path, f"line {number} holds a non-finite number: {row}", fix)
        out.append(values)
    return out


def check_finite_arrays(path: str | Path, arrays: Mapping[str, Any], fix: str) -> None:
    """Refuse weights holding NaN or inf, naming the file and the first bad array."""
    for name, array in arrays.items():
        array = np.asarray(array)
        if array.dtype.kind in "fc" and not np.all(np.isfinite(array)):
            bad = int(np.size(array) - np.count_nonzero(np.isfinite(array)))
            raise fail(path, f"array {name!r} holds {bad} NaN/inf value(s)", fix)


def read_npz(path: str | Path, fix: str, *, finite: bool = True) -> dict[str, np.ndarray]:
    """Every array of a ``.npz`` file (no pickles); a truncated or garbage file, or (``finite``)
    weights holding NaN/inf, give a :class:`DataError` naming the file instead of a bare
    ``BadZipFile`` or a NaN action later."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: np.asarray(data[name]) for name in data.files}
    except FileNotFoundError:
        raise fail(path, "file not found", fix) from None
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError) as error:
        raise fail(path, f"not a readable .npz ({type(error).__name__}: {error}); the file is truncated or "
                         "corrupt", fix) from None
    if finite:
        check_finite_arrays(path, arrays, fix)
    return arrays
