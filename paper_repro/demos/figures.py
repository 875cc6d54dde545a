"""The demo-acquisition figures (OpenCV PNG): the tool's view and the recorded trajectories.

* ``demo_tool_view.png``: what an operator sees in the demonstration tool (control pad,
  camera in the centre, sonar top right, goal cue bottom right), captured a few steps into
  a real episode flown by the scripted expert, as the paper's demo-acquisition figure.
* ``demo_trajectories.png``: top-down view of every recorded demo's true path over the
  scenario map (obstacle footprints, their 1 m inflated outlines, start, training goal
  areas), coloured by goal area; nearby open-water goals are ringed. It is drawn from each
  demo's path record (:func:`path_records`, mm precision), so the picture made when the demos
  are recorded and the one ``make figures`` redraws from ``data/results/demo_paths.json``
  are the same.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from paper_repro import atomic, paths
from paper_repro.demos import dataset as ds
from paper_repro.demos.expert import ScriptedExpert
from paper_repro.report.topdown import PALETTE, TopDown
from paper_repro.scenario import get_scenario

TOOL_VIEW_FILE = "demo_tool_view.png"
TRAJECTORIES_FILE = "demo_trajectories.png"
AREA_COLORS = {"near_cube": PALETTE[1], "behind_cone": PALETTE[0], "near_cylinder": PALETTE[2]}
PATH_METADATA = ("scenario", "goal_area", "goal_kind", "goal", "source", "ll_controller")
MAP_INFLATION = 1.0  # m: the paper's planner inflation, drawn as dashed outlines


def tool_view_figure(path: str | Path | None = None, goal_area: str = "behind_cone", seed: int = 0,
                     steps: int = 8, controller: str = "default") -> Path:
    """Fly ``steps`` expert steps toward ``goal_area`` through the tool and save its view."""
    image = tool_view_image(goal_area, seed, steps, controller)
    return atomic.write_png(path or paths.figures_dir() / TOOL_VIEW_FILE, image)


def tool_view_image(goal_area: str = "behind_cone", seed: int = 0, steps: int = 8,
                    controller: str = "default") -> np.ndarray:
    """The tool's view (BGR) after ``steps`` expert steps toward ``goal_area``."""
    from paper_repro.demos.teleop import TeleopSession

    session = TeleopSession(controller=controller)
    try:
        info = session.new_episode(goal_area=goal_area, seed=seed)
        expert = ScriptedExpert(session.env.scenario)
        expert.reset(info["pose"], info["goal"])
        for _ in range(steps):
            if session.done:
                break
            session.step(expert.act(session.observation, session.info))
        session.adjust_yaw(+1)  # show a pending yaw change on the pad, as mid-operation
        return session.view()
    finally:
        session.env.close()


def trajectories_figure(episodes: Sequence[ds.Episode] | Sequence[Mapping[str, Any]],
                        path: str | Path | None = None, title: str | None = None) -> Path:
    """Save the top-down picture of the episodes' true paths (``demo_trajectories.png``).

    ``episodes``: recorded demos, or their :func:`path_records` (what ``make figures`` redraws
    from when the dataset itself is not on disk)."""
    return atomic.write_png(path or paths.figures_dir() / TRAJECTORIES_FILE, trajectories_image(episodes, title))


def path_records(episodes: Sequence[ds.Episode]) -> list[dict[str, Any]]:
    """What the trajectories figure needs of each demo: its metadata, its length in HL steps and its
    true (x, y) path at mm precision; small enough to commit (``data/results/demo_paths.json``)."""
    records = []
    for e in episodes:
        if e.poses is None:
            continue
        meta = {k: e.metadata.get(k) for k in PATH_METADATA}
        meta["goal"] = None if meta["goal"] is None else [float(v) for v in meta["goal"]]
        records.append({**meta, "length": e.length, "xy": np.round(e.poses[:, :2].astype(np.float64), 3).tolist()})
    return records


def trajectories_image(episodes: Sequence[ds.Episode] | Sequence[Mapping[str, Any]],
                       title: str | None = None) -> np.ndarray:
    """Top-down picture (BGR) of the episodes' true paths over the scenario map."""
    records = [e for e in episodes if isinstance(e, Mapping)] or path_records(episodes)
    if not records:
        raise ValueError("trajectories_figure needs at least one episode with poses; record demos first (make demos)")
    scenario = get_scenario(str(records[0].get("scenario") or "training"))
    points = np.concatenate([np.asarray(r["xy"], np.float64) for r in records])
    canvas = TopDown.around(scenario, points, margin=2.0, pixels_per_metre=32.0, include_unseen=False)
    canvas.draw_grid(1.0)
    canvas.draw_scenario(scenario, inflate=MAP_INFLATION)
    for record in records:
        color = AREA_COLORS.get(str(record["goal_area"]), PALETTE[3])
        canvas.draw_polyline(np.asarray(record["xy"], np.float64), color, 1)
        if record["goal"] is not None:
            nearby = record["goal_kind"] == "nearby"
            canvas.draw_point(record["goal"][:2], color, radius=4 if nearby else 3, filled=not nearby)
    canvas.draw_scenario(scenario, labels=False, obstacles=False)  # start and areas on top of the paths
    sources: dict[str, int] = {}
    for record in records:
        sources[str(record["source"])] = sources.get(str(record["source"]), 0) + 1
    sources_text = ", ".join(f"{n} {s}" for s, n in sorted(sources.items()))
    controllers = ", ".join(sorted({str(r["ll_controller"]) for r in records}))
    transitions = sum(int(r["length"]) for r in records)
    canvas.draw_title(title or f"{len(records)} demonstrations ({sources_text}; LL: {controllers}); "
                               f"{transitions} transitions")
    canvas.draw_legend([(name, color) for name, color in AREA_COLORS.items()]
                       + [("open ring: goal in nearby open water", (90, 90, 90)),
                          ("dashed: footprints inflated 1 m; paths end 1.9 m from the goal", (150, 150, 150))])
    canvas.draw_scale_bar(5.0)
    return canvas.image



def expert_routes_image(goals: Mapping[str, Sequence[float]], config: Any = None) -> np.ndarray:
    """The scripted expert's planned route from the start to each named goal [x, y, z], drawn on the
    map with the footprints it plans around, so a reader can see where the demos will fly."""
    from paper_repro.config import ExpertConfig

    scenario = get_scenario("training")
    expert = ScriptedExpert(scenario, config or ExpertConfig())
    start = np.array([*scenario.start_position, 0.0, 0.0, scenario.start_yaw])
    routes = {name: expert.reset(start, np.array([*goal[:3], 0.0, 0.0, 0.0])) for name, goal in goals.items()}
    points = np.concatenate([route.points for route in routes.values()])
    canvas = TopDown.around(scenario, points, margin=2.0, pixels_per_metre=32.0, include_unseen=False)
    canvas.draw_grid(1.0).draw_scenario(scenario, inflate=MAP_INFLATION)
    for i, (name, route) in enumerate(routes.items()):
        canvas.draw_polyline(route.points, PALETTE[i % len(PALETTE)], 2)
        canvas.draw_point(route.points[-1], PALETTE[i % len(PALETTE)], radius=5)
    canvas.draw_title("expert routes: " + ", ".join(f"{name} {route.length:.1f} m" for name, route in routes.items()))
    canvas.draw_legend([(name, PALETTE[i % len(PALETTE)]) for i, name in enumerate(routes)]).draw_scale_bar(5.0)
    return canvas.image
