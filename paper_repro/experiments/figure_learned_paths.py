"""``figures/learned_paths_<goal>.png``: per trajectory goal, the learned runs over RRT*'s, and heading.

Top: the learned HL + LL runs (purple) over the RRT* paths (dark) and their PD executions
(green), top-down, with the obstacles' 1 m inflated outlines. Bottom: heading against time
for every learned run and every RRT* + PD run, so a reader sees at once whether the vehicle
holds its heading along the way or swings about it. Drawn from ``trajectory_runs.json``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from paper_repro.experiments.figure_rrt_star import GOAL, LEARNED, RRT_PATHS, RRT_RUNS
from paper_repro.report import plots
from paper_repro.report.topdown import TopDown
from paper_repro.scenario import TRAINING

FIGURE_PREFIX = "learned_paths_"
RATE_HZ = 10.0  # the runs' sample rate


def _runs(records: Mapping[str, Any], goal: str, method: str) -> list[dict]:
    return [r for r in records["runs"] if r["goal"] == goal and r["method"] == method and r["positions"]]


def top_down(records: Mapping[str, Any], goal: str) -> np.ndarray:
    canvas = TopDown.around(TRAINING, margin=1.0, pixels_per_metre=22.0)
    canvas.draw_grid(1.0)
    canvas.draw_scenario(TRAINING, inflate=records["config"]["rrt"]["inflate"], goal_areas=False, labels=True)
    for r in _runs(records, goal, "rrt_star"):
        canvas.draw_polyline(np.asarray(r["positions"]), RRT_RUNS, 1)
    for plan in records["plans"]:
        if plan["goal"] == goal and plan["method"] == "rrt_star":
            canvas.draw_polyline(np.asarray(plan["waypoints"]), RRT_PATHS[plan["path_index"] % len(RRT_PATHS)], 2)
    for r in _runs(records, goal, "learned"):
        canvas.draw_polyline(np.asarray(r["positions"]), LEARNED, 1)
    canvas.draw_point(records["goals"][goal][:2], GOAL, radius=6)
    canvas.draw_legend([("RRT* paths", RRT_PATHS[0]), ("RRT* + PD runs", RRT_RUNS), ("ours (HL + LL)", LEARNED),
                        ("goal", GOAL)])
    canvas.draw_scale_bar(5.0)
    return canvas.image


def heading_plot(records: Mapping[str, Any], goal: str, width: int) -> np.ndarray | None:
    series = []
    for method, colour, label in (("rrt_star", RRT_RUNS, "RRT* + PD"), ("learned", LEARNED, "ours (HL + LL)")):
        for k, r in enumerate(_runs(records, goal, method)):
            if r.get("yaws"):
                yaw = np.degrees(np.unwrap(np.asarray(r["yaws"], dtype=np.float64)))
                series.append(plots.Series(np.arange(len(yaw)) / RATE_HZ, yaw, label if k == 0 else "", colour,
                                           markers=False))
    if not series:
        return None
    return plots.line_plot(series, title="Heading against time", xlabel="time (s)", ylabel="yaw (deg)",
                           size=(width, 260), legend="upper right")


def draw(records: Mapping[str, Any], goal: str) -> np.ndarray:
    from paper_repro.experiments.trajectory_summary import GOAL_LABELS, summarize

    image = top_down(records, goal)
    heading = heading_plot(records, goal, image.shape[1])
    body = image if heading is None else plots.stack([image, heading])
    stats = summarize(records)
    parts = []
    for method, short in (("learned", "ours"), ("rrt_star", "RRT* + PD")):
        s = stats.get((method, goal))
        if s and s["avg"] is not None:
            parts.append(f"{short} {s['avg']:.2f} m ({s['reached']}/{s['runs']})")
    return plots.titled(body, f"{GOAL_LABELS.get(goal, goal)}: " + ", ".join(parts))


def save_all(records: Mapping[str, Any], folder: str | Path) -> list[Path]:
    """One PNG per goal that has learned runs."""
    out = []
    for goal in records["goals"]:
        if _runs(records, goal, "learned"):
            out.append(plots.save_png(draw(records, goal), Path(folder) / f"{FIGURE_PREFIX}{goal}.png"))
    return out
