"""``bench``: a registry of benchmarks and the runner that prints their figures.

A benchmark is a function with no arguments that returns a list of :class:`Row`. Its module is
imported only when it runs. Benchmarks report figures; tests never assert times.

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
    "hl-env-steps": "paper_repro.agents.high_level.benchmarks:env_step_rate",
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


def run(names: Sequence[str] | None = None) -> tuple[list[Row], dict[str, str]]:
    """Run the chosen benchmarks (default: all); return the rows and {name: error} failures."""
    unknown = [name for name in names or () if name not in BENCHMARKS]
    if unknown:
        raise SystemExit(f"unknown benchmark(s): {', '.join(unknown)}; "
                         f"known: {', '.join(BENCHMARKS)}")
    rows: list[Row] = []
    failures: dict[str, str] = {}
    for name in names or list(BENCHMARKS):
        try:
            function = targets.resolve(BENCHMARKS[name])
            rows.extend(Row(*row) for row in function())
        except Exception:  # noqa: BLE001 - one broken benchmark must not hide the others
            failures[name] = traceback.format_exc()
    return rows, failures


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


def main(names: Sequence[str] | None = None) -> None:
    """``bench`` command: print the table, write ``build/benchmarks.json``."""
    rows, failures = run(names)
    print(format_table(rows))
    record = {
        "when": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "machine": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "scale": config.scale(),
        "rows": [row._asdict() for row in rows],
        "failures": failures,
    }
    path = paths.benchmarks_path()
    atomic.write_json(path, record, indent=2)
    print(f"wrote {path}")
    for name, error in failures.items():
        print(f"\nfailed: {name}\n{error}")
    if failures:
        raise SystemExit(f"bench: {len(failures)} benchmark(s) failed: {', '.join(failures)}")
