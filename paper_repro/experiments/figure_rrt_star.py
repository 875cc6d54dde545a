"""``figures/rrt_star_planner.png``: the paper's "RRT* planner and PD waypoint follower" figure.

One top-down panel per trajectory goal (OpenCV, ``report.topdown``): obstacle footprints and
their 1 m inflated outlines, the RRT* search tree of the first path (light blue), the RRT* paths
(dark), their executions (thin green), the potential-field paths (orange; red where the descent
stayed stuck in a local minimum, ending in a ring), their executions (thin orange) and, once a
learned source exists, the learned policy's runs (thin purple). The tree is not stored in the
results; it is rebuilt by re-planning with the recorded seed, which also checks that planning is
deterministic (the path must come out equal).
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any, Mapping

import cv2
import numpy as np

from paper_repro.config import RRTStarConfig, from_dict
from paper_repro.report import plots
from paper_repro.report.topdown import TopDown
from paper_repro.scenario import TRAINING

TREE = (247, 222, 190)
RRT_PATHS = ((140, 40, 10), (170, 70, 120), (90, 20, 60))
RRT_RUNS = (60, 150, 40)
PF_PATH = (20, 110, 230)
PF_RUNS = (110, 175, 250)
GOAL = (40, 40, 220)
FAILED = (60, 60, 200)
LEARNED = (160, 50, 160)


def search_tree(records: Mapping[str, Any], goal: str, path_index: int = 0) -> np.ndarray | None:
    """The RRT* tree (M, 2, 2) of one recorded plan, re-planned with its seed (None if not planned)."""
    from paper_repro.planning import rrt_star
    from paper_repro.planning.map2d import ObstacleMap

    chosen = [p for p in records["plans"]
              if p["method"] == "rrt_star" and p["goal"] == goal and p["path_index"] == path_index]
    if not chosen:
        return None
    recorded = chosen[0]
    config = from_dict(RRTStarConfig, records["config"]["rrt"])
    obstacle_map = ObstacleMap.from_scenario(TRAINING, config.inflate, config.bounds_margin)
    again = rrt_star.plan(obstacle_map, records["start"], records["goals"][goal], config, recorded["seed"])
    stored = np.asarray(recorded["waypoints"])
    if again.waypoints.shape != stored.shape or not np.allclose(again.waypoints, stored, atol=1e-3):
        warnings.warn(f"re-planning {goal} path {path_index} with seed {recorded['seed']} gave a different path "
                      "than the recorded one; the drawn tree is the new plan's", RuntimeWarning, stacklevel=2)
    return again.tree_edges


def panel(records: Mapping[str, Any], goal: str, pixels_per_metre: float = 22.0, tree: bool = True,
          legend: bool = True) -> np.ndarray:
    """One goal's panel as a BGR image."""
    canvas = TopDown.around(TRAINING, margin=1.0, pixels_per_metre=pixels_per_metre)
    canvas.draw_grid(1.0)
    edges = search_tree(records, goal) if tree else None
    if edges is not None and len(edges):
        lines = [canvas.to_pixels(edge).reshape(-1, 1, 2) for edge in edges]
        cv2.polylines(canvas.image, lines, False, TREE, 1, cv2.LINE_8)  # no anti-aliasing: a small PNG
    inflate = records["config"]["rrt"]["inflate"]
    canvas.draw_scenario(TRAINING, inflate=inflate, goal_areas=False, labels=True)  # inflated: dashed
    runs = [r for r in records["runs"] if r["goal"] == goal and r["positions"]]
    for r in runs:
        if r["method"] == "potential_field":
            canvas.draw_polyline(np.asarray(r["positions"]), PF_RUNS, 1)
    for plan in records["plans"]:
        if plan["goal"] == goal and plan["method"] == "potential_field":
            waypoints = np.asarray(plan["waypoints"])
            canvas.draw_polyline(waypoints, PF_PATH if plan["success"] else FAILED, 2)
            if not plan["success"]:
                canvas.draw_point(waypoints[-1], FAILED, radius=5, filled=False)
    for r in runs:
        if r["method"] in ("rrt_star", "learned"):
            canvas.draw_polyline(np.asarray(r["positions"]), RRT_RUNS if r["method"] == "rrt_star" else LEARNED, 1)
    for plan in records["plans"]:
        if plan["goal"] == goal and plan["method"] == "rrt_star":
            canvas.draw_polyline(np.asarray(plan["waypoints"]), RRT_PATHS[plan["path_index"] % len(RRT_PATHS)], 2)
    canvas.draw_point(records["goals"][goal][:2], GOAL, radius=6)
    from paper_repro.experiments.trajectory_summary import GOAL_LABELS, summarize

    stats = summarize(records)
    parts = [GOAL_LABELS.get(goal, goal)]
    for method, short in (("rrt_star", "RRT*"), ("potential_field", "PF")):
        s = stats[(method, goal)]
        if s["runs"]:
            parts.append(f"{short} {s['avg']:.2f} m ({s['reached']}/{s['runs']})" if s["avg"] is not None
                         else f"{short}: no length")
    parts.append(f"shortest {records['shortest_inflated_path'][goal]:.2f} m")
    canvas.draw_title(parts[0])
    cv2.putText(canvas.image, " | ".join(parts[1:]), (8, 40), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1,
                cv2.LINE_AA)
    if legend:
        entries = [("RRT* tree (path 1)", TREE), ("RRT* paths", RRT_PATHS[0]), ("RRT* + PD runs", RRT_RUNS),
                   ("PF path", PF_PATH), ("PF + PD runs", PF_RUNS), ("PF stuck (local min.)", FAILED), ("goal", GOAL)]
        if any(r["method"] == "learned" for r in records["runs"]):
            entries.insert(-1, ("ours (learned) runs", LEARNED))
        canvas.draw_legend(entries)
    canvas.draw_scale_bar(5.0)
    return canvas.image


def draw(records: Mapping[str, Any], tree: bool = True) -> np.ndarray:
    """All goals' panels, two per row, under one title."""
    panels = [panel(records, goal, tree=tree, legend=i == 0) for i, goal in enumerate(records["goals"])]
    rows = [plots.stack(panels[i:i + 2], vertical=False, gap=8) for i in range(0, len(panels), 2)]
    image = plots.stack(rows, vertical=True, gap=8)
    scale = records["scale"]
    return plots.titled(image, f"RRT* (OMPL, {records['config']['rrt']['iterations']} iterations) and potential "
                               f"field + PD waypoint follower ({scale} scale)")


def save(records: Mapping[str, Any], path: str | Path) -> Path:
    return plots.save_png(draw(records), path)


def inflation_image(goal: str, inflations: tuple[float, ...], config: RRTStarConfig = RRTStarConfig(),
                    seed: int = 1) -> tuple[np.ndarray, dict[float, float]]:
    """RRT* paths to one trajectory goal, one per obstacle inflation, over the map; and their lengths.

    The paper inflates the obstacles by 1 m "to account for robot size and for safety"; this
    shows what that margin costs in path length (the planner's seed is the same for each)."""
    import dataclasses

    from paper_repro.planning import rrt_star
    from paper_repro.planning.map2d import ObstacleMap
    from paper_repro.scenario import TRAJECTORY_GOALS

    canvas = TopDown.around(TRAINING, margin=1.0, pixels_per_metre=22.0).draw_grid(1.0)
    canvas.draw_scenario(TRAINING, inflate=0.0, goal_areas=False)
    start, target = np.asarray(TRAINING.start_position), TRAJECTORY_GOALS[goal]
    lengths = {}
    for i, inflate in enumerate(inflations):
        world = ObstacleMap.from_scenario(TRAINING, inflate=inflate)
        for shape in world.shapes:
            canvas.draw_shape(shape, plots.color(i), 1)
        plan = rrt_star.plan(world, start, target, dataclasses.replace(config, inflate=inflate), seed=seed)
        canvas.draw_polyline(plan.waypoints, plots.color(i), 2)
        lengths[inflate] = plan.length
    canvas.draw_point(target[:2], GOAL, radius=6)
    canvas.draw_title(f"RRT* to {goal}: " + ", ".join(f"inflate {k:g} m -> {v:.2f} m" for k, v in lengths.items()))
    canvas.draw_legend([(f"inflate {k:g} m", plots.color(i)) for i, k in enumerate(inflations)]).draw_scale_bar(5.0)
    return canvas.image, lengths
