"""``table-trajectory``: the paper's trajectory-length table (RRT* + PD vs. ours vs. PF + PD).

Protocol (the paper's "RRT* Sampling Based Planner" section): four goals,
``scenario.TRAJECTORY_GOALS`` (behind cone, cone-cylinder, cube-cone, far behind cone). For each
goal, 3 RRT* paths (OMPL, 5000 iterations, different seeds) on the 2D footprint map inflated by
1 m, each executed 5 times by the PD waypoint follower on the simulated vehicle: 15 runs per goal.
The potential-field planner gets the same map, follower and counts: 3 plans per goal (its descent
is deterministic; the seed only drives the random walks that escape local minima, so plans that
need no escape are identical), each executed 5 times; a plan that stays stuck counts its 5 runs
as not reached. Trajectories are the true 10 Hz positions; length is 2D (see
``planning/follower.py``). Statistics (avg, std, min, max) are over the runs that reached the
goal; success and collision counts are reported beside them.

The learned policy's rows ("our method", 10 runs per goal) are filled by a *learned source*: a
function ``source(goal_name, goal_xyz, n_runs, seed)`` returning runs with 10 Hz ``positions``
(T, 3), ``success`` and ``collided`` (an :class:`Execution` or a dict with those keys). Pass it to
:func:`run` or name it in ``LEARNED_SOURCE``; until then the rows say "pending". For a
like-for-like length, a learned run should start at the scenario's start and end by the
follower's rule (within ``FollowerConfig.goal_tolerance`` = 0.2 m of the goal): the HL env's own
success radius (1.9 m) would cut almost 2 m off every trajectory.

Outputs: ``figures/table_trajectory_length.{md,csv,tex}`` (the paper's numbers beside ours),
``data/results/trajectory_runs.json`` (every plan and run, with its trajectory) and
``figures/rrt_star_planner.png``. Work is checkpointed per run in ``build/`` and resumed.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import platform
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from paper_repro import atomic, config as config_lib, paths, targets
from paper_repro.config import TrajectoryTableConfig
from paper_repro.experiments import paper_numbers, results
from paper_repro.experiments.trajectory_summary import GOAL_LABELS, METHOD_LABELS, METHODS, summarize
from paper_repro.scenario import TRAINING, TRAJECTORY_GOALS

STEM = "table_trajectory_length"
RESULTS_NAME = results.TRAJECTORY_RUNS
FIGURE_NAME = "rrt_star_planner.png"
PENDING = "pending (HL policy not trained yet)"

# "module:function" of the learned-policy source. Its module's ``available()`` says whether a
# trained HL policy exists; while it does not, the learned rows stay pending.
LEARNED_SOURCE: str | None = "paper_repro.experiments.learned_trajectories:learned_runs"

LearnedSource = Callable[[str, np.ndarray, int, int], Sequence[Any]]


# The paper's Table "trajectory length" (m): its own row label and (avg, std, min, max) from
# ``paper_numbers`` (the kit's one transcription of the paper).
PAPER: dict[str, dict[str, tuple[str, tuple[float, float, float, float]]]] = {
    "rrt_star": {
        "behind_cone": ("Behind Cone Rrt Star", paper_numbers.TRAJECTORY_RRT_STAR["behind_cone"]),
        "cone_cylinder": ("Cone Cylinder Rrt Star Level", paper_numbers.TRAJECTORY_RRT_STAR["cone_cylinder"]),
        "cube_cone": ("Cube Cone Rrt Star Level", paper_numbers.TRAJECTORY_RRT_STAR["cube_cone"]),
        "far_behind_cone": ("Far Behind Cone Rrt Star", paper_numbers.TRAJECTORY_RRT_STAR["far_behind_cone"]),
    },
    "learned": {
        "behind_cone": ("Behind Cone", paper_numbers.TRAJECTORY_LEARNED["behind_cone"]),
        "cone_cylinder": ("Cone Cylinder", paper_numbers.TRAJECTORY_LEARNED["cone_cylinder"]),
        "cube_cone": ("Cube Cone", paper_numbers.TRAJECTORY_LEARNED["cube_cone"]),
        "far_behind_cone": ("Far Behind Cone", paper_numbers.TRAJECTORY_LEARNED["far_behind_cone"]),
    },
    "potential_field": {
        "behind_cone": ("Behind Cone PF Placeholder", paper_numbers.TRAJECTORY_POTENTIAL_FIELD["behind_cone"]),
        "cone_cylinder": ("Cone Cylinder PF", paper_numbers.TRAJECTORY_POTENTIAL_FIELD["cone_cylinder"]),
        "cube_cone": ("Cube Cone PF", paper_numbers.TRAJECTORY_POTENTIAL_FIELD["cube_cone"]),
        "far_behind_cone": ("Far Behind Cone PF placeholder",
                            paper_numbers.TRAJECTORY_POTENTIAL_FIELD["far_behind_cone"]),
    },
}

HEADER = ["Scenario", "Method", "Paper row", "Paper avg", "Paper std", "Paper min", "Paper max",
          "Ours avg", "Ours std", "Ours min", "Ours max", "Reached", "Collisions", "Planned (mean)",
          "Shortest inflated path"]


# ---------------------------------------------------------------------------------- protocol


def default_config() -> TrajectoryTableConfig:
    """The protocol at the current scale (paper: 3 paths x 5 executions, 5000 iterations)."""
    return TrajectoryTableConfig.for_scale()


def goal_point(name: str) -> np.ndarray:
    try:
        return np.asarray(TRAJECTORY_GOALS[name], dtype=np.float64)
    except KeyError:
        raise ValueError(f"unknown trajectory goal {name!r}; known: {', '.join(TRAJECTORY_GOALS)}") from None


def plan_seed(config: TrajectoryTableConfig, goal_index: int, path_index: int) -> int:
    """Seed of one plan (OMPL needs > 0; readable: seed * 1000 + goal * 10 + path + 1)."""
    return config.seed * 1000 + goal_index * 10 + path_index + 1


def run_seed(config: TrajectoryTableConfig, method: str, goal_index: int, path_index: int, execution: int) -> int:
    """Seed of one follower run (start offset and actuation noise), distinct per unit."""
    sequence = np.random.SeedSequence([config.seed, METHODS.index(method), goal_index, path_index, execution])
    return int(sequence.generate_state(1)[0])


def fingerprint(config: TrajectoryTableConfig) -> str:
    """A short hash of the protocol (and of where a learned run ends), so a checkpoint is resumed only by
    the same protocol."""
    from paper_repro.experiments.learned_trajectories import END_RULE

    text = json.dumps({"config": config_lib.describe(config), "learned_end": END_RULE}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class _Checkpoint:
    """Per-unit results in ``build/``, saved after every unit, resumed when the protocol matches."""

    def __init__(self, config: TrajectoryTableConfig, path: Path | None = None):
        self.path = path or paths.build_dir() / f"table_trajectory_checkpoint_{config_lib.scale()}.json"
        self.key = fingerprint(config)
        self.plans: dict[str, dict] = {}
        self.runs: dict[str, dict] = {}
        if self.path.exists():
            try:
                saved = json.loads(self.path.read_text())
            except json.JSONDecodeError:
                saved = {}
            if saved.get("fingerprint") == self.key:
                self.plans, self.runs = saved.get("plans", {}), saved.get("runs", {})

    def save(self) -> None:
        atomic.write_json(self.path, {"fingerprint": self.key, "plans": self.plans, "runs": self.runs})

    def remove(self) -> None:
        self.path.unlink(missing_ok=True)


@dataclasses.dataclass(frozen=True)
class Unit:
    """One unit of the protocol for a worker: a plan, a follower run of a plan, or a learned run."""

    key: str  # "method/goal/path/execution" (a plan: "method/goal/path")
    kind: str  # "plan" | "follow" | "learned"
    method: str
    goal: str
    goal_index: int
    path_index: int
    seed: int
    execution: int = 0
    waypoints: tuple[tuple[float, ...], ...] = ()
    recording: str | None = None  # a rerun recording's name (follower runs)


class TrajectoryWorker:
    """One worker's maps, waypoint follower and learned-policy env, each built on first use and reused."""

    def __init__(self, config: TrajectoryTableConfig):
        self.config = config
        self._built: dict[str, Any] = {}

    def get(self, name: str) -> Any:
        if name not in self._built:
            from paper_repro.experiments import learned_trajectories
            from paper_repro.planning.follower import WaypointFollower
            from paper_repro.planning.map2d import ObstacleMap

            cfg = self.config
            self._built[name] = {
                "rrt_map": lambda: ObstacleMap.from_scenario(TRAINING, cfg.rrt.inflate, cfg.rrt.bounds_margin),
                "pf_map": lambda: ObstacleMap.from_scenario(TRAINING, cfg.potential_field.inflate,
                                                            cfg.potential_field.bounds_margin),
                "follower": lambda: WaypointFollower(TRAINING, cfg.follower),
                "learned": lambda: learned_trajectories.LearnedWorker(),
            }[name]()
        return self._built[name]

    def close(self) -> None:
        for name in ("follower", "learned"):
            if name in self._built:
                self._built[name].close()


def trajectory_unit(worker: TrajectoryWorker, unit: Unit) -> dict:
    """Plan or run one unit; its record (a function of the unit alone)."""
    from paper_repro.planning import potential_field, rrt_star

    config, start, goal = worker.config, np.asarray(TRAINING.start_position, dtype=np.float64), goal_point(unit.goal)
    if unit.kind == "plan" and unit.method == "rrt_star":
        result = rrt_star.plan(worker.get("rrt_map"), start, goal, config.rrt, unit.seed)
        return {**result.as_record(), "success": True, "reason": "exact solution", "method": unit.method,
                "goal": unit.goal, "path_index": unit.path_index}
    if unit.kind == "plan":
        result = potential_field.plan(worker.get("pf_map"), start, goal, config.potential_field, seed=unit.seed)
        return {**result.as_record(), "iterations": result.steps, "method": unit.method, "goal": unit.goal,
                "path_index": unit.path_index}
    if unit.kind == "learned":
        from paper_repro.experiments import learned_trajectories

        learned = worker.get("learned")
        item = learned_trajectories.learned_run(learned.env, learned.policy, goal.tolist(), unit.seed, unit.execution)
    else:
        recorder = _RunRecorder(unit.recording, TRAINING) if unit.recording else None
        item = worker.get("follower").run(np.asarray(unit.waypoints), unit.seed,
                                          on_step=recorder.on_step if recorder else None)
        if recorder:
            recorder.close()
    return {**_run_record(item), "method": unit.method, "goal": unit.goal, "path_index": unit.path_index,
            "execution": unit.execution}


def measure(config: TrajectoryTableConfig | None = None, learned: LearnedSource | None = None,
            record: bool = False, checkpoint: bool = True, progress: bool = True,
            workers: int | None = 1) -> dict[str, Any]:
    """Plan and execute the whole protocol; return the records (nothing is written but the checkpoint).

    ``learned``: the learned-policy source (else ``LEARNED_SOURCE``, else pending rows); the
    kit's own source runs in the workers, one run per unit; another is called here, per goal.
    ``record``: also save a rerun recording of the first RRT* execution of each goal.
    ``workers``: processes for the plans and runs (1: serial, here); every unit has its own seed.
    """
    from paper_repro.experiments import learned_trajectories, parallel
    from paper_repro.planning.map2d import ObstacleMap

    workers = parallel.check_workers(workers)
    config = config or default_config()
    for name in config.goals:
        goal_point(name)  # clear error for unknown goals
    learned = learned or resolve_learned_source()
    store = _Checkpoint(config) if checkpoint else None
    plans: dict[str, dict] = dict(store.plans) if store else {}
    runs: dict[str, dict] = dict(store.runs) if store else {}
    if plans or runs:
        print(f"table-trajectory: resuming {len(plans)} plans and {len(runs)} runs from {store.path}")

    scene = TRAINING
    rrt_map = ObstacleMap.from_scenario(scene, config.rrt.inflate, config.rrt.bounds_margin)
    start = np.asarray(scene.start_position, dtype=np.float64)
    optimum = {name: rrt_map.shortest_path(start, goal_point(name))[1] for name in config.goals}
    methods = [(m, p) for m in ("rrt_star", "potential_field") for p in range(config.paths_per_goal)]

    def save():
        if store:
            store.plans, store.runs = plans, runs
            store.save()

    def work(units: list[Unit], into: dict[str, dict], desc: str) -> None:
        def keep(index: int, result: dict) -> None:
            into[units[index].key] = result
            save()

        parallel.run_episodes(trajectory_unit, units, TrajectoryWorker, (config,), workers=workers, desc=desc,
                              name=lambda u: f"{u.kind} {u.key} (seed {u.seed})", progress=progress, on_result=keep)

    work([Unit(f"{m}/{name}/{p}", "plan", m, name, g, p, plan_seed(config, g, p))
          for g, name in enumerate(config.goals) for m, p in methods if f"{m}/{name}/{p}" not in plans],
         plans, "table-trajectory plans")

    units = []
    for g, name in enumerate(config.goals):
        for method, p in methods:
            plan = plans[f"{method}/{name}/{p}"]
            for e in range(config.executions_per_path):
                key, seed = f"{method}/{name}/{p}/{e}", run_seed(config, method, g, p, e)
                if key in runs:
                    continue
                if not plan["success"]:
                    runs[key] = _no_path_run(method, name, p, e, seed, plan["reason"])
                    continue
                recording = f"trajectory_{method}_{name}" if record and method == "rrt_star" and p == e == 0 else None
                units.append(Unit(key, "follow", method, name, g, p, seed, e,
                                  tuple(map(tuple, np.asarray(plan["waypoints"]).tolist())), recording))
        if learned is learned_trajectories.learned_runs:  # run e of goal g: seed run_seed(g, 0, 0) + e, as before
            units += [Unit(f"learned/{name}/0/{e}", "learned", "learned", name, g, 0,
                           run_seed(config, "learned", g, 0, 0) + e, e)
                      for e in range(config.learned_runs_per_goal) if f"learned/{name}/0/{e}" not in runs]
    save()
    work(units, runs, "table-trajectory runs")

    if learned is not None and learned is not learned_trajectories.learned_runs:
        for g, name in enumerate(config.goals):
            if any(f"learned/{name}/0/{e}" not in runs for e in range(config.learned_runs_per_goal)):
                produced = list(learned(name, goal_point(name), config.learned_runs_per_goal,
                                        run_seed(config, "learned", g, 0, 0)))
                if len(produced) != config.learned_runs_per_goal:
                    raise ValueError(f"the learned source returned {len(produced)} runs for {name!r}; "
                                     f"expected learned_runs_per_goal = {config.learned_runs_per_goal}")
                for e, item in enumerate(produced):
                    runs[f"learned/{name}/0/{e}"] = {**_run_record(item), "method": "learned", "goal": name,
                                                      "path_index": 0, "execution": e}
                save()

    records = {
        "scale": config_lib.scale(),
        "when": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "machine": f"{platform.platform()} ({platform.processor() or platform.machine()})",
        "config": config_lib.describe(config),
        "fingerprint": fingerprint(config),
        "goals": {name: goal_point(name).tolist() for name in config.goals},
        "start": start.tolist(),
        "shortest_inflated_path": optimum,
        "learned_source": _source_name(learned),
        "plans": [plans[k] for k in sorted(plans)],
        "runs": [runs[k] for k in sorted(runs, key=_run_order)],
    }
    if store:
        store.remove()
    return records


def _run_order(key: str) -> tuple:
    method, goal, path_index, execution = key.split("/")
    return METHODS.index(method), goal, int(path_index), int(execution)


def _run_record(item: Any) -> dict:
    """A follower :class:`Execution` or a learned source's run as a plain record."""
    from paper_repro.planning.map2d import polyline_length

    if hasattr(item, "as_record"):
        record = item.as_record()
    elif isinstance(item, Mapping):
        record = dict(item)
    else:
        raise TypeError(f"a run must be an Execution or a dict with positions/success/collided; got {type(item)}")
    missing = [k for k in ("positions", "success", "collided") if k not in record]
    if missing:
        raise ValueError(f"a run record lacks {missing}; it needs 10 Hz positions (T, 3), success and collided")
    positions = np.asarray(record["positions"], dtype=np.float64)
    if positions.ndim != 2 or positions.shape[1] < 2:
        raise ValueError(f"run positions must be (T, 2 or 3) at 10 Hz; got shape {positions.shape}")
    record["length"] = polyline_length(positions[:, :2])
    record["positions"] = positions.round(2).tolist()  # cm: keeps the shipped JSON small
    record["success"], record["collided"] = bool(record["success"]), bool(record["collided"])
    return record


def _no_path_run(method: str, goal: str, path_index: int, execution: int, seed: int, reason: str) -> dict:
    return {"method": method, "goal": goal, "path_index": path_index, "execution": execution, "seed": seed,
            "success": False, "collided": False, "collision_with": None, "reason": f"no path: {reason}",
            "length": None, "positions": []}


def resolve_learned_source() -> LearnedSource | None:
    if not LEARNED_SOURCE:
        return None
    module = targets.module_of(LEARNED_SOURCE)
    if hasattr(module, "available") and not module.available():
        return None
    return targets.resolve(LEARNED_SOURCE)


def _source_name(source: LearnedSource | None) -> str | None:
    if source is None:
        return None
    return f"{getattr(source, '__module__', '?')}:{getattr(source, '__qualname__', repr(source))}"


class _RunRecorder:
    """A rerun recording of one follower run (``build/recordings/<name>.rrd``)."""

    def __init__(self, name: str, scene):
        from paper_repro.report.recording import EpisodeRecording

        self._recording = EpisodeRecording(name, scene)
        self.path = self._recording.path

    def on_step(self, step: int, pose: np.ndarray, target_xy: np.ndarray) -> None:
        from paper_repro.scenario import TRAVEL_ALTITUDE

        self._recording.log_step((step + 1) * 0.1, pose, goal=np.array([*target_xy, TRAVEL_ALTITUDE]))

    def close(self) -> None:
        print(f"  wrote {self._recording.close()}")


# ---------------------------------------------------------------------------------- summary


def table_rows(records: Mapping[str, Any]) -> list[list[Any]]:
    """One row per (goal, method): the paper's avg/std/min/max beside ours."""
    stats = summarize(records)
    rows = []
    for goal in records["goals"]:
        for method in METHODS:
            paper_label, paper = PAPER[method][goal]
            s = stats[(method, goal)]
            if s["runs"] == 0 and method == "learned":
                ours = [PENDING, None, None, None, None, None]
            elif s["avg"] is None:
                reason = "no plan reached the goal" if s["plan_failures"] else "no run reached the goal"
                ours = [reason, None, None, None, f"0/{s['runs']}", s["collisions"]]
            else:
                ours = [*(_mm(s[k]) for k in ("avg", "std", "min", "max")), f"{s['reached']}/{s['runs']}",
                        s["collisions"]]
            rows.append([GOAL_LABELS.get(goal, goal), METHOD_LABELS[method], paper_label, *paper, *ours,
                         _mm(s["planned"]), _mm(records["shortest_inflated_path"].get(goal))])
    return rows


def _mm(value: float | None) -> float | None:
    return None if value is None else round(float(value), 3)


def plan_failures(records: Mapping[str, Any]) -> list[str]:
    """One line per plan that failed (method, goal, seed and the planner's reason)."""
    return [f"{METHOD_LABELS[p['method']]}, {p['goal']}, plan {p['path_index'] + 1} (seed {p['seed']}): {p['reason']}"
            for p in records["plans"] if not p["success"]]


def notes(records: Mapping[str, Any]) -> list[str]:
    from paper_repro.experiments import learned_trajectories

    cfg = records["config"]
    follower, rrt = cfg["follower"], cfg["rrt"]
    # Planning times stay in the raw records and `make bench rrt-star-5000`: wall-clock in a
    # table would make two identical runs of `make reproduce` give different tables.
    rrt_plans = [p for p in records["plans"] if p["method"] == "rrt_star"]
    return [
        f"Scale: {records['scale']}. Per goal: {cfg['paths_per_goal']} RRT* paths and {cfg['paths_per_goal']} "
        f"potential-field paths (seeds differ), each executed {cfg['executions_per_path']} times; the learned policy "
        f"{cfg['learned_runs_per_goal']} runs. A plan that failed counts its executions as not reached.",
        f"RRT*: OMPL {rrt['iterations']} iterations, obstacles inflated by {rrt['inflate']:g} m, exact segment "
        f"collision checks, path {'simplified' if rrt['simplify'] else 'not simplified'}."
        if rrt_plans else "RRT*: no plans.",
        f"Follower: PD controller on the simulated vehicle at 10 Hz, waypoints every "
        f"{follower['waypoint_spacing']:g} m, acceptance radius {follower['acceptance_radius']:g} m, done within "
        f"{follower['goal_tolerance']:g} m of the goal; runs differ by a seeded start offset "
        f"({follower['start_position_sigma']:g} m) and actuation noise ({follower['command_noise']:g}).",
        f"Learned runs: from the same seeded start offset, the HL + LL policy to within "
        f"{learned_trajectories.HL_SUCCESS_RADIUS:g} m (its success radius), then one subgoal to the goal; a run "
        f"ends as the follower's do, at the first 10 Hz pose within {follower['goal_tolerance']:g} m of the goal.",
        "Lengths: 2D, summed over the 10 Hz true positions from the start to the goal; avg/std (population)/min/max "
        "over the runs that reached the goal. Planned = mean planned path length; shortest inflated path = "
        "visibility-graph optimum on the 1 m inflated map.",
        "Paper row: the paper's own label; it calls its two PF rows behind the cone 'placeholder'.",
        *(f"Failed plan: {line}." for line in plan_failures(records)),
    ]


# ---------------------------------------------------------------------------------- outputs


def write(records: Mapping[str, Any], folder: Path | None = None, results_path: Path | None = None,
          figure: bool = True) -> dict[str, Path]:
    """Write the table (md/csv/tex), the raw records (JSON) and the top-down figure."""
    from paper_repro.report import tables

    written = dict(tables.write_table(STEM, HEADER, table_rows(records),
                                      caption="Trajectory length (m): RRT* + PD, ours, PF + PD; paper beside ours",
                                      notes=notes(records), digits=6, folder=folder))
    written["results"] = results.write(RESULTS_NAME, records, path=results_path, separators=(",", ":"))
    if figure:
        from paper_repro.experiments import figure_learned_paths, figure_rrt_star

        figures = Path(folder) if folder else paths.figures_dir()
        written["figure"] = figure_rrt_star.save(records, figures / FIGURE_NAME)
        for k, png in enumerate(figure_learned_paths.save_all(records, figures)):
            written[f"learned_paths_{k}"] = png
    return written


def read_records(path: Path | None = None) -> dict[str, Any] | None:
    """The shipped records (``data/results/trajectory_runs.json``; the root's first), if any."""
    if path is None:
        return results.read(RESULTS_NAME)
    return results.read_at(RESULTS_NAME, path, fix="rerun make table-trajectory")


def run(learned: LearnedSource | None = None, record: bool = False, workers: int | None = None) -> dict[str, Any]:
    """``table-trajectory``: measure the protocol at the current scale (``workers`` processes, default
    one per core) and write every output."""
    records = measure(default_config(), learned=learned, record=record, workers=workers)
    written = write(records)
    stats = summarize(records)
    print(f"table-trajectory ({records['scale']} scale):")
    for (method, goal), s in stats.items():
        if s["runs"]:
            avg = "-" if s["avg"] is None else f"{s['avg']:.2f} m (std {s['std']:.2f})"
            print(f"  {METHOD_LABELS[method]:<22} {goal:<16} {avg:<22} reached {s['reached']}/{s['runs']}, "
                  f"collisions {s['collisions']}")
    for path in written.values():
        print(f"  wrote {path}")
    return records
