"""The per-episode results behind every table: one schema each, read validated, written atomically.

``write(name, value)`` checks ``value`` against its schema and writes ``paths.results_dir()/name``
atomically; ``read(name)`` finds it through ``paths.shipped`` (this scale's first, then the
shipped one) and refuses a truncated, garbage or incomplete file with a :class:`DataError`
naming the file and the fix, before the caller has drawn or written anything.
"""

from __future__ import annotations

import fnmatch
from pathlib import Path
from typing import Any, Sequence

from paper_repro import atomic, paths
from paper_repro.validate import Schema, check_schema, fail, read_json, read_numeric_csv

# One name per results file (relative to ``data/results/``): callers name a file only through these.
TABLE_TESTS = "table_tests.json"
TABLE_TESTS_NOISE = "table_tests_noise.json"
TABLE_TESTS_FOG = "table_tests_fog.json"
TABLE_TESTS_CURRENTS = "table_tests_currents.json"
LL_EVAL = "ll_eval.json"
TRAJECTORY_RUNS = "trajectory_runs.json"
EXPERT_SUCCESS = "expert_success.json"
DEMOS_SUMMARY = "demos_summary.json"
DEMO_PATHS = "demo_paths.json"
LL_TRACKING = "ll_tracking.json"
EXPERT_PATHS = "expert_paths.json"
VEHICLES = "vehicles.json"
TABLE_GENERALISATION = "table_generalisation.json"
TABLE_SMOOTHNESS = "table_smoothness.json"
TABLE_COLOURS = "table_colours.json"
SWEEP_TRIAL = "sweep/{kind}_seed{seed}.json"  # one sweep trial (``experiments/sweep.py``)


def sweep_trial(kind: str, seed: int) -> str:
    """The results name of one sweep trial: ``sweep/<kind>_seed<k>.json``."""
    return SWEEP_TRIAL.format(kind=kind, seed=seed)


_EPISODES = {"protocol": dict, "records": list}  # an HL evaluation: table_tests and its variants

SCHEMAS: dict[str, Schema | type] = {
    TABLE_TESTS: _EPISODES,
    TABLE_TESTS_NOISE: _EPISODES,
    TABLE_TESTS_FOG: _EPISODES,
    TABLE_TESTS_CURRENTS: _EPISODES,
    LL_EVAL: {"protocol": dict, "summary": dict, "records": list},
    TRAJECTORY_RUNS: {"scale": str, "config": dict, "goals": dict, "plans": list, "runs": list},
    EXPERT_SUCCESS: {"config": dict, "successes": int, "episodes": int, "per_area": dict},
    DEMOS_SUMMARY: {"demos": int, "requested": int},
    DEMO_PATHS: list,
    LL_TRACKING: {"start": list, "commands": list, "paths": list},
    EXPERT_PATHS: {"route_planner": str, "controller": str, "goals": dict},
    VEHICLES: {"default": str, "presets": dict},
    TABLE_GENERALISATION: {"protocol": dict, "policies": dict, "records": list},
    TABLE_SMOOTHNESS: {"protocol": dict, "policies": dict, "runs": list, "episodes": dict},
    TABLE_COLOURS: {"protocol": dict, "policies": dict, "records": list},
    sweep_trial("ll", "*"): {"trial": str, "kind": str, "seed": int, "training": dict, "ll": dict},
    sweep_trial("hl", "*"): {"trial": str, "kind": str, "seed": int, "training": dict, "hl": dict},
}

LL_PROGRESS_COLUMNS = ("env_steps", "success_rate", "wall_clock_s")


def _fix(name: str) -> str:
    return (f"regenerate it with the make target that writes {name} (or restore the shipped one with "
            f"git checkout data/results/{name})")


def _schema(name: str) -> Schema | type:
    """The schema of ``name``: its own entry, else the first wildcard entry it matches."""
    if name in SCHEMAS:
        return SCHEMAS[name]
    for pattern, schema in SCHEMAS.items():
        if "*" in pattern and fnmatch.fnmatchcase(name, pattern):
            return schema
    raise KeyError(f"no schema for results file {name!r}; add one to results.SCHEMAS")


def check(name: str, value: Any, path: str | Path | None = None) -> Any:
    """``value`` must fit the schema of results file ``name`` (a list schema: a JSON array)."""
    schema, where = _schema(name), path or name
    if isinstance(schema, type):
        if not isinstance(value, schema):
            raise fail(where, f"expected a JSON {schema.__name__}, found {type(value).__name__}", _fix(name))
        return value
    return check_schema(value, schema, where, _fix(name))


def read(name: str) -> Any | None:
    """Results file ``name`` (``paths.shipped``), validated; None when there is none yet."""
    path = paths.shipped(f"results/{name}")
    if not path.exists():
        return None
    return check(name, read_json(path, fix=_fix(name)), path)


def read_paper_scale(name: str) -> Any | None:
    """Results file ``name`` as a paper-scale run wrote it (the root's ``data/``, then the shipped
    one), validated; None when there is none. At smoke scale this skips ``build/smoke``, so
    "ours" beside the paper's numbers is always the full protocol's."""
    for base in (paths.root() / "data", paths.shipped_data_dir()):
        path = base / "results" / name
        if path.exists():
            return check(name, read_json(path, fix=_fix(name)), path)
    return None


def read_at(name: str, path: str | Path, fix: str | None = None) -> Any | None:
    """Results file ``name`` kept elsewhere than ``data/results`` (a test's or a check's folder),
    validated; None when ``path`` does not exist."""
    if not Path(path).exists():
        return None
    return check(name, read_json(path, fix=fix or _fix(name)), path)


def write(name: str, value: Any, *, path: str | Path | None = None, **dumps: Any) -> Path:
    """Validate ``value`` and write it as ``paths.results_dir()/name`` (or ``path``), atomically."""
    path = Path(path) if path is not None else paths.results_dir() / name
    check(name, value, path)
    return atomic.write_json(path, value, **dumps)


def read_all(names: Sequence[str]) -> dict[str, Any]:
    """Every existing one of ``names``, all validated before the caller uses any of them."""
    return {name: read(name) for name in names}


def ll_progress(path: str | Path) -> list[dict[str, float]]:
    """The shipped LL ``progress.csv`` (learning curve): numeric, complete rows, or a DataError."""
    return read_numeric_csv(path, LL_PROGRESS_COLUMNS,
                            fix="restore it with git checkout, or retrain with make train-ll")
