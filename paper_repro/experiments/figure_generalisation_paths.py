"""``generalisation_cylinder_paths.png``: where each policy flies on its way behind the paper's cylinder.

The two areas behind the lying cylinder (the unseen one and its occluded variant) are where the
policies of ``table-generalisation`` differ most, and their rows say only that a run hit the
cylinder. This draws, per policy, the flown paths of the table's own episodes to both areas from
above (green: reached, red: failed) and their height over the seafloor against time, with the
cylinder's top marked: whether a run went round an end, cut a corner or tried to pass over.
It reads the per-episode records (``data/results/table_generalisation.json``), so it never re-runs
an episode.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from paper_repro.experiments.success_tables import FAILURE_BGR as FAILURE, SUCCESS_BGR as SUCCESS
from paper_repro.report import plots
from paper_repro.report.topdown import TopDown
from paper_repro.scenario import CYLINDER, get_scenario

FIGURE_NAME = "generalisation_cylinder_paths.png"
AREAS = ("behind_cylinder", "behind_cylinder_occluded")
SCENE = "training_occluded"  # the paper's scene with the occluded variants (table_generalisation.SETS)
BOUNDS = (-1.0, 20.5, -11.5, 2.0)  # m: the start, the cylinder and both areas
PIXELS_PER_METRE = 20.0
HL_STEP_S = 0.5  # the HL env's 2 Hz: a record's path spans steps x 0.5 s


def episodes(records: Sequence[Mapping[str, Any]], policy: str) -> list[Mapping[str, Any]]:
    """``policy``'s episodes to the areas behind the cylinder, in the table's order."""
    return [r for r in records if r["policy"] == policy and r["set"] == "paper_scene" and r["goal_area"] in AREAS]


def panel(chosen: Sequence[Mapping[str, Any]], title: str) -> np.ndarray:
    """One policy: its paths from above over the scene, and their heights against time below."""
    scene = get_scenario(SCENE)
    view = TopDown(BOUNDS, PIXELS_PER_METRE).draw_grid(1.0).draw_scenario(scene, include_unseen=True)
    for r in chosen:
        view.draw_polyline(np.asarray(r["path"]), SUCCESS if r["success"] else FAILURE, 1)
    reached = sum(bool(r["success"]) for r in chosen)
    view.draw_title(f"{title}: {reached}/{len(chosen)} reached")
    width = view.image.shape[1]
    series = [plots.Series(np.linspace(0.0, HL_STEP_S * r["steps"], len(r["path"])), np.asarray(r["path"])[:, 2],
                           color=SUCCESS if r["success"] else FAILURE, markers=False) for r in chosen]
    heights = plots.line_plot(series, xlabel="time (s)", ylabel="height (m)", size=(width, 170), ylim=(0.5, 4.0),
                              hlines=[(CYLINDER.height, "cylinder top")])
    return plots.stack([view.image, heights])


def image(raw: Mapping[str, Any]) -> np.ndarray | None:
    """Every policy of the records with episodes behind the cylinder, three panels a row; None: none has."""
    records = raw["records"]
    panels = [panel(chosen, policy) for policy in raw["policies"] if (chosen := episodes(records, policy))]
    if not panels:
        return None
    rows = [plots.stack(panels[i:i + 3], vertical=False, gap=8) for i in range(0, len(panels), 3)]
    body = plots.stack(rows, gap=8)
    legend = plots.legend_band([("reached", SUCCESS), ("failed", FAILURE)], body.shape[1])
    return plots.titled(plots.stack([body, legend]),
                        "Behind the cylinder (unseen) and its occluded variant: every table-generalisation run")
