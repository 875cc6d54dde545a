"""One trial of the seed sweep: train one seed (resuming its run folder), then evaluate it.

A trial is a plain function of its kind and seed, run in a Ray worker (``sweep.py``) or in this
process; it returns its result (a dict for ``data/results/sweep/<kind>_seed<k>.json``), which the
sweep's driver validates and writes, so results land where the driver runs, cluster or not.

* ``ll``: ``agents.low_level.train.train`` with the scale's config and this seed, in
  ``data/runs/sweep/ll_seed<k>/``; then the paper's 20-goal test (``table_ll.evaluate_checkpoint``)
  on the run's best policy.
* ``hl``: the scripted expert's demos recorded with this seed into the run folder (the recorder
  resumes), HL RLPD (``agents.high_level.train``) with this seed, in ``data/runs/sweep/hl_seed<k>/``;
  then the success protocol in the three conditions of the paper's tables (training conditions,
  sensor noise, fog 0.1 without sonar noise: ``success_tables.evaluate_protocol``) and the learned
  rows of the trajectory table (``learned_trajectories``), on the run's best policy.

Both trainers resume from their run folder, so a killed trial continues from its last checkpoint.
"""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path
from typing import Any, Callable

from paper_repro import paths
from paper_repro.config import FOG_PROTOCOL, NOISE_PROTOCOL, TESTS_PROTOCOL, SuccessTableProtocol

KINDS = ("ll", "hl")


def trial_name(kind: str, seed: int) -> str:
    return f"{kind}_seed{seed}"


def run_name(kind: str, seed: int) -> str:
    """The trial's run folder below ``data/runs``."""
    return f"sweep/{trial_name(kind, seed)}"


def run(kind: str, seed: int, kill_at_step: int | None = None) -> dict[str, Any]:
    """Train and evaluate one trial. ``kill_at_step``: the LL trainer kills its own process with
    SIGKILL at that env step (tests: a worker that dies mid-run, as an OOM kill or a lost node would)."""
    if kind == "ll":
        body = ll_trial(seed, kill_at_step)
    elif kind == "hl":
        body = hl_trial(seed)
    else:
        raise ValueError(f"unknown trial kind {kind!r}; known: {', '.join(KINDS)}")
    return {"trial": trial_name(kind, seed), "kind": kind, "seed": seed, **body}


# ---------------------------------------------------------------------- LL


def _ll_checkpoint_step(run_dir: Path) -> int | None:
    state = run_dir / "checkpoints" / "state.json"
    return int(json.loads(state.read_text())["num_timesteps"]) if state.is_file() else None


def _killer(step: int) -> Callable[[Any], bool]:
    def callback(model) -> bool:
        if model.num_timesteps >= step:
            os.kill(os.getpid(), signal.SIGKILL)
        return True

    return callback


def ll_trial(seed: int, kill_at_step: int | None = None) -> dict[str, Any]:
    from paper_repro.agents.low_level import evaluation, train as ll_train
    from paper_repro.experiments import table_ll

    config = ll_train.default_config(seed=seed)
    name = run_name("ll", seed)
    folder = paths.run_dir(name)
    resumed_from = _ll_checkpoint_step(folder)
    # Anything in the folder is a started run: resume (one killed before its first checkpoint restarts).
    resume = any((folder / f).exists() for f in ("checkpoints", "config.json", "progress.csv"))
    result = ll_train.train(config, run_name=name, resume=resume, out=None,
                            callback=None if kill_at_step is None else _killer(kill_at_step))
    if result.interrupted:
        raise RuntimeError(f"LL trial seed {seed} was interrupted at {result.num_timesteps} steps; rerun the sweep "
                           "to resume it")
    records = table_ll.evaluate_checkpoint(folder / "best", keep_path=False, workers=1)
    summary = evaluation.summarize(records)
    rows = ll_train.read_progress(folder / "progress.csv")
    return {
        "training": {"run": paths.portable(folder), "env_steps": result.num_timesteps,
                     "budget": config.total_steps, "resumed_from_step": resumed_from,
                     "best_env_steps": result.best.get("env_steps"), "stopped_early": result.stopped_early,
                     "training_eval_goals": config.eval_episodes,
                     "first_perfect_step": table_ll.first_perfect_step(rows, config.eval_episodes),
                     "wall_clock_s": rows[-1].get("wall_clock_s") if rows else None},
        "ll": {"protocol": "table_ll.evaluate_checkpoint (20 goals, 20 cm, 11 deg)",
               "successes": int(summary["successes"]), "episodes": int(summary["episodes"]),
               "successes_any_step": int(summary["successes_any_step"]),
               "mean_final_position_error_m": float(summary["mean_final_position_error_m"]),
               "mean_final_yaw_error_deg": float(summary["mean_final_yaw_error_deg"])},
    }


# ---------------------------------------------------------------------- HL

CONDITION_PROTOCOLS = {"tests": TESTS_PROTOCOL, "noise": NOISE_PROTOCOL, "fog": FOG_PROTOCOL}
CONDITIONS = tuple(CONDITION_PROTOCOLS)  # the paper's three success tables


def condition_protocol(condition: str) -> SuccessTableProtocol:
    """The protocol of one success table (``config.protocols``), as ``table_tests`` /
    ``table_noise`` / ``table_fog`` run it."""
    try:
        return CONDITION_PROTOCOLS[condition]
    except KeyError:
        raise ValueError(f"unknown condition {condition!r}; known: {', '.join(CONDITIONS)}") from None


TRIAL_LL = "learned"  # the LL an HL trial flies with (the shipped SAC+HER actor, as control deploys it)
# What the HL results written before trials recorded their LL flew with: they all predate the LL's
# mirror symmetrisation (control.learned), so the actor as trained. A refresh must fly the same LL,
# or its trajectory runs would not be the trial's (checked: with it, the committed lengths come back
# exactly under the old end rule).
LL_BEFORE_RECORDED = "learned_as_trained"


def trajectory_end() -> str:
    """Where the learned runs end (``learned_trajectories.END_RULE``), kept beside them in a result, so a
    report can tell runs measured by another rule (``sweep --refresh-trajectory`` measures them again)."""
    from paper_repro.experiments import learned_trajectories

    return learned_trajectories.END_RULE


def trajectory_runs(policy: Any, controller: str = TRIAL_LL) -> dict[str, list[dict[str, Any]]]:
    """The trajectory table's learned runs (its seeds, its count at this scale) with the LL ``controller``:
    goal -> runs with length (2D, m; None when the goal was not reached), success and collision."""
    from paper_repro.experiments import learned_trajectories, table_trajectory
    from paper_repro.planning.map2d import polyline_length
    from paper_repro.scenario import TRAJECTORY_GOALS

    config = table_trajectory.default_config()
    out = {}
    for g, goal in enumerate(TRAJECTORY_GOALS):
        runs = learned_trajectories.learned_runs(goal, table_trajectory.goal_point(goal).tolist(),
                                                 config.learned_runs_per_goal,
                                                 table_trajectory.run_seed(config, "learned", g, 0, 0), policy=policy,
                                                 controller=controller)
        out[goal] = [{"success": r["success"], "collided": r["collided"], "seed": r["seed"],
                      "length": float(polyline_length(r["positions"][:, :2])) if r["success"] else None}
                     for r in runs]
    return out


def hl_trial(seed: int) -> dict[str, Any]:
    from paper_repro.agents.high_level import policy as policy_lib, train as hl_train
    from paper_repro.agents.high_level.checkpoint import CHECKPOINT_DIR
    from paper_repro.config import DemoConfig, HLTrainConfig
    from paper_repro.demos import recorder
    from paper_repro.experiments import success_tables

    name = run_name("hl", seed)
    folder = paths.run_dir(name)
    demos = folder / "demos"
    demo_summary = recorder.record_demos(DemoConfig.for_scale(seed=seed), demos, progress=False)
    config = HLTrainConfig.for_scale(seed=seed, run_name=name)
    summary = hl_train.train(config, demo_path=demos, ship=False, progress=False)
    policy_dir = folder / CHECKPOINT_DIR
    hl: dict[str, Any] = {"policy": paths.portable(policy_dir), "conditions": {}}
    for condition in CONDITIONS:
        protocol = condition_protocol(condition)
        records = success_tables.evaluate_protocol(protocol, workers=1, policy=policy_dir)
        hl["conditions"][condition] = {"fog_density": protocol.fog_density, "noise": protocol.recorded_noise,
                                       "counts": {a: list(c) for a, c in success_tables.counts(records).items()}}
    hl["trajectory"] = trajectory_runs(policy_lib.load_policy(policy_dir))
    hl["trajectory_end"], hl["ll_controller"] = trajectory_end(), TRIAL_LL
    return {
        "training": {"run": paths.portable(folder), "env_steps": summary.get("env_steps"),
                     "budget": config.total_env_steps, "wall_clock_s": summary.get("wall_clock_s"),
                     "best_eval_success_rate": summary.get("best_eval_success_rate"),
                     "stop_reason": summary.get("stop_reason"), "demos": demo_summary.get("demos"),
                     "demo_seed": seed, "trunk": summary.get("trunk")},
        "hl": hl,
    }


def refresh_trajectory(result: dict[str, Any], policy_dir: Path) -> dict[str, Any]:
    """A finished HL trial's result with its trajectory runs measured again (by today's end rule) on
    ``policy_dir``, the policy it evaluated, with the LL it flew; its training and success conditions are kept."""
    from paper_repro.agents.high_level import policy as policy_lib

    controller = result["hl"].get("ll_controller", LL_BEFORE_RECORDED)
    hl = {**result["hl"], "trajectory": trajectory_runs(policy_lib.load_policy(policy_dir), controller),
          "trajectory_end": trajectory_end(), "ll_controller": controller}
    return {**result, "hl": hl}
