"""``bench``: a registry of benchmarks and the runner that prints their figures.

A benchmark is a function with no arguments that returns a list of :class:`Row` (one figure
each) and :class:`Curve` (how a cost grows with the work: measured points, drawn as a PNG). Its
module is imported only when it runs. Benchmarks report figures; tests never assert times.

Rows go to ``build/benchmarks.json``; curves to ``bench_scaling.json`` and one
``bench_<name>.png`` each under this scale's figures folder (``figures/`` at paper scale,
``build/<scale>/figures/`` otherwise), merged by name with the curves already there, so
``bench NAME`` redraws one curve. Every record carries the load average at start and end:
the figures mean little on a busy machine.

To add one, add one line to ``BENCHMARKS`` (name -> "module:function"), for example::

    "sim-sensors": "paper_repro.sim.benchmarks:sensor_rates",
"""

from __future__ import annotations

import os
import platform
import time
import traceback
from datetime import datetime, timezone
from typing import NamedTuple, Sequence

from paper_repro import atomic, config, paths, targets


class Row(NamedTuple):
    """One figure: ``target`` is the figure we want to reach (None when there is none)."""

    name: str
    value: float
    unit: str
    target: float | None = None


class Curve(NamedTuple):
    """How one cost grows with the work: ``series`` of (label, x values, y values), measured.

    ``note`` says how the points were measured and which (if any) are extrapolated.
    """

    name: str  # file stem: bench_<name>.png
    title: str
    xlabel: str
    ylabel: str
    series: tuple[tuple[str, tuple[float, ...], tuple[float, ...]], ...]
    note: str = ""

    def as_record(self) -> dict:
        return {"title": self.title, "xlabel": self.xlabel, "ylabel": self.ylabel, "note": self.note,
                "series": [{"label": label, "x": [float(v) for v in x], "y": [float(v) for v in y]}
                           for label, x, y in self.series]}


def load_average() -> list[float] | None:
    """The 1, 5 and 15 minute load averages (None where ``/proc/loadavg`` does not exist)."""
    try:
        return [float(v) for v in open("/proc/loadavg").read().split()[:3]]
    except OSError:
        return None


def rate(function, count: int, warmup: int = 3) -> float:
    """Calls per second of ``function()`` over ``count`` calls, after ``warmup`` calls not timed."""
    for _ in range(warmup):
        function()
    start = time.perf_counter()
    for _ in range(count):
        function()
    return count / (time.perf_counter() - start)


BENCHMARKS: dict[str, str] = {
    "render-84x84": "paper_repro.benchmarks:render_throughput",
    "hl-rlpd-updates": "paper_repro.agents.high_level.benchmarks:update_rate",
    "hl-rlpd-update-profile": "paper_repro.agents.high_level.benchmarks:update_profile",
    "hl-env-steps": "paper_repro.agents.high_level.benchmarks:env_step_rate",
    "hl-encoder": "paper_repro.agents.high_level.benchmarks:encoder_rate",
    "hl-seed-ensemble": "paper_repro.agents.high_level.benchmarks:seed_ensemble_rate",
    "hl-clearance-shaping": "paper_repro.agents.high_level.benchmarks:clearance_shaping_cost",
    "compile-cache": "paper_repro.agents.high_level.benchmarks:compile_cache_timings",
    "demo-recording": "paper_repro.demos.benchmarks:recording_rate",
    "demo-tool-latency": "paper_repro.demos.benchmarks:browser_latency",
    "ll-sac-training": "paper_repro.agents.low_level.benchmarks:training_rate",
    "ll-controller": "paper_repro.agents.low_level.benchmarks:controller_rate",
    "sim-ll-env": "paper_repro.envs.benchmarks:low_level_env_rate",
    "sim-hl-env": "paper_repro.envs.benchmarks:high_level_env_rate",
    "sim-sensors": "paper_repro.sim.benchmarks:sensor_rates",
    "rrt-star-5000": "paper_repro.planning.benchmarks:rrt_star_plan_time",
    "randomised-layouts": "paper_repro.planning.benchmarks:layout_figures",
    "waypoint-follower": "paper_repro.planning.benchmarks:follower_rate",
    # scaling curves (Curve): figures/bench_<name>.png and figures/bench_scaling.json
    "scaling-sonar-rays": "paper_repro.sim.benchmarks:sonar_rays_curve",
    "scaling-env-workers": "paper_repro.experiments.benchmarks:env_workers_curve",
    "scaling-hl-updates": "paper_repro.agents.high_level.benchmarks:update_curves",
    "scaling-reproduce": "paper_repro.experiments.benchmarks:reproduce_curve",
}


def render_throughput() -> list[Row]:
    """Offscreen frames per second of a tiny MuJoCo scene at the HL camera size, 84x84.

    Shadows and multisampling are off, as in the kit's cameras; this bounds how fast any
    camera-based environment can step on this machine's GL (MUJOCO_GL).
    """
    import mujoco

    model = mujoco.MjModel.from_xml_string(
        '<mujoco><visual><quality shadowsize="0" offsamples="0"/>'
        '<global offwidth="84" offheight="84"/></visual><worldbody>'
        '<light pos="0 0 3" castshadow="false"/><geom type="plane" size="5 5 0.1"/>'
        '<geom type="box" size="0.5 0.5 0.5" pos="2 0 0.5"/>'
        '<geom type="cylinder" size="0.4 1" pos="2 1.5 1"/>'
        '<camera name="front" pos="-1 0 1" xyaxes="0 -1 0 0 0 1"/>'
        '</worldbody></mujoco>'
    )
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    frames = config.by_scale(smoke=20, paper=500)
    with mujoco.Renderer(model, 84, 84) as renderer:
        for _ in range(5):  # warm-up: context creation and first upload are not the figure
            renderer.update_scene(data, camera="front")
            renderer.render()
        start = time.perf_counter()
        for _ in range(frames):
            renderer.update_scene(data, camera="front")
            renderer.render()
        elapsed = time.perf_counter() - start
    backend = os.environ.get("MUJOCO_GL", "?")
    return [Row(f"render 84x84 RGB ({backend})", frames / elapsed, "frames/s")]


def run(names: Sequence[str] | None = None) -> tuple[list[Row], list[Curve], dict[str, str]]:
    """Run the chosen benchmarks (default: all); return the rows, the curves and {name: error} failures."""
    unknown = [name for name in names or () if name not in BENCHMARKS]
    if unknown:
        raise SystemExit(f"unknown benchmark(s): {', '.join(unknown)}; "
                         f"known: {', '.join(BENCHMARKS)}")
    rows: list[Row] = []
    curves: list[Curve] = []
    failures: dict[str, str] = {}
    for name in names or list(BENCHMARKS):
        try:
            function = targets.resolve(BENCHMARKS[name])
            for item in function():
                if isinstance(item, Curve):
                    curves.append(item)
                else:
                    rows.append(Row(*item))
        except Exception:  # noqa: BLE001 - one broken benchmark must not hide the others
            failures[name] = traceback.format_exc()
    return rows, curves, failures


def format_table(rows: Sequence[Row]) -> str:
    """Rows as an aligned text table with a header."""
    table = [("benchmark", "value", "unit", "target")] + [
        (row.name, f"{row.value:.4g}", row.unit, "-" if row.target is None else f"{row.target:.4g}")
        for row in rows
    ]
    widths = [max(len(line[column]) for line in table) for column in range(4)]
    lines = ["  ".join(cell.ljust(width) if column in (0, 2) else cell.rjust(width)
                       for column, (cell, width) in enumerate(zip(line, widths))).rstrip()
             for line in table]
    lines.insert(1, "  ".join("-" * width for width in widths))
    return "\n".join(lines)


def format_curves(curves: Sequence[Curve]) -> str:
    """Each curve's points as text lines (``label: x -> y, ...``) under its title."""
    lines = []
    for curve in curves:
        lines.append(f"{curve.title} ({curve.ylabel} against {curve.xlabel})")
        for label, xs, ys in curve.series:
            lines.append(f"  {label}: " + ", ".join(f"{x:g} -> {y:.4g}" for x, y in zip(xs, ys)))
    return "\n".join(lines)


def write_curves(curves: Sequence[Curve], machine: dict) -> list:
    """Merge ``curves`` into this scale's ``bench_scaling.json`` and draw one PNG each; the paths."""
    import json

    path = paths.bench_scaling_path()
    try:
        previous = json.loads(path.read_text()).get("curves", {}) if path.exists() else {}
    except (OSError, ValueError):
        previous = {}  # an unreadable file is replaced, not merged
    record = dict(machine, curves=previous | {curve.name: curve.as_record() for curve in curves})
    draw = targets.resolve("paper_repro.report.curves:save_curve")  # report sits above this base module
    written = [draw(curve, paths.figures_dir() / f"bench_{curve.name}.png") for curve in curves]
    atomic.write_json(path, record, indent=2)
    return [path, *written]


def main(names: Sequence[str] | None = None) -> None:
    """``bench`` command: print the table, write ``build/benchmarks.json`` and the scaling curves."""
    config.scale()  # a bad PAPER_REPRO_SCALE fails before any work
    load_before = load_average()
    rows, curves, failures = run(names)
    print(format_table(rows))
    if curves:
        print(format_curves(curves))
    machine = {
        "when": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "machine": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "scale": config.scale(),
        "loadavg_start": load_before,
        "loadavg_end": load_average(),
    }
    record = dict(machine, rows=[row._asdict() for row in rows],
                  curves={curve.name: curve.as_record() for curve in curves}, failures=failures)
    path = paths.benchmarks_path()
    atomic.write_json(path, record, indent=2)
    print(f"wrote {path}")
    if curves:
        for written in write_curves(curves, machine):
            print(f"wrote {written}")
    for name, error in failures.items():
        print(f"\nfailed: {name}\n{error}")
    if failures:
        raise SystemExit(f"bench: {len(failures)} benchmark(s) failed: {', '.join(failures)}")
