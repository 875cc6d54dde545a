"""``demos`` and ``expert-success``: record the expert demonstration dataset, measure the expert.

``demos`` (``make demos``) records ``DemoConfig.for_scale()`` demonstrations (paper: 80,
smoke: 4) into ``dataset.default_demo_path()`` (resuming an interrupted recording), draws
``demo_trajectories.png`` and ``demo_tool_view.png``, and writes the recording's summary
(time, size on disk, counts) to ``data/results/demos_summary.json``.

``expert-success`` flies the expert to ``episodes_per_area`` goals in each training goal area
(paper: 30, smoke: 2) with the LL controller the demos use, and writes
``table_expert_success.{md,csv,tex}`` and ``data/results/expert_success.json``. It also flies
the expert to the trajectory table's four exact goals (``expert_paths``: 3 runs each, ended like
the learned runs, within 0.2 m) and compares the flown length with the shortest path at the
clearance the expert keeps: ``table_expert_paths.{md,csv,tex}``, ``data/results/expert_paths.json``.

At smoke scale the data files get a ``_smoke`` suffix so a quick run never overwrites the
paper-scale dataset or results.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from paper_repro import config as config_lib
from paper_repro import paths
from paper_repro.config import DemoConfig, ExpertEvalConfig, ExpertPathsConfig, HighLevelEnvConfig
from paper_repro.demos import dataset as ds
from paper_repro.demos import figures, recorder
from paper_repro.demos.expert import ScriptedExpert
from paper_repro.experiments import parallel, results
from paper_repro.scenario import get_scenario

TABLE_STEM = "table_expert_success"
PATHS_STEM = "table_expert_paths"
EXPERT_PATHS_NAME = results.EXPERT_PATHS


def summary_path():
    return paths.results_dir() / results.DEMOS_SUMMARY


def demo_paths_path():
    """The demos' path records (``figures.path_records``): ``make figures`` draws from them
    when the dataset itself (not committed) is not on disk."""
    return paths.results_dir() / results.DEMO_PATHS


def expert_results_path():
    return paths.results_dir() / results.EXPERT_SUCCESS


def record(n: int | None = None, seed: int | None = None, out: str | None = None, controller: str | None = None,
           overwrite: bool = False, figures_too: bool = True, progress: bool = True) -> dict[str, Any]:
    """Record the demo dataset (resumable), then its figures and summary. Returns the summary."""
    overrides: dict[str, Any] = {}
    if n is not None:
        overrides["n_episodes"] = n
    if seed is not None:
        overrides["seed"] = seed
    if controller is not None:
        overrides["controller"] = controller
    config = DemoConfig.for_scale(**overrides)
    folder = paths_from(out)
    try:
        summary = recorder.record_demos(config, folder, overwrite=overwrite, progress=progress)
    except ds.DatasetError as error:  # e.g. the folder holds demos recorded with another LL controller
        raise SystemExit(f"demos: {error}") from None
    episodes = ds.load_dataset(folder)
    summary["statistics"] = ds.statistics(episodes)
    summary["scale"] = config_lib.scale()
    if summary["demos_missing"]:
        print(f"demos: the expert failed every attempt for demos {summary['demos_missing']}; they are left out")
    results.write(results.DEMO_PATHS, figures.path_records(episodes), separators=(",", ":"))
    if figures_too:
        summary["figures"] = {
            "trajectories": paths.portable(figures.trajectories_figure(episodes)),
            "tool_view": paths.portable(figures.tool_view_figure(controller=config.controller)),
        }
    summary["path"] = paths.portable(folder)
    path = results.write(results.DEMOS_SUMMARY, summary, indent=2)
    stats = summary["statistics"]
    print(f"demos: {stats['episodes']} demonstrations, {stats['transitions']} transitions, lengths "
          f"{stats['length_min']}-{stats['length_max']} (mean {stats['length_mean']:.1f}) HL steps, LL controller "
          f"{summary['ll_controller']}; {summary['bytes'] / 1e6:.1f} MB in {folder}; recording took "
          f"{summary['seconds_total']:.0f} s in all ({summary['seconds']:.0f} s now)")
    print(f"  wrote {path} and {demo_paths_path()}")
    return summary


def paths_from(out: str | None):
    from pathlib import Path

    return Path(out) if out else ds.default_demo_path()


@dataclasses.dataclass(frozen=True)
class ExpertEpisode:
    """One expert episode: the goal area, the episode's number there, its goal and its reset seed."""

    goal_area: str
    episode: int
    goal: tuple[float, ...]
    seed: int


class ExpertWorker:
    """One worker's HL env in the evaluation's conditions and the scripted expert (built once, reused)."""

    def __init__(self, config: ExpertEvalConfig):
        self.env = recorder.make_env(config.controller, config.fog_density, config.noise)
        self.expert = ScriptedExpert(self.env.scenario, config.expert)

    def close(self) -> None:
        self.env.close()


def expert_episode(worker: ExpertWorker, spec: ExpertEpisode) -> dict[str, Any]:
    _, outcome = recorder.run_episode(worker.env, worker.expert, np.asarray(spec.goal), spec.seed, record=False)
    return {"goal_area": spec.goal_area, "episode": spec.episode, "goal": list(spec.goal), "env_seed": spec.seed,
            **outcome}


def evaluate_expert(config: ExpertEvalConfig | None = None, progress: bool = True,
                    workers: int | None = 1) -> dict[str, Any]:
    """Fly the expert to ``episodes_per_area`` goals in each area (``workers`` processes); per-episode
    records and per-area counts. Episode ``i`` of area ``a`` draws its goal and reset seed from
    ``SeedSequence([seed, a, i])``."""
    from paper_repro import control

    config = config or ExpertEvalConfig.for_scale()
    workers = parallel.check_workers(workers)
    controller_object = control.resolve_controller(config.controller)
    controller = recorder.controller_name(controller_object)
    scenario = get_scenario(HighLevelEnvConfig().scenario)  # the env recorder.make_env builds
    specs = []
    for a, name in enumerate(config.goal_areas):
        area = scenario.goal_area(name)
        for i in range(config.episodes_per_area):
            rng = np.random.default_rng(np.random.SeedSequence([config.seed, a, i]))
            goal, env_seed = area.sample(rng), int(rng.integers(0, 2**31 - 1))
            specs.append(ExpertEpisode(name, i, tuple(float(v) for v in goal), env_seed))
    started = time.perf_counter()
    records = parallel.run_episodes(expert_episode, specs, ExpertWorker, (config,), workers=workers,
                                    desc="expert success", progress=progress,
                                    name=lambda s: f"{s.goal_area} #{s.episode} (seed {s.seed})")
    per_area = {}
    for name in config.goal_areas:
        rows = [r for r in records if r["goal_area"] == name]
        per_area[name] = {
            "episodes": len(rows),
            "successes": sum(r["success"] for r in rows),
            "collisions": sum(r["collision"] for r in rows),
            "time_limits": sum(r["reason"] == "time_limit" for r in rows),
            "mean_steps": float(np.mean([r["steps"] for r in rows])),
            "mean_path_length_m": float(np.mean([r["path_length"] for r in rows])),
        }
    successes = sum(v["successes"] for v in per_area.values())
    return {"config": config_lib.describe(config), "ll_controller": controller,
            "ll_controller_details": recorder.controller_details(controller_object),
            "successes": successes, "episodes": len(records), "success_rate": successes / max(len(records), 1),
            "per_area": per_area, "seconds": time.perf_counter() - started, "records": records}


def expert_success(episodes: int | None = None, controller: str | None = None,
                   workers: int | None = None) -> dict[str, Any]:
    """``expert-success`` command: measure (``workers`` processes, default one per core), then write the
    table and the JSON records."""
    from paper_repro.report import tables

    overrides: dict[str, Any] = {}
    if episodes is not None:
        overrides["episodes_per_area"] = episodes
    if controller is not None:
        overrides["controller"] = controller
    result = evaluate_expert(ExpertEvalConfig.for_scale(**overrides), workers=workers)
    header = ["Goal area", "Successes", "Success rate", "Collisions", "Time limits", "Mean HL steps",
              "Mean path length (m)"]
    rows = [[name, f"{v['successes']}/{v['episodes']}", v["successes"] / v["episodes"], v["collisions"],
             v["time_limits"], v["mean_steps"], v["mean_path_length_m"]] for name, v in result["per_area"].items()]
    rows.append(["all", f"{result['successes']}/{result['episodes']}", result["success_rate"],
                 sum(v["collisions"] for v in result["per_area"].values()),
                 sum(v["time_limits"] for v in result["per_area"].values()), None, None])
    cfg = result["config"]
    notes = [f"Scripted expert (privileged map and pose) on the training goal areas, fog {cfg['fog_density']}, "
             f"noise '{cfg['noise']}', LL controller: {result['ll_controller']}. Goals uniform in each area "
             f"(seed {cfg['seed']}); success = within 1.9 m of the goal (the HL env's success), before 100 HL "
             "steps, without collision. Target: >= 95 %."]
    written = tables.write_table(TABLE_STEM, header, rows,
                                 caption="Scripted expert's success rate on the training goal areas", notes=notes)
    path = results.write(results.EXPERT_SUCCESS, result, indent=2)
    print(f"expert-success: {result['successes']}/{result['episodes']} ({100 * result['success_rate']:.1f} %) with "
          f"the {result['ll_controller']} LL controller; " + ", ".join(
              f"{k} {v['successes']}/{v['episodes']}" for k, v in result["per_area"].items()))
    lengths = expert_paths(ExpertEvalConfig.for_scale(**overrides), workers=workers)
    over = {k: g["mean_over_shortest"] for k, g in lengths["goals"].items()}
    print("expert-success: path lengths over the shortest at the expert's clearance: " + ", ".join(
        f"{k} " + ("not reached" if v is None else f"{100 * v:+.1f} %") for k, v in over.items()))
    for file in [*written.values(), path, *write_expert_paths(lengths).values()]:
        print(f"  wrote {file}")
    return result


def expert_paths(config: ExpertEvalConfig | None = None, n_runs: int | None = None,
                 workers: int | None = 1) -> dict[str, Any]:
    """The expert flown to each trajectory goal (like the learned rows of the trajectory table)
    against the shortest path from the start at the expert's clearance; run ``e`` to goal ``k``
    is seeded ``ExpertPathsConfig.seed + 100 k + e``; ``n_runs`` per goal (None: the config's)."""
    from paper_repro.demos.route import ShortestPlanner
    from paper_repro.experiments import learned_trajectories
    from paper_repro.planning.map2d import polyline_length
    from paper_repro.scenario import TRAINING, TRAJECTORY_GOALS

    config = config or ExpertEvalConfig.for_scale()
    protocol = ExpertPathsConfig()
    n_runs = protocol.runs_per_goal if n_runs is None else n_runs
    shortest = ShortestPlanner(TRAINING, clearance=config.expert.clearance)
    specs = [learned_trajectories.LearnedRun(name, tuple(goal), protocol.seed + 100 * k + e, e)
             for k, (name, goal) in enumerate(TRAJECTORY_GOALS.items()) for e in range(n_runs)]
    flown = parallel.run_episodes(learned_trajectories.learned_episode, specs, learned_trajectories.LearnedWorker,
                                  (config.controller, config.expert), workers=workers, desc="expert paths",
                                  name=lambda s: f"{s.goal} #{s.execution} (seed {s.seed})")
    goals = {}
    for name, goal in TRAJECTORY_GOALS.items():
        runs = [run for spec, run in zip(specs, flown) if spec.goal == name]
        reference = shortest.plan(TRAINING.start_position[:2], goal[:2]).length
        lengths = [polyline_length(r["positions"][:, :2]) for r in runs if r["success"]]
        kept = [float(np.min(TRAINING.clearance(r["positions"][:, :2]))) for r in runs if r["success"]]
        goals[name] = {"shortest_m": reference, "lengths_m": lengths, "reached": len(lengths), "runs": len(runs),
                       "collisions": sum(r["collided"] for r in runs),
                       "min_clearance_m": min(kept) if kept else None,
                       "mean_over_shortest": float(np.mean(lengths)) / reference - 1.0 if lengths else None}
    return {"clearance_m": config.expert.clearance, "route_planner": config.expert.route_planner,
            "controller": config.controller, "goals": goals}


def write_expert_paths(result: dict[str, Any]) -> dict[str, Any]:
    from paper_repro.report import tables

    header = ["Goal", "Shortest at the clearance (m)", "Expert flown, mean (m)", "Over shortest (%)",
              "Closest to a footprint (m)", "Reached", "Collisions"]
    rows = [[name, g["shortest_m"], float(np.mean(g["lengths_m"])) if g["lengths_m"] else None,
             None if g["mean_over_shortest"] is None else 100 * g["mean_over_shortest"], g["min_clearance_m"],
             f"{g['reached']}/{g['runs']}", g["collisions"]] for name, g in result["goals"].items()]
    notes = [f"Scripted expert, route planner '{result['route_planner']}' keeping {result['clearance_m']} m from "
             f"every footprint, LL controller '{result['controller']}'; runs start at the scenario's start (seeded "
             "5 cm offset) and end at the first 10 Hz pose within 0.2 m of the goal, as the trajectory table's "
             "learned runs (and its RRT* + PD runs).",
             "Shortest: the visibility-graph optimum on the footprints inflated by the clearance. Target: within 2 %. "
             "Negative: a run ends up to 0.2 m short of the goal, and the carrot (1.9 m ahead on the route) cuts the "
             "route's corners; the closest approach says by how much (the hull's half-diagonal is about 0.43 m)."]
    written = tables.write_table(PATHS_STEM, header, rows,
                                 caption="Scripted expert's path lengths to the trajectory goals", notes=notes)
    return {**written, "results": results.write(EXPERT_PATHS_NAME, result, indent=2)}
