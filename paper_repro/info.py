"""``info``: what is installed, which scale is on and where outputs go.

For bug reports and for the quickstart notebook. Versions are read from package metadata,
so nothing heavy is imported unless ``devices=True`` asks torch and jax what they see.
"""

from __future__ import annotations

import importlib.metadata
import os
import platform
import re
from pathlib import Path

from paper_repro import config, paths
from paper_repro.version import __version__

# The distributions the kit is built on, in the order the data flows through them.
DISTRIBUTIONS = (
    "numpy", "mujoco", "dm-control", "gymnasium", "stable-baselines3", "torch", "jax", "jaxlib",
    "flax", "optax", "opencv-python-headless", "rerun-sdk", "ompl", "tqdm",
)


def versions() -> dict[str, str]:
    """Python, the kit and each dependency's installed version ("not installed" if absent)."""
    found = {"python": platform.python_version(), "paper_repro": __version__}
    for name in DISTRIBUTIONS:
        try:
            found[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            found[name] = "not installed"
    return found


# CPU flags that choose the vector code numpy, XLA, oneDNN and MuJoCo run: two machines that differ
# in them round differently, and a closed-loop episode amplifies the difference.
_VECTOR_FLAG = re.compile(r"^(sse|ssse|avx|fma|f16c|amx|bmi|asimd|sve|neon)")


def vector_flags(cpuinfo: str | None = None) -> list[str]:
    """The CPU's vector-instruction flags (Linux: ``/proc/cpuinfo``), sorted; [] where unknown."""
    if cpuinfo is None:
        try:
            cpuinfo = Path("/proc/cpuinfo").read_text()
        except OSError:
            return []
    for line in cpuinfo.splitlines():
        key, _, value = line.partition(":")
        if key.strip().lower() in ("flags", "features"):
            return sorted({flag for flag in value.split() if _VECTOR_FLAG.match(flag)})
    return []


def numerics() -> dict[str, object]:
    """What decides a run's floating-point results besides the kit's code and seeds: the Python and
    dependency versions and the CPU's architecture and vector instructions. Same seed, same numbers
    holds on one machine; records are reused only where this is unchanged."""
    return {"versions": versions(), "machine": platform.machine(), "vector_flags": vector_flags()}


def output_paths() -> dict[str, Path]:
    """Every output location, from ``paths`` (asking for one creates it)."""
    return {
        "root": paths.root(),
        "checkpoints": paths.checkpoints_dir(),
        "results": paths.results_dir(),
        "demos": paths.demos_dir(),
        "runs": paths.runs_dir(),
        "figures and tables": paths.figures_dir(),
        "recordings": paths.recordings_dir(),
        "executed notebooks": paths.notebook_outputs_dir(),
        "benchmarks": paths.benchmarks_path(),
    }


def accelerators() -> dict[str, str]:
    """The accelerators torch and jax see (imports both: a few seconds)."""
    import jax
    import torch

    cuda = torch.cuda.is_available()
    return {
        "torch": f"cuda ({torch.cuda.get_device_name(0)})" if cuda else "cpu",
        "jax": ", ".join(str(device) for device in jax.devices()),
    }


def collect(with_devices: bool = False) -> dict[str, dict[str, object]]:
    """Everything ``info`` prints, as nested dicts (what a notebook can assert on)."""
    report: dict[str, dict[str, object]] = {
        "versions": dict(versions()),
        "settings": {
            "scale": config.scale(),
            "MUJOCO_GL": os.environ.get("MUJOCO_GL", "(unset)"),
        },
        "paths": dict(output_paths()),
    }
    if with_devices:
        report["devices"] = dict(accelerators())
    return report


def format_info(with_devices: bool = False) -> str:
    """``collect()`` as aligned ``key  value`` lines under section headings."""
    report = collect(with_devices)
    width = max(len(key) for section in report.values() for key in section)
    lines = []
    for title, section in report.items():
        lines.append(f"{title}:")
        lines.extend(f"  {key:<{width}}  {value}" for key, value in section.items())
    return "\n".join(lines)


def main(devices: bool = False) -> None:
    """``info`` command."""
    print(format_info(with_devices=devices))
