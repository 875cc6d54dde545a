"""Where everything lives. Every output location of the kit comes from this module.

Directories are created on demand: calling a function makes sure its folder exists.
The project root is the folder holding ``pyproject.toml`` above this package (a source
checkout); ``PAPER_REPRO_ROOT`` overrides it (tests point it at a temporary folder).

Outputs are keyed by scale: a paper-scale run writes under the root, any other scale (smoke)
under ``build/<scale>/`` with the same layout (``output_root``), so a quick run never
overwrites the committed, paper-scale checkpoints, results, figures and tables.

Layout under the root (paper scale; ``build/<scale>/`` repeats data/ and figures/):
  data/checkpoints/   shipped trained models (committed)
  data/results/       raw per-episode records behind every table (committed)
  data/demos/         generated demonstration datasets (ignored by git)
  data/runs/          training run directories: config, progress CSV, checkpoints (ignored)
  figures/            generated PNG figures and tables (.md/.csv/.tex)
  build/notebooks/    executed notebooks with outputs (ignored)
  build/recordings/   rerun .rrd episode recordings (ignored)
  build/benchmarks.json  the last `make bench` figures (ignored)
  figures/bench_*.png, figures/bench_scaling.json  `make bench`'s scaling curves
"""

from __future__ import annotations

import os
from pathlib import Path

from paper_repro import config

ROOT_ENV_VAR = "PAPER_REPRO_ROOT"
PACKAGE_DIR = Path(__file__).resolve().parent


def _source_root() -> Path:
    candidate = PACKAGE_DIR.parent
    if (candidate / "pyproject.toml").exists():
        return candidate
    return Path.cwd()


def root() -> Path:
    """The project root (``PAPER_REPRO_ROOT`` if set, else the source checkout)."""
    override = os.environ.get(ROOT_ENV_VAR)
    return Path(override).resolve() if override else _source_root()


def output_root() -> Path:
    """Where this scale's data/ and figures/ go: the root at paper scale, else ``build/<scale>``.

    Reading the scale here validates it, so a bad ``PAPER_REPRO_SCALE`` fails before any write.
    """
    scale = config.scale()
    return root() if scale == config.DEFAULT_SCALE else root() / "build" / scale


def _ensure(path: Path) -> Path:
    path.mkdir(parents=True, exist_ok=True)
    return path


def shipped_data_dir() -> Path:
    """Read-only data shipped with the source checkout (checkpoints, results), never overridden."""
    return _source_root() / "data"


def shipped(relative: str | Path) -> Path:
    """A shipped artifact under ``data/`` (e.g. ``"checkpoints/ll_sac_her"``), for reading.

    Looks under this scale's outputs first (an artifact retrained at this scale wins), then
    under the root, then in the source checkout, so tests and notebooks that write to a
    temporary root still find the checkpoints and results that ship with the kit. Returns
    this scale's path when none exists, so "not found" errors name where it is expected.
    """
    bases = (output_root() / "data", root() / "data", shipped_data_dir())
    for base in bases:
        if (base / relative).exists():
            return base / relative
    return bases[0] / relative


def portable(path: str | Path) -> str:
    """``path`` relative to the root or the source checkout when inside one, for records that
    must read the same in every checkout (else the absolute path)."""
    path = Path(path).resolve()
    for base in (root(), _source_root()):
        if path.is_relative_to(base):
            return str(path.relative_to(base))
    return str(path)


def data_dir() -> Path:
    """This scale's data folder (``data/`` at paper scale, ``build/<scale>/data/`` otherwise)."""
    return _ensure(output_root() / "data")


def checkpoints_dir() -> Path:
    return _ensure(data_dir() / "checkpoints")


def results_dir() -> Path:
    return _ensure(data_dir() / "results")


def demos_dir() -> Path:
    return _ensure(data_dir() / "demos")


def runs_dir() -> Path:
    return _ensure(data_dir() / "runs")


def figures_dir() -> Path:
    """This scale's figures and tables (``figures/`` at paper scale, ``build/<scale>/figures/``)."""
    return _ensure(output_root() / "figures")


def shipped_figures_dir() -> Path:
    """The committed paper-scale figures (``figures/`` of the source checkout), for reading."""
    return _source_root() / "figures"


def tables_dir() -> Path:
    """Tables sit beside the figures (``figures/table_*.md|csv|tex``)."""
    return figures_dir()


def readme_path() -> Path:
    """The README whose results section ``make readme`` rewrites: the checkout's at paper scale,
    ``build/<scale>/README.md`` otherwise (beside that scale's figures, so its links work)."""
    return _ensure(output_root()) / "README.md"


def build_dir() -> Path:
    """Regenerable outputs that never go into git (``make clean`` removes it)."""
    return _ensure(root() / "build")


def recordings_dir() -> Path:
    """Rerun ``.rrd`` recordings of episodes (ignored by git)."""
    return _ensure(build_dir() / "recordings")


def notebook_outputs_dir() -> Path:
    """Executed copies of the notebooks, with outputs (``make notebooks``)."""
    return _ensure(build_dir() / "notebooks")


def benchmarks_path() -> Path:
    """The JSON file ``make bench`` writes its figures to."""
    return build_dir() / "benchmarks.json"


def bench_scaling_path() -> Path:
    """The measured points of ``make bench``'s scaling curves, beside their PNGs (this scale's figures)."""
    return figures_dir() / "bench_scaling.json"


def notebooks_dir() -> Path:
    return _source_root() / "notebooks"


def run_dir(name: str, make: bool = True) -> Path:
    """A named training run directory under ``data/runs`` (``sweep/ll_seed1``: one below ``sweep/``);
    ``make=False``: its path only, nothing created (to check inputs before a run writes anything)."""
    if not config.is_run_name(name):
        raise ValueError(f"run name {name!r} is not allowed: use a plain folder name (or plain folders joined by '/')")
    return _ensure(runs_dir() / name) if make else output_root() / "data" / "runs" / name
