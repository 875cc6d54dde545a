"""``figures``: every figure of the paper, redrawn from the simulator and the shipped results.

Nothing here re-runs an evaluation: trajectory figures read the per-episode records that the
table steps wrote to ``data/results/``; the simulator figures render the world directly. Every
results file and the LL progress.csv are validated before the first figure is drawn, so a corrupt
one stops the command with a message naming it and no figure is rewritten.

| paper figure                              | file (figures/)                                   |
|-------------------------------------------|---------------------------------------------------|
| HL/LL pipeline                            | pipeline.png                                      |
| AUV coordinate frame                      | auv_frame.png                                     |
| training scenario from above              | training_scenario.png                             |
| human demo acquisition tool               | demo_tool_view.png, demo_trajectories.png         |
| seen / unseen test trajectories           | trajectories_seen.png, trajectories_unseen.png    |
| RRT* planner and PD follower              | rrt_star_planner.png                              |
| FLS without / with noise                  | sonar_noise.png                                   |
| camera at fog 0.03 / 0.1                  | camera_fog.png                                    |
| seen-goal trajectories with noise         | trajectories_seen_noise.png (+ _fog)              |
| (LL results) learning curve, reached poses | ll_learning_curve.png, ll_reached_poses.png      |
| (ours) LL tracking re-issued subgoals     | ll_tracking.png                                   |
| (ours) learned paths and heading per goal | learned_paths_<goal>.png                          |
| (ours) generalisation: behind the cylinder | generalisation_cylinder_paths.png                |
| (ours) generalisation over RLPD seeds     | table_seeds_generalisation.md (a table)           |
| (ours) smoothness variant over RLPD seeds | table_smoothness_seeds.md (a table)               |
| (ours) shape or colour: the capsule       | table_colours.md (a table)                        |
| (ours) RLPD seeds flown as one policy     | table_seed_ensembles.md (a table)                 |
| (ours) clearance shaping in the HL reward | table_clearance.md (+ _seeds, _passes; tables)    |
| (ours) expert interventions in training   | table_interventions.md (+ _seeds, _passes, _training) |
| (ours) intervention seeds flown together  | table_intervention_ensembles.md (a table)         |
| (ours) targets against seeds per policy   | table_ensemble_sizes.md (+ _detail; tables)       |
| (ours) ensembles that commit to a member  | table_sticky_ensembles.md (a table)               |
| (ours) groups of three drawn at random    | table_ensemble_draws.md (+ _detail; tables)       |
| (ours) issue 16's targets met per seed    | generalisation_targets.png                        |
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from tqdm import tqdm

from paper_repro import paths
from paper_repro.experiments import results

INPUTS = (results.TABLE_TESTS, results.TABLE_TESTS_NOISE, results.TABLE_TESTS_FOG, results.LL_EVAL,
          results.TRAJECTORY_RUNS, results.DEMO_PATHS, results.TABLE_GENERALISATION)


def check_inputs() -> None:
    """Validate every results file and the shipped LL progress.csv that the figures read."""
    from paper_repro.control import learned

    results.read_all(INPUTS)
    progress = learned.shipped_checkpoint_dir() / "progress.csv"
    if progress.exists():
        results.ll_progress(progress)


def _trajectories(name: str, areas, title: str, out: str) -> Path | str:
    from paper_repro.experiments import success_tables

    raw = results.read(name)
    if raw is None:
        return f"skipped: no data/results/{name} (run its table step first)"
    return success_tables.trajectory_figure(raw["records"], areas, title, paths.figures_dir() / out)


def _demo_figures() -> list[Path] | str:
    from paper_repro.demos import dataset, figures as demo_figures

    out = [demo_figures.tool_view_figure()]
    folder = dataset.default_demo_path()
    recorded = results.read(results.DEMO_PATHS)  # the demos' path records, committed
    if Path(folder).exists():
        out.append(demo_figures.trajectories_figure(dataset.load_dataset(folder)))
    elif recorded is not None:
        out.append(demo_figures.trajectories_figure(recorded))
    else:
        return (f"tool view redrawn; demo_trajectories.png kept: no demos in {folder} and no "
                f"data/results/{results.DEMO_PATHS} (record them with make demos)")
    return out


def _ll_figures() -> list[Path] | str:
    from paper_repro.agents.low_level import evaluation
    from paper_repro.control import learned
    from paper_repro.experiments import table_ll
    from paper_repro.report.plots import save_png

    progress = learned.shipped_checkpoint_dir() / "progress.csv"
    raw = results.read(results.LL_EVAL)
    if not progress.exists() or raw is None:
        return f"skipped: no shipped LL progress.csv / data/results/{results.LL_EVAL} (run make table-ll)"
    rows = results.ll_progress(progress)
    curve = save_png(table_ll.learning_curve(rows), paths.figures_dir() / "ll_learning_curve.png")
    records = [evaluation.EpisodeRecord(**r) for r in raw["records"]]
    poses = save_png(table_ll.reached_poses(records), paths.figures_dir() / "ll_reached_poses.png")
    return [curve, poses]


def _rrt_star() -> Path | str:
    from paper_repro.experiments import figure_rrt_star, table_trajectory

    raw = results.read(table_trajectory.RESULTS_NAME)
    if raw is None:
        return f"skipped: no data/results/{results.TRAJECTORY_RUNS} (run make table-trajectory)"
    from paper_repro.experiments import figure_learned_paths

    return [figure_rrt_star.save(raw, paths.figures_dir() / table_trajectory.FIGURE_NAME),
            *figure_learned_paths.save_all(raw, paths.figures_dir())]


def _ll_tracking() -> Path | str:
    from paper_repro.experiments import table_ll_tracking

    raw = table_ll_tracking.read_records()
    if raw is None:
        return f"skipped: no data/results/{table_ll_tracking.RESULTS_NAME} (run make table-ll)"
    from paper_repro.report.plots import save_png

    return save_png(table_ll_tracking.figure(raw), paths.figures_dir() / table_ll_tracking.FIGURE_NAME)


def _generalisation_cylinder() -> Path | str:
    from paper_repro.experiments import table_generalisation

    raw = results.read(results.TABLE_GENERALISATION)
    if raw is None:
        return f"skipped: no data/results/{results.TABLE_GENERALISATION} (run make table-generalisation)"
    return table_generalisation.save_cylinder_paths(raw) or "skipped: no episode behind the cylinder in the records"


def _generalisation_seeds() -> list[Path] | str:
    """The generalisation table over RLPD seeds: drawn from the records, like the figures."""
    from paper_repro.experiments import generalisation_seeds, table_generalisation

    written = generalisation_seeds.from_results(table_generalisation.seeds_layout())
    return written if isinstance(written, str) else list(written.values())


def _smoothness_seeds() -> list[Path] | str:
    """The smoothness variant over its RLPD seeds: drawn from table-smoothness' records."""
    from paper_repro.experiments import table_smoothness

    return table_smoothness.seeds_table_from_results()


def _colours_table() -> dict[str, Path] | str:
    """Shape or colour: drawn from table-colours' records."""
    from paper_repro.experiments import table_colours

    return table_colours.from_results()


def _seed_ensembles_table() -> dict[str, Path] | str:
    """Seed ensembles: drawn from table-seed-ensembles' records and their members' (table-colours')."""
    from paper_repro.experiments import table_seed_ensembles

    return table_seed_ensembles.from_results()


def _clearance_table() -> dict[str, Path] | str:
    """Clearance shaping: drawn from table-clearance's records and the colour twin's (table-colours')."""
    from paper_repro.experiments import table_clearance

    return table_clearance.from_results()


def _interventions_table() -> dict[str, Path] | str:
    """Expert interventions: drawn from table-interventions' records, the colour twin's and the shaped twin's."""
    from paper_repro.experiments import table_interventions

    return table_interventions.from_results()


def _intervention_ensembles_table() -> dict[str, Path] | str:
    """Intervention seeds flown together: drawn from their records and their members' (table-interventions')."""
    from paper_repro.experiments import table_intervention_ensembles

    return table_intervention_ensembles.from_results()


def _ensemble_sizes_table() -> dict[str, Path] | str:
    """Whole-pipeline committees: drawn from their records, the seeds alone and in threes (the two tables before)."""
    from paper_repro.experiments import table_ensemble_sizes

    return table_ensemble_sizes.from_results()


def _sticky_ensembles_table() -> dict[str, Path] | str:
    """Ensembles flown by the sticky rule: drawn from their records and the medoid's (the two tables before)."""
    from paper_repro.experiments import table_sticky_ensembles

    return table_sticky_ensembles.from_results()


def _ensemble_draws_table() -> dict[str, Path] | str:
    """Groups of three drawn at random: drawn from their records, the disjoint groups' and the members' own."""
    from paper_repro.experiments import table_ensemble_draws

    return table_ensemble_draws.from_results()


def _generalisation_targets() -> Path | str:
    """Issue 16's targets met per RLPD seed of every randomised pipeline: drawn from the three seed tables' records."""
    from paper_repro.experiments import figure_targets

    return figure_targets.from_results()


def figure_functions() -> dict[str, Callable[[], object]]:
    """Name -> function drawing that figure (each returns the written path(s) or why it skipped)."""
    from paper_repro.experiments import figure_pipeline, figures_sim
    from paper_repro.experiments.success_tables import SEEN, UNSEEN

    return {
        "pipeline": figure_pipeline.figure_pipeline,
        "auv_frame": figures_sim.figure_auv_frame,
        "training_scenario": figures_sim.figure_scenario,
        "camera_fog": figures_sim.figure_camera_fog,
        "sonar_noise": figures_sim.figure_sonar_noise,
        "demo_tool": _demo_figures,
        "low_level": _ll_figures,
        "ll_tracking": _ll_tracking,
        "rrt_star": _rrt_star,
        "generalisation_cylinder": _generalisation_cylinder,
        "generalisation_seeds_table": _generalisation_seeds,
        "smoothness_seeds_table": _smoothness_seeds,
        "colours_table": _colours_table,
        "seed_ensembles_table": _seed_ensembles_table,
        "clearance_table": _clearance_table,
        "interventions_table": _interventions_table,
        "intervention_ensembles_table": _intervention_ensembles_table,
        "ensemble_sizes_table": _ensemble_sizes_table,
        "sticky_ensembles_table": _sticky_ensembles_table,
        "ensemble_draws_table": _ensemble_draws_table,
        "generalisation_targets": _generalisation_targets,
        "trajectories_seen": lambda: _trajectories(results.TABLE_TESTS, SEEN, "Seen goal areas",
                                                   "trajectories_seen.png"),
        "trajectories_unseen": lambda: _trajectories(results.TABLE_TESTS, UNSEEN, "Unseen goal areas",
                                                     "trajectories_unseen.png"),
        "trajectories_seen_noise": lambda: _trajectories(results.TABLE_TESTS_NOISE, SEEN,
                                                         "Seen goal areas, sensor noise",
                                                         "trajectories_seen_noise.png"),
        "trajectories_seen_fog": lambda: _trajectories(results.TABLE_TESTS_FOG, SEEN,
                                                       "Seen goal areas, fog 0.1 + noise", "trajectories_seen_fog.png"),
    }


def run() -> dict[str, object]:
    """Draw every figure; print what was written or why a figure was skipped."""
    check_inputs()
    outcome = {}
    for name, function in tqdm(figure_functions().items(), desc="figures", unit="figure"):
        outcome[name] = function()
    for name, result in outcome.items():
        print(f"  {name:24s} {shown(result)}")
    return outcome


def shown(result: object) -> str:
    """A figure function's result as one line: why it skipped, or the files it wrote (a path, a list of
    them, or a table's {format: path}), relative to the project root where they lie under it."""
    if isinstance(result, str):
        return result
    written = result.values() if isinstance(result, dict) else result if isinstance(result, list) else [result]
    return ", ".join(str(Path(p).relative_to(paths.root())) if Path(p).is_relative_to(paths.root()) else str(p)
                     for p in written)
