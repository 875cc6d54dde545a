"""What the trajectory-length records say: per (method, goal) counts and length statistics.

Both the table (``table_trajectory``) and the figures drawn from its records
(``figure_rrt_star``, ``figure_learned_paths``) read ``trajectory_runs.json`` through this
module, so the table can draw the figures without the figures importing the table back.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

METHODS = ("rrt_star", "learned", "potential_field")
METHOD_LABELS = {"rrt_star": "RRT* + PD", "learned": "Ours (HL + LL policy)", "potential_field": "PF + PD"}
GOAL_LABELS = {"behind_cone": "Behind Cone", "cone_cylinder": "Cone Cylinder", "cube_cone": "Cube Cone",
               "far_behind_cone": "Far Behind Cone"}


def summarize(records: Mapping[str, Any]) -> dict[tuple[str, str], dict[str, Any]]:
    """(method, goal) -> runs, reached, collisions and length statistics of the reached runs."""
    out: dict[tuple[str, str], dict[str, Any]] = {}
    goals = list(records["goals"])
    for method in METHODS:
        for goal in goals:
            chosen = [r for r in records["runs"] if r["method"] == method and r["goal"] == goal]
            plans = [p for p in records["plans"] if p["method"] == method and p["goal"] == goal]
            lengths = np.array([r["length"] for r in chosen if r["success"]], dtype=np.float64)
            out[(method, goal)] = {
                "runs": len(chosen),
                "reached": sum(r["success"] for r in chosen),
                "collisions": sum(r["collided"] for r in chosen),
                "avg": float(lengths.mean()) if lengths.size else None,
                "std": float(lengths.std()) if lengths.size else None,  # population std over the runs
                "min": float(lengths.min()) if lengths.size else None,
                "max": float(lengths.max()) if lengths.size else None,
                "planned": float(np.mean([p["length"] for p in plans if p["success"]]))
                if any(p["success"] for p in plans) else None,
                "plan_failures": [p["reason"] for p in plans if not p["success"]],
            }
    return out
