"""The demo-acquisition figures (OpenCV PNG): the tool's view and the recorded trajectories.

* ``demo_tool_view.png``: what an operator sees in the demonstration tool (control pad,
  camera in the centre, sonar top right, goal cue bottom right), captured a few steps into
  a real episode flown by the scripted expert, as the paper's demo-acquisition figure.
* ``demo_trajectories.png``: top-down view of every recorded demo's true path over the
  scenario map (obstacle footprints, their 1 m inflated outlines, start, training goal
  areas), coloured by goal area; nearby open-water goals are ringed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import cv2
import numpy as np

from paper_repro import paths
from paper_repro.demos import dataset as ds
from paper_repro.demos.expert import ScriptedExpert
from paper_repro.report.topdown import PALETTE, TopDown
from paper_repro.scenario import get_scenario

TOOL_VIEW_FILE = "demo_tool_view.png"
TRAJECTORIES_FILE = "demo_trajectories.png"
AREA_COLORS = {"near_cube": PALETTE[1], "behind_cone": PALETTE[0], "near_cylinder": PALETTE[2]}
MAP_INFLATION = 1.0  # m: the paper's planner inflation, drawn as dashed outlines


def tool_view_figure(path: str | Path | None = None, goal_area: str = "behind_cone", seed: int = 0,
                     steps: int = 8, controller: str = "default") -> Path:
    """Fly ``steps`` expert steps toward ``goal_area`` through the tool and save its view."""
    image = tool_view_image(goal_area, seed, steps, controller)
    return _write(path or paths.figures_dir() / TOOL_VIEW_FILE, image)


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


def trajectories_figure(episodes: Sequence[ds.Episode], path: str | Path | None = None,
                        title: str | None = None) -> Path:
    """Save the top-down picture of the episodes' true paths (``demo_trajectories.png``)."""
    return _write(path or paths.figures_dir() / TRAJECTORIES_FILE, trajectories_image(episodes, title))


def trajectories_image(episodes: Sequence[ds.Episode], title: str | None = None) -> np.ndarray:
    """Top-down picture (BGR) of the episodes' true paths over the scenario map."""
    if not episodes:
        raise ValueError("trajectories_figure needs at least one episode; record demos first (make demos)")
    scenario = get_scenario(str(episodes[0].metadata.get("scenario", "training")))
    points = np.concatenate([e.poses[:, :2] for e in episodes if e.poses is not None] or [np.zeros((1, 2))])
    canvas = TopDown.around(scenario, points, margin=2.0, pixels_per_metre=32.0, include_unseen=False)
    canvas.draw_grid(1.0)
    canvas.draw_scenario(scenario, inflate=MAP_INFLATION)
    for episode in episodes:
        if episode.poses is None:
            continue
        color = AREA_COLORS.get(str(episode.metadata.get("goal_area")), PALETTE[3])
        canvas.draw_polyline(episode.poses[:, :2], color, 1)
        goal = episode.metadata.get("goal")
        if goal is not None:
            nearby = episode.metadata.get("goal_kind") == "nearby"
            canvas.draw_point(goal[:2], color, radius=4 if nearby else 3, filled=not nearby)
    canvas.draw_scenario(scenario, labels=False, obstacles=False)  # start and areas on top of the paths
    counts = ds.statistics(episodes)
    sources = ", ".join(f"{n} {s}" for s, n in counts["by_source"].items())
    controllers = ", ".join(counts["ll_controllers"])
    canvas.draw_title(title or f"{counts['episodes']} demonstrations ({sources}; LL: {controllers}); "
                               f"{counts['transitions']} transitions")
    canvas.draw_legend([(name, color) for name, color in AREA_COLORS.items()]
                       + [("open ring: goal in nearby open water", (90, 90, 90)),
                          ("dashed: footprints inflated 1 m; paths end 1.9 m from the goal", (150, 150, 150))])
    canvas.draw_scale_bar(5.0)
    return canvas.image


def _write(path: str | Path, image: np.ndarray) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), image):
        raise OSError(f"OpenCV could not write {path}")
    return path
