"""``table-ll``: the shipped low-level policy on the paper's 20-goal protocol, beside the paper's 20/20.

Writes, from one evaluation of ``data/checkpoints/ll_sac_her/``:
  figures/table_ll.md|csv|tex     successes (final pose; any step) and final position/heading errors
  data/results/ll_eval.json       the per-goal records behind the table
  figures/ll_learning_curve.png   success rate and final errors vs env steps (the shipped progress.csv)
  figures/ll_reached_poses.png    goals vs final poses, top-down and side views

and then the tracking table (``table_ll_tracking``): the LL under the HL's use, against PD.

The protocol (``agents/low_level/evaluation.py``): 20 goals from a fixed seed, uniform in the
4x4x4 m cube around the start with a random yaw; success = the final pose within 20 cm and
11 degrees. The same 20 goals at both scales: the evaluation takes seconds.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np

from paper_repro import paths
from paper_repro.agents.low_level import evaluation
from paper_repro.config import LowLevelTrainConfig
from paper_repro.control import learned
from paper_repro.experiments import parallel, results
from paper_repro.report import plots, tables
from paper_repro.validate import read_json

PAPER = {"successes": 20, "episodes": 20, "env_steps": 150_000}  # the paper's LL result and budget
STEM = "table_ll"


def protocol(dynamics: str | None = None) -> LowLevelTrainConfig:
    """The evaluation settings (goal seed, count, thresholds): the training config's defaults, on the
    given vehicle preset (None: the default vehicle)."""
    return LowLevelTrainConfig() if dynamics is None else LowLevelTrainConfig().for_dynamics(dynamics)


@dataclasses.dataclass(frozen=True)
class LLEpisode:
    """One protocol goal: its index, the goal [x, y, z, yaw] relative to the start, the reset seed."""

    goal_index: int
    goal: tuple[float, float, float, float]
    seed: int


class LLWorker:
    """One worker's LL controller (a checkpoint; None: the one shipped for the vehicle preset) and
    LL env from rest (built once, reused)."""

    def __init__(self, path: str | None, keep_path: bool, dynamics: str | None = None):
        from paper_repro.envs.low_level import LowLevelEnv

        self.controller = learned.load_controller(path, dynamics=dynamics)
        self.cfg = protocol(dynamics)
        self.keep_path = keep_path
        self.env = LowLevelEnv(self.cfg.env.from_rest())

    def close(self) -> None:
        self.env.close()


def ll_episode(worker: LLWorker, spec: LLEpisode) -> evaluation.EpisodeRecord:
    """One protocol episode, reset with its own seed (as ``evaluation.evaluate`` runs it)."""
    cfg = worker.cfg
    return evaluation.run_episode(worker.env, worker.controller.act, np.asarray(spec.goal), spec.goal_index,
                                  cfg.success_distance_m, cfg.success_yaw_deg, worker.keep_path, spec.seed)


def evaluate_checkpoint(path: str | Path | None = None, keep_path: bool = True, workers: int | None = 1,
                        dynamics: str | None = None) -> list[evaluation.EpisodeRecord]:
    """Run the 20-goal protocol with a checkpoint (default: the one shipped for ``dynamics``) in
    ``workers`` processes; goal ``i`` resets with seed ``i``, as ``evaluation.evaluate(seed=0)`` does."""
    cfg = protocol(dynamics)
    learned.load_controller(path, dynamics=dynamics)  # missing or corrupt: fails here, before any worker starts
    goals = evaluation.protocol_goals(cfg.eval_episodes, cfg.eval_seed, cfg.env.goal_half_extent)
    specs = [LLEpisode(i, tuple(float(v) for v in goal), i) for i, goal in enumerate(goals)]
    return parallel.run_episodes(ll_episode, specs, LLWorker, (None if path is None else str(path), keep_path, dynamics),
                                 workers=workers, desc="LL evaluation", name=lambda s: f"goal {s.goal_index}")


def first_perfect_step(rows: list[dict[str, float]], episodes: int = 20) -> int | None:
    """The first evaluation row at which every protocol goal was reached."""
    for row in rows:
        if row.get("successes", -1) >= episodes:
            return int(row["env_steps"])
    return None


def table_rows(summary: dict[str, Any], trained_steps: int | None, first_perfect: int | None) -> list[list[Any]]:
    n = summary["episodes"]
    return [
        ["Paper (HoloOcean, SB3 SAC+HER)", f"{PAPER['successes']}/{PAPER['episodes']}", None, None, None, None,
         None, PAPER["env_steps"], None],
        ["Ours (dm_control, SB3 SAC+HER)", f"{summary['successes']}/{n}", f"{summary['successes_any_step']}/{n}",
         100 * summary["mean_final_position_error_m"], 100 * summary["max_final_position_error_m"],
         summary["mean_final_yaw_error_deg"], summary["max_final_yaw_error_deg"], trained_steps, first_perfect],
    ]


HEADER = ["Source", "Reached (final pose)", "Reached (any step)", "Mean pos. error (cm)", "Max pos. error (cm)",
          "Mean heading error (deg)", "Max heading error (deg)", "Training env steps", "First 20/20 at (env steps)"]


def learning_curve(rows: list[dict[str, float]]) -> np.ndarray:
    """Success rate and final errors vs env steps, three panels stacked."""
    steps = [r["env_steps"] for r in rows]
    S = plots.Series
    success = plots.line_plot(
        [S(steps, [r["success_rate"] for r in rows], "protocol: final pose", plots.BLUE),
         S(steps, [r["success_any_step_rate"] for r in rows], "protocol: any step", plots.color(4), dashed=True),
         S(steps, [r["val_success_rate"] for r in rows], "validation goals", plots.color(2), markers=False)],
        title="Low-level SAC+HER: success on 20 goals (20 cm, 11 deg)", xlabel="env steps",
        ylabel="success rate", ylim=(0.0, 1.05), size=(720, 320))
    position = plots.line_plot(
        [S(steps, [r["mean_final_position_error_m"] for r in rows], "mean", plots.BLUE),
         S(steps, [r["max_final_position_error_m"] for r in rows], "max", plots.RED, dashed=True)],
        title="Final position error", xlabel="env steps", ylabel="metres", ylog=True,
        hlines=[(0.2, "20 cm")], size=(720, 280), legend="upper right")
    yaw = plots.line_plot(
        [S(steps, [max(r["mean_final_yaw_error_deg"], 1e-3) for r in rows], "mean", plots.BLUE),
         S(steps, [max(r["max_final_yaw_error_deg"], 1e-3) for r in rows], "max", plots.RED, dashed=True)],
        title="Final heading error", xlabel="env steps", ylabel="degrees", ylog=True,
        hlines=[(11.0, "11 deg")], size=(720, 280), legend="upper right")
    return plots.stack([success, position, yaw])


def reached_poses(records: list[evaluation.EpisodeRecord], half_extent: float = 2.0) -> np.ndarray:
    """Goals (rings of the 20 cm radius, heading ticks) vs final poses (discs, heading arrows);
    green = reached, red = missed; thin lines are the paths. Top-down (x, y) and side (x, z)."""
    lim = (-half_extent - 0.4, half_extent + 0.4)
    panels = []
    for title, axis, label in (("Top-down (x forward, y left)", 1, "y (m)"), ("Side (x forward, z up)", 2, "z (m)")):
        image = plots.canvas(470, 470)
        ax = plots.Axes(image, (0, 0, 470, 470), lim, lim, title=title, xlabel="x (m)", ylabel=label, equal=True)
        for r in records:
            if r.path:
                path = np.array(r.path)
                ax.line(path[:, 0], path[:, axis], plots.LIGHT_GREY, thickness=1)
        for r in records:
            c = plots.GREEN if r.success else plots.RED
            gx, gv, fx, fv = r.goal[0], r.goal[axis], r.final_pose[0], r.final_pose[axis]
            ax.circle(gx, gv, 0.2, plots.GREY, 1)
            if axis == 1:
                ax.arrow(gx, gv, 0.35 * math.cos(r.goal[3]), 0.35 * math.sin(r.goal[3]), plots.GREY, 1)
                ax.arrow(fx, fv, 0.3 * math.cos(r.final_pose[3]), 0.3 * math.sin(r.final_pose[3]), c, 2)
            ax.marker(fx, fv, c, size=3)
            ax.text(gx + 0.1, gv + 0.1, str(r.goal_index), plots.GREY, 0.35)
        ax.marker(0.0, 0.0, plots.BLACK, size=5, kind="s")
        panels.append(image)
    n, k = len(records), sum(r.success for r in records)
    figure = plots.stack(panels, vertical=False)
    legend = plots.legend_band([("start", plots.BLACK), ("final pose: held", plots.GREEN),
                                ("final pose: missed", plots.RED), ("goal, 20 cm ring", plots.GREY),
                                ("path", plots.LIGHT_GREY)], figure.shape[1], kinds=["s", "o", "o", "O", "line"])
    return plots.titled(plots.stack([figure, legend]), f"Low-level policy: {k}/{n} goals held at the end of 10 s")


def run(workers: int | None = None) -> dict[str, Any]:
    """Evaluate the shipped checkpoint (``workers`` processes, default one per core); write the table,
    the per-goal records and both figures; then the tracking table."""
    parallel.check_workers(workers)
    folder = learned.shipped_checkpoint_dir()
    if not learned.shipped_checkpoint_exists():
        raise SystemExit(f"table-ll: no shipped low-level policy in {folder}; {learned.HOW_TO_GET_ONE}")
    # Inputs checked before the evaluation, so a corrupt one fails at once and nothing is rewritten.
    progress, summary_file = folder / "progress.csv", folder / "summary.json"
    rows = results.ll_progress(progress) if progress.exists() else []
    shipped = read_json(summary_file, fix=learned.HOW_TO_GET_ONE) if summary_file.exists() else {}
    # Paths at mm precision, as stored in ll_eval.json: `make figures` redraws the same picture from it.
    records = [dataclasses.replace(r, path=tuple(tuple(round(v, 3) for v in pose) for pose in r.path))
               for r in evaluate_checkpoint(keep_path=True, workers=workers)]
    summary = evaluation.summarize(records)
    trained = shipped.get("best", {}).get("env_steps")
    first = first_perfect_step(rows, summary["episodes"])
    cfg = protocol()
    notes = [
        f"Protocol: {summary['episodes']} goals from seed {cfg.eval_seed}, uniform in the 4x4x4 m cube around the "
        f"start with a uniform random yaw; 10 s episodes (100 steps at 10 Hz) from rest.",
        f"Reached = final pose within {100 * cfg.success_distance_m:.0f} cm and {cfg.success_yaw_deg:g} deg of the "
        f"goal (the vehicle holds it); 'any step' = within both at some step. Errors are at the episode's end.",
        "Training env steps: the step of the shipped policy (best on separate validation goals). "
        f"First {summary['episodes']}/{summary['episodes']}: the first evaluation in the shipped progress.csv "
        "with every protocol goal reached.",
    ]
    if first is not None:
        upto = [row for row in rows if row["env_steps"] <= first]
        machine = shipped.get("machine") or {}
        where = f"{machine['cpus']} CPU cores, " if machine.get("cpus") else ""
        load = [row["load_avg_1m"] for row in upto if "load_avg_1m" in row]
        busy = f"mean 1-min load average {sum(load) / len(load):.1f}" if load else "load not recorded"
        notes.append(f"Wall clock to the first {summary['episodes']}/{summary['episodes']}: {upto[-1]['wall_clock_s'] / 60.0:.1f} min of training "
                     f"(evaluations included) on the machine that trained the shipped policy ({where}{busy}); "
                     f"training ran at {sum(r['steps_per_s'] for r in upto) / len(upto):.0f} env steps/s on average.")
    written = tables.write_table(STEM, HEADER, table_rows(summary, trained, first),
                                 caption=f"Low-level policy on {summary['episodes']} random goals "
                                         f"({100 * cfg.success_distance_m:.0f} cm, {cfg.success_yaw_deg:g} deg)", notes=notes)
    result = {"checkpoint": paths.portable(folder), "protocol": {"episodes": cfg.eval_episodes, "seed": cfg.eval_seed,
                                                      "success_distance_m": cfg.success_distance_m,
                                                      "success_yaw_deg": cfg.success_yaw_deg},
              "summary": summary, "first_perfect_step": first, "shipped": shipped,
              "records": [r.as_dict() for r in records]}
    results_path = results.write(results.LL_EVAL, result, indent=2)
    figures = {"reached_poses": plots.save_png(reached_poses(records), paths.figures_dir() / "ll_reached_poses.png")}
    if rows:
        figures["learning_curve"] = plots.save_png(learning_curve(rows), paths.figures_dir() / "ll_learning_curve.png")
    print(f"table-ll: {summary['successes']}/{summary['episodes']} goals held at the end "
          f"({summary['successes_any_step']}/{summary['episodes']} at some step); mean final error "
          f"{100 * summary['mean_final_position_error_m']:.1f} cm, {summary['mean_final_yaw_error_deg']:.2f} deg")
    for path in [*written.values(), results_path, *figures.values()]:
        print(f"  wrote {path}")
    from paper_repro.experiments import table_ll_tracking

    result["tracking"] = table_ll_tracking.run(workers=workers)  # the second table: the LL under the HL's use
    return result
