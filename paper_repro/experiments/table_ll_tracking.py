"""``table-ll``'s second part: the LL policy as a motion controller under the HL's use, against PD.

The paper's 20-goal test (``table_ll``) starts every goal from rest. The HL policy re-issues a
body-frame subgoal every 0.5 s from wherever the vehicle is; this table measures that use
through ``paper_repro/HighLevel-v0`` (protocol: ``agents/low_level/tracking.py``), for the
shipped learned LL (as deployed, mirror-symmetrised; and its actor as trained, for comparison) and the
PD controller on the same commands, in the env's default subgoal frame (depth and heading held
between subgoals) and, for the learned LL, re-anchored at the measured pose as kit v1 did
(``HighLevelEnvConfig.subgoal_reference``):

  figures/table_ll_tracking.md|csv|tex        re-issued commands: heading, progress, drift, straightness
  figures/table_ll_tracking_paths.md|csv|tex  carrot subgoals along RRT* paths to the trajectory goals
  data/results/ll_tracking.json               every run's metrics and 10 Hz poses (mm)
  figures/ll_tracking.png                     top-down paths of the commands, learned beside PD
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from paper_repro import paths
from paper_repro.agents.low_level import tracking
from paper_repro.experiments import parallel, results
from paper_repro.report import plots, tables
from paper_repro.scenario import TRAINING, TRAJECTORY_GOALS

STEM = "table_ll_tracking"
PATHS_STEM = "table_ll_tracking_paths"
RESULTS_NAME = results.LL_TRACKING
FIGURE_NAME = "ll_tracking.png"
CONTROLLERS = {"learned": "learned SAC+HER (mirror-symmetrised)",
               "learned_pose": "learned SAC+HER (mirror-symmetrised), re-anchored at the measured pose",
               "learned_as_trained": "learned SAC+HER, as trained, re-anchored at the measured pose", "pd": "PD"}
# Per row: (the controller, the HL env's subgoal frame; None: the env's default, depth and heading held).
VARIANTS = {"learned": ("learned", None), "learned_pose": ("learned", "pose"),
            "learned_as_trained": ("learned_as_trained", "pose"), "pd": ("pd", None)}


def rrt_star_paths() -> dict[str, np.ndarray]:
    """Per trajectory goal, the trajectory table's first RRT* plan (its seed, settings and map)."""
    from paper_repro.experiments import table_trajectory
    from paper_repro.planning import rrt_star
    from paper_repro.planning.map2d import ObstacleMap

    config = table_trajectory.default_config()
    obstacle_map = ObstacleMap.from_scenario(TRAINING, config.rrt.inflate, config.rrt.bounds_margin)
    return {name: rrt_star.plan(obstacle_map, TRAINING.start_position, table_trajectory.goal_point(name), config.rrt,
                                table_trajectory.plan_seed(config, k, 0)).waypoints
            for k, name in enumerate(config.goals)}


@dataclasses.dataclass(frozen=True)
class TrackingRun:
    """One tracking run: a controller on a command (by name) or along an RRT* path (to a goal)."""

    controller: str
    command: str | None = None
    goal: str | None = None
    waypoints: tuple[tuple[float, ...], ...] = ()
    seed: int = 0  # every run resets with seed 0, as before: the runs differ by their commands
    dynamics: str | None = None  # the vehicle preset (None: the default one)
    rounded: bool = True  # poses and metrics rounded for the shipped records; False: metrics as measured, no poses


class TrackingWorker:
    """One worker's HL env per controller and vehicle preset, each built on first use and reused."""

    def __init__(self):
        self.envs: dict[tuple[str, str | None], Any] = {}

    def env(self, variant: str, dynamics: str | None = None):
        """The env of a row of :data:`VARIANTS` (a controller in a subgoal frame)."""
        if (variant, dynamics) not in self.envs:
            controller, frame = VARIANTS[variant]
            if dynamics is not None and controller.startswith("learned"):  # that preset's shipped LL policy
                from paper_repro.control import learned

                controller = learned.load_controller(dynamics=dynamics, mirror=controller == "learned")
            self.envs[variant, dynamics] = tracking.make_env(controller, dynamics=dynamics, subgoal_reference=frame)
        return self.envs[variant, dynamics]

    def close(self) -> None:
        for env in self.envs.values():
            env.close()


def tracking_run(worker: TrackingWorker, spec: TrackingRun) -> dict[str, Any]:
    """One command or path run from its seeded reset."""
    env = worker.env(spec.controller, spec.dynamics)
    if spec.command is not None:
        result = tracking.run_command(env, tracking.command(spec.command), seed=spec.seed)
        out = {"controller": spec.controller}
    else:
        result = tracking.track_path(env, np.asarray(spec.waypoints), seed=spec.seed)
        out = {"controller": spec.controller, "goal": spec.goal}
    if spec.rounded:
        return {**out, **_rounded(result)}
    return {**out, **{k: v for k, v in result.items() if k != "poses"}}


def measure(controllers: tuple[str, ...] = tuple(CONTROLLERS), workers: int | None = 1) -> dict[str, Any]:
    """Every command and every RRT* path with each controller (``workers`` processes); records
    without the poses' full precision."""
    waypoints = rrt_star_paths()
    specs = [TrackingRun(name, command=cmd.name) for name in controllers for cmd in tracking.COMMANDS]
    specs += [TrackingRun(name, goal=goal, waypoints=tuple(map(tuple, np.asarray(points).tolist())))
              for name in controllers for goal, points in waypoints.items()]
    runs = parallel.run_episodes(tracking_run, specs, TrackingWorker, workers=workers, desc="LL tracking",
                                 name=lambda s: f"{s.controller} on {s.command or 'the RRT* path to ' + s.goal}")
    return {"start": list(tracking.TRACKING_START), "commands": [r for r in runs if "command" in r],
            "paths": [r for r in runs if "goal" in r],
            "rrt_star_waypoints": {k: np.round(v, 3).tolist() for k, v in waypoints.items()}}


def _rounded(result: dict[str, Any]) -> dict[str, Any]:
    out = {k: (round(v, 4) if isinstance(v, float) else v) for k, v in result.items() if k != "poses"}
    out["poses"] = np.round(result["poses"], 3).tolist()
    return out


def _by(records: list[dict], key: str) -> dict[tuple[str, str], dict]:
    return {(r[key], r["controller"]): r for r in records}


def command_rows(records: dict[str, Any]) -> list[list[Any]]:
    runs = _by(records["commands"], "command")
    rows = []
    for cmd in tracking.COMMANDS:
        reference = runs.get((cmd.name, "pd"))
        for controller, label in CONTROLLERS.items():
            r = runs.get((cmd.name, controller))
            if r is None:
                continue
            ratio = r["progress_m"] / reference["progress_m"] if reference and reference["progress_m"] > 0 else None
            ok = tracking.meets_targets(r, reference) and tracking.within_lateral_drift(r) if reference else None
            rows.append([cmd.name, label, r["max_abs_yaw_deg"], r["progress_m"], ratio, r["max_cross_track_m"],
                         r.get("course_error_deg"), r["path_length_m"], r["path_over_displacement"],
                         r.get("max_depth_error_m"), "yes" if ok else "no"])
    return rows


def path_rows(records: dict[str, Any]) -> list[list[Any]]:
    runs = _by(records["paths"], "goal")
    rows = []
    for goal in TRAJECTORY_GOALS:
        for controller, label in CONTROLLERS.items():
            r = runs.get((goal, controller))
            if r is not None:
                ended = "yes" if r["reached"] else (f"no: hit the {r.get('collision_with') or 'scene'}"
                                                   if r["collided"] else "no: time limit")
                rows.append([goal, label, ended, r["mean_cross_track_m"],
                             r["max_cross_track_m"], r["mean_heading_error_deg"], r.get("max_depth_error_m"),
                             r["planned_length_m"], r["path_length_m"], r["duration_s"]])
    return rows


COMMAND_HEADER = ["Command", "LL controller", "Max |yaw change| (deg)", "Progress (m)", "Progress / PD's",
                  "Max cross-track (m)", "Course error (deg)", "Path (m)", "Path / displacement", "Max depth error (m)",
                  "Meets targets"]
PATH_HEADER = ["RRT* path to", "LL controller", "Reached end", "Mean cross-track (m)", "Max cross-track (m)",
               "Mean heading error (deg)", "Max depth change (m)", "Planned (m)", "Flown (m)", "Time (s)"]


def figure(records: dict[str, Any]) -> np.ndarray:
    """Top-down paths of each command (start at the left), learned beside PD, on one scale."""
    runs = _by(records["commands"], "command")
    start = np.asarray(records["start"][:2])
    panels = []
    for cmd in tracking.COMMANDS:
        image = plots.canvas(300, 300)
        ax = plots.Axes(image, (0, 0, 300, 300), (-1.0, 8.0), (-4.5, 4.5), title=cmd.name, xlabel="x (m)",
                        ylabel="y (m)", equal=True)
        for controller, colour in (("pd", plots.GREY), ("learned_as_trained", plots.PALETTE[6]),
                                   ("learned_pose", plots.PALETTE[2]), ("learned", plots.BLUE)):
            r = runs.get((cmd.name, controller))
            if r is not None:
                xy = np.asarray(r["poses"])[:, :2] - start
                ax.line(xy[:, 0], xy[:, 1], colour, thickness=2)
        ax.marker(0.0, 0.0, plots.BLACK, size=4, kind="s")
        panels.append(image)
    rows = [plots.stack(panels[i:i + 3], vertical=False) for i in range(0, len(panels), 3)]
    body = plots.stack(rows)
    legend = plots.legend_band([("learned LL, mirror-symmetrised", plots.BLUE),
                                ("same, re-anchored at the measured pose", plots.PALETTE[2]),
                                ("learned LL as trained, re-anchored", plots.PALETTE[6]),
                                ("PD", plots.GREY), ("start", plots.BLACK)], body.shape[1],
                               kinds=["line", "line", "line", "line", "s"])
    return plots.titled(plots.stack([body, legend]), "Subgoals re-issued every 0.5 s for 8 s (HighLevel-v0)")


def write(records: dict[str, Any]) -> dict[str, Any]:
    """Both tables, the records and the figure from measured records."""
    commands = tables.write_table(
        STEM, COMMAND_HEADER, command_rows(records), caption="LL tracking: subgoals re-issued at 2 Hz (HighLevel-v0)",
        notes=[f"Each command is re-issued every HL step (0.5 s) for 8 s from {tuple(records['start'])} "
               "(x, y, z, yaw; open water beside the training scene), with no heading change; the ideal path is "
               "the straight line along the mean commanded direction.",
               "Max |yaw change|: unwrapped (one spin = 360 deg). Progress: along the ideal line. Cross-track: "
               "largest distance from it. Course error: the angle of the net displacement from the ideal line, + to "
               "its left (a straight run that drifts has path / displacement ~1 and its drift in this angle). "
               "Lengths 2D, from the true 10 Hz poses. Depth error: against the start's depth plus the dz issued "
               "so far.",
               "Subgoal frame: the env's default holds the previous subgoal's depth and heading as the next "
               "subgoal's reference (within 0.2 m and 0.2 rad of the measured ones); 're-anchored at the measured "
               "pose' is kit v1's frame, in which what the LL leaves undone within its tolerance builds up.",
               f"Targets: max |yaw change| <= {tracking.MAX_YAW_DEG:g} deg, progress >= "
               f"{100 * tracking.MIN_PROGRESS_VS_PD:.0f} % of PD's, path / displacement <= "
               f"{tracking.MAX_PATH_OVER_DISPLACEMENT:g} (or PD's + 0.01), max cross-track (lateral drift) <= "
               f"{tracking.MAX_LATERAL_DRIFT_M:g} m."])
    path_tables = tables.write_table(
        PATHS_STEM, PATH_HEADER, path_rows(records), caption="LL tracking: carrot subgoals along RRT* paths",
        notes=["Every HL step the subgoal is the path point 1.9 m past the vehicle's progress along one RRT* path "
               "(OMPL, 5000 iterations, 1 m map), in the body frame, with the heading turned along the path there; "
               "the run ends within 0.5 m of the path's end.",
               "Cross-track: distance to the path (2D); heading error: against the path's tangent; 10 Hz true poses. "
               "The subgoals keep the depth (dz = 0): a run that sinks onto the seafloor ends there. Max depth "
               "change: from the start's depth."])
    results_path = results.write(RESULTS_NAME, records, separators=(",", ":"))
    png = plots.save_png(figure(records), paths.figures_dir() / FIGURE_NAME)
    return {"tables": {**commands, **{f"paths_{k}": v for k, v in path_tables.items()}}, "results": results_path,
            "figure": png}


def run(workers: int | None = None) -> dict[str, Any]:
    """Measure with the shipped LL policy and PD (``workers`` processes, default one per core),
    write everything, print the headline."""
    records = measure(workers=workers)
    written = write(records)
    runs = _by(records["commands"], "command")
    for cmd in tracking.COMMANDS[:3]:
        r = runs[(cmd.name, "learned")]
        print(f"table-ll tracking: {cmd.name}: max |yaw| {r['max_abs_yaw_deg']:.1f} deg, progress "
              f"{r['progress_m']:.2f} m (PD {runs[(cmd.name, 'pd')]['progress_m']:.2f} m), drift "
              f"{r['max_cross_track_m']:.2f} m, path/displacement {r['path_over_displacement']:.3f}")
    for path in [*written["tables"].values(), written["results"], written["figure"]]:
        print(f"  wrote {path}")
    return records


def read_records() -> dict[str, Any] | None:
    """The committed records (for ``make figures``), validated, or None."""
    return results.read(RESULTS_NAME)

