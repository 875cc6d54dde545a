"""``table-smoothness``: the paper's HL beside the one trained with CAPS' smoothness term (issue 13).

Both policies (and the variant's other RLPD seeds, where shipped) fly ``table_trajectory``'s
learned runs (its goals, seeds and count) and ``table_tests``' protocol (its goals and seeds). Per trajectory goal the table gives the runs
reached, the mean path length against our RRT* + PD's (``table_trajectory``'s records), and two
measures of weaving: the heading travel (the sum of |yaw change| over a run's 10 Hz poses) and
how often the heading subgoal dpsi changes sign from one HL step to the next. Written:

  figures/table_smoothness.md|csv|tex         per goal and policy
  figures/table_smoothness_tests.md|csv|tex   successes per goal area and policy
  figures/table_smoothness_seeds.md|csv|tex   the variant over its RLPD seeds: each goal's excess and the
                                              seen areas' success, per seed, mean, bootstrap interval, and
                                              how many seeds meet issue 13's targets (from the records)
  data/results/table_smoothness.json          every run and episode
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from paper_repro import paths
from paper_repro.config import TESTS_PROTOCOL
from paper_repro.experiments import parallel, results, smooth_hl, success_tables, table_trajectory
from paper_repro.experiments.randomised_hl import MAX_SEEDS
from paper_repro.experiments.success_tables import SEEN, UNSEEN, cell, counts
from paper_repro.report import seeds as seed_stats
from paper_repro.report import tables

STEM = "table_smoothness"
RESULTS_NAME = results.TABLE_SMOOTHNESS
TARGET_EXCESS = 0.03  # issue 13: learned paths within 3 % of RRT* + PD's
SEEN_TARGET = 59 / 60  # issue 13: the seen goal areas still >= 59/60
PAPER = "paper's RLPD (shipped)"
VARIANT = f"RLPD + smoothness {smooth_hl.SMOOTHNESS:g}"


def variant_label(seed: int) -> str:
    """The tables' name for the variant of RLPD seed ``seed`` (seed 0: the shipped variant)."""
    return VARIANT if seed == 0 else f"{VARIANT}, seed {seed}"


def policies() -> dict[str, Path]:
    """The HL policies, by the label the tables give them: the paper's, the variant's, and the variant's
    other RLPD seeds where shipped (``make train-hl-smooth ARGS="--seed K"``)."""
    from paper_repro.agents.high_level import policy as policy_lib

    return {PAPER: policy_lib.shipped_dir(), VARIANT: smooth_hl.shipped_dir(),
            **{variant_label(k): folder for k, folder in smooth_hl.other_seeds().items()}}


@dataclasses.dataclass(frozen=True)
class Run:
    """One learned run of one policy to one trajectory goal: table_trajectory's seed for it."""

    policy: str
    folder: str
    goal: str
    seed: int
    execution: int


class Worker:
    """One worker's HL env and policies (each loaded on first use), recording the HL actions."""

    def __init__(self):
        self._loaded: dict[str, Any] = {}

    def get(self, folder: str):
        if folder not in self._loaded:
            from paper_repro.agents.high_level import policy as policy_lib
            from paper_repro.experiments import learned_trajectories

            policy = _Recorded(policy_lib.load_policy(folder))
            self._loaded[folder] = (learned_trajectories.make_env(policy=policy), policy)
        return self._loaded[folder]

    def close(self) -> None:
        for env, _ in self._loaded.values():
            env.close()


class _Recorded:
    """A policy that keeps the actions it took (the heading subgoals of a run)."""

    def __init__(self, policy: Any):
        self.policy, self.actions = policy, []

    def __getattr__(self, name: str) -> Any:
        return getattr(self.policy, name)

    def act(self, obs, info=None):
        action = self.policy.act(obs, info)
        self.actions.append(float(np.asarray(action)[3]))
        return action


def run_unit(worker: Worker, unit: Run) -> dict[str, Any]:
    from paper_repro.experiments import learned_trajectories
    from paper_repro.planning.map2d import polyline_length

    env, policy = worker.get(unit.folder)
    policy.actions = []
    record = learned_trajectories.learned_run(env, policy, table_trajectory.goal_point(unit.goal).tolist(),
                                              unit.seed, unit.execution)
    yaws = np.unwrap(np.asarray(record["yaws"], dtype=np.float64))
    dpsi = np.asarray(policy.actions)
    return {"policy": unit.policy, "goal": unit.goal, "seed": unit.seed, "execution": unit.execution,
            "success": record["success"], "collided": record["collided"], "reason": record["reason"],
            "length": float(polyline_length(record["positions"][:, :2])),
            "heading_travel_deg": float(np.degrees(np.abs(np.diff(yaws)).sum())),
            "dpsi": dpsi.round(4).tolist()}


def measure(chosen: Mapping[str, Path], workers: int | None = 1) -> dict[str, Any]:
    """Every policy's trajectory runs and table_tests episodes (``workers`` processes)."""
    config = table_trajectory.default_config()
    units = [Run(label, str(folder), goal, table_trajectory.run_seed(config, "learned", g, 0, 0) + e, e)
             for label, folder in chosen.items() for g, goal in enumerate(config.goals)
             for e in range(config.learned_runs_per_goal)]
    runs = parallel.run_episodes(run_unit, units, Worker, workers=workers, desc="table-smoothness runs",
                                 name=lambda u: f"{u.policy} to {u.goal} (seed {u.seed})")
    episodes = {label: [r.as_dict() for r in success_tables.evaluate_protocol(TESTS_PROTOCOL, workers=workers,
                                                                               policy=folder)]
                for label, folder in chosen.items()}
    return {"runs": runs, "episodes": episodes}


def sign_flip_share(dpsi: Sequence[float]) -> float | None:
    """The share of consecutive HL steps whose heading subgoals have opposite signs (None: < 2 steps)."""
    signs = np.sign(np.asarray(dpsi, dtype=np.float64))
    return float(np.mean(signs[1:] * signs[:-1] < 0)) if len(signs) > 1 else None


@dataclasses.dataclass(frozen=True)
class GoalResult:
    """One policy's runs to one goal: how many reached it, their mean length and its excess."""

    reached: int
    runs: int
    length: float | None  # mean over the runs that reached the goal
    excess: float | None  # length / RRT* + PD's - 1

    @property
    def meets_target(self) -> bool | None:
        """Issue 13's target: within 3 % of RRT* + PD (3 % counts), every run reached (None: no length)."""
        if self.excess is None:
            return None
        return self.excess <= TARGET_EXCESS + 1e-9 and self.reached == self.runs


def goal_result(chosen: Sequence[Mapping[str, Any]], rrt_length: float | None) -> GoalResult:
    reached = [r for r in chosen if r["success"]]
    length = float(np.mean([r["length"] for r in reached])) if reached else None
    excess = length / rrt_length - 1 if length is not None and rrt_length else None
    return GoalResult(len(reached), len(chosen), length, excess)


def trajectory_rows(runs: Sequence[Mapping[str, Any]], rrt: Mapping[str, float | None]) -> list[list[Any]]:
    """Per goal and policy: reached, mean length, its excess over RRT* + PD, heading travel, sign flips."""
    body = []
    for goal, label in table_trajectory.GOAL_LABELS.items():
        for policy in dict.fromkeys(r["policy"] for r in runs):
            chosen = [r for r in runs if r["goal"] == goal and r["policy"] == policy]
            if not chosen:
                continue
            result = goal_result(chosen, rrt.get(goal))
            flips = [f for f in (sign_flip_share(r["dpsi"]) for r in chosen) if f is not None]
            verdict = result.meets_target
            body.append([label, policy, f"{result.reached}/{result.runs}", result.length, rrt.get(goal),
                         None if result.excess is None else 100 * result.excess,
                         float(np.mean([r["heading_travel_deg"] for r in chosen])),
                         float(np.mean(flips)) if flips else None,
                         None if verdict is None else ("yes" if verdict else "no")])
    return body


SEEDS_HEADER = ["Goal / areas", "Quantity", "Paper's RLPD (shipped)", "Target", "Seeds", "Per seed", "Mean", "IQM",
                "95 % interval", "Seeds at target"]
EVERY_TARGET = "every target"


def variant_seeds(policies_run: Sequence[str]) -> list[tuple[int, str]]:
    """[(RLPD seed, label)] of the variant's policies among ``policies_run``, in seed order."""
    present = set(policies_run)
    return [(k, variant_label(k)) for k in range(MAX_SEEDS + 1) if variant_label(k) in present]


def seeds_rows(runs: Sequence[Mapping[str, Any]], episodes: Mapping[str, Sequence[Mapping[str, Any]]],
               rrt: Mapping[str, float | None]) -> list[list[Any]]:
    """The variant over its RLPD seeds: per goal the excess over RRT* + PD (%), then the seen areas'
    success (%), each per seed with its mean and bootstrap interval and the seeds that meet issue 13's
    target; last, per seed the share of the targets met and the seeds that meet them all."""
    seeds = variant_seeds([r["policy"] for r in runs])
    met: list[list[bool]] = [[] for _ in seeds]
    body = []
    for goal, label in table_trajectory.GOAL_LABELS.items():
        results_by_seed = [goal_result([r for r in runs if r["goal"] == goal and r["policy"] == name], rrt.get(goal))
                           for _, name in seeds]
        if not any(result.runs for result in results_by_seed):
            continue
        paper = goal_result([r for r in runs if r["goal"] == goal and r["policy"] == PAPER], rrt.get(goal))
        for hits, result in zip(met, results_by_seed):
            hits.append(bool(result.meets_target))
        body.append([label, "over RRT* + PD (%)", None if paper.excess is None else 100 * paper.excess,
                     f"<= {100 * TARGET_EXCESS:g} %, all reached",
                     *seed_stats.seed_cells([None if r.excess is None else 100 * r.excess for r in results_by_seed]),
                     f"{sum(bool(r.meets_target) for r in results_by_seed)} of {len(seeds)}"])
    seen_rates = [seen_share(episodes.get(name, [])) for _, name in seeds]
    for hits, rate in zip(met, seen_rates):
        hits.append(rate is not None and rate >= SEEN_TARGET - 1e-12)
    paper_seen = seen_share(episodes.get(PAPER, []))
    body.append([f"seen ({len(SEEN)} areas)", "success (%)", None if paper_seen is None else 100 * paper_seen,
                 f">= {100 * SEEN_TARGET:.3g} %",
                 *seed_stats.seed_cells([None if r is None else 100 * r for r in seen_rates]),
                 f"{sum(hits[-1] for hits in met)} of {len(seeds)}"])
    if seeds:
        body.append([EVERY_TARGET, "targets met (%)", None, f"all {len(met[0])}",
                     *seed_stats.seed_cells([100 * sum(hits) / len(hits) for hits in met]),
                     f"{sum(all(hits) for hits in met)} of {len(seeds)}"])
    return body


def seen_share(records: Sequence[Mapping[str, Any]]) -> float | None:
    """The share of the seen areas' episodes that reached the goal (None: no such episode)."""
    counted = counts([r for r in records if r["goal_area"] in SEEN])
    episodes = sum(n for _, n in counted.values())
    return sum(k for k, _ in counted.values()) / episodes if episodes else None


def seeds_table(raw: Mapping[str, Any]) -> tuple[list[list[Any]], list[str]] | None:
    """The variant-over-seeds table's rows and notes from table-smoothness' records (None: fewer
    than two seeds of the variant in them)."""
    seeds = variant_seeds([r["policy"] for r in raw["runs"]])
    if len(seeds) < 2:
        return None
    notes = [f"{VARIANT} trained with RLPD seeds {', '.join(str(k) for k, _ in seeds)} (make train-hl-smooth "
             "ARGS=\"--seed K\"; seed 0 the shipped variant), on the same demos, trunk and budget; per seed in seed "
             "order. The paper's RLPD column: the shipped paper HL (seed 0), for reference.",
             "Over RRT* + PD: a seed's mean length over its runs that reached the goal, over our RRT* + PD mean, "
             "minus 1 (table-smoothness' runs). Seen: table_tests' protocol, the three seen areas together.",
             f"Targets (issue 13): within {100 * TARGET_EXCESS:g} % of RRT* + PD with every run reached, per goal; "
             f">= {100 * SEEN_TARGET:.3g} % on the seen areas. Every target: per seed the share of those targets it "
             "meets.",
             "IQM: interquartile mean, shown with >= 5 seeds. 95 % interval: stratified bootstrap over seeds "
             "(Agarwal et al. 2021; 2000 resamples, fixed RNG seed), of the IQM where shown, else of the mean."]
    return seeds_rows(raw["runs"], raw["episodes"], raw["rrt_star_pd_mean_m"]), notes


def write_seeds_table(raw: Mapping[str, Any]) -> dict[str, Path] | None:
    """Write the variant-over-seeds table (None: fewer than two seeds of the variant in the records)."""
    table = seeds_table(raw)
    if table is None:
        return None
    rows, notes = table
    return tables.write_table(f"{STEM}_seeds", SEEDS_HEADER, rows, notes=notes,
                              caption="The smoothness variant over RLPD seeds: issue 13's targets")


def seeds_table_from_results() -> list[Path] | str:
    """The seeds table drawn from ``data/results``' records (``make figures``), or why it was skipped."""
    raw = results.read(RESULTS_NAME)
    if raw is None:
        return f"skipped: no data/results/{RESULTS_NAME} (run make table-smoothness)"
    written = write_seeds_table(raw)
    return list(written.values()) if written else "skipped: fewer than two seeds of the variant in the records"


def tests_rows(episodes: Mapping[str, Sequence[Mapping[str, Any]]]) -> list[list[Any]]:
    """Per policy: the seen and unseen areas' successes (95 % Wilson intervals)."""
    body = []
    for policy, records in episodes.items():
        counted = counts(records)
        seen = [sum(counted[a][i] for a in SEEN) for i in (0, 1)]
        body.append([policy, cell(*seen), *[cell(*counted[a]) for a in SEEN + UNSEEN]])
    return body


def run(workers: int | None = None) -> dict[str, Any]:
    """Evaluate every policy (``workers`` processes, default one per core); write the tables and records."""
    from paper_repro.experiments.sweep_report import our_rrt_star

    parallel.check_workers(workers)
    chosen = policies()
    missing = [f"{label}: {folder}" for label, folder in chosen.items() if not folder.is_dir()]
    if missing:
        raise SystemExit(f"table-smoothness: no shipped policy at {'; '.join(missing)} (make train-hl, "
                         "make train-hl-smooth)")
    rrt = our_rrt_star()
    if not rrt:
        raise SystemExit("table-smoothness: no RRT* + PD records yet; run make table-trajectory first")
    measured = measure(chosen, workers)
    raw = {"protocol": {"trajectory": dataclasses.asdict(table_trajectory.default_config()),
                        "tests": {"seed": TESTS_PROTOCOL.seed, **TESTS_PROTOCOL.describe()}},
           "policies": {label: paths.portable(folder) for label, folder in chosen.items()},
           "rrt_star_pd_mean_m": rrt, **measured}
    written_results = results.write(RESULTS_NAME, raw, default=str)
    header = ["Goal", "HL policy", "Reached", "Mean length (m)", "RRT* + PD (m)", "Over RRT* + PD (%)",
              "Heading travel (deg)", "dpsi sign flips (share of steps)", "Within 3 %, all reached"]
    notes = ["The first two policies: the same demos, trunk, RLPD seed and budget (train-hl); the second adds CAPS' "
             f"temporal smoothness term (weight {smooth_hl.SMOOTHNESS:g}) to the actor's loss (make train-hl-smooth). "
             "A 'seed K' row: the second with RLPD seed K (the same demos). The paper's tables use the first.",
             "Runs: table_trajectory's learned runs (its goals, seeds and count); RRT* + PD: its mean (data/results/"
             "trajectory_runs.json). Lengths 2D, 10 Hz true poses, over the runs that reached the goal.",
             "Heading travel: the sum of |yaw change| over a run (mean over runs); sign flips: the share of "
             "consecutive HL steps whose heading subgoals dpsi have opposite signs (mean over runs). Target "
             "(issue 13): within 3 % of RRT* + PD, every run reached."]
    trajectory_body, tests_body = trajectory_rows(measured["runs"], rrt), tests_rows(measured["episodes"])
    written = tables.write_table(STEM, header, trajectory_body,
                                 caption="Learned paths with and without the smoothness term", notes=notes)
    tests_header = ["HL policy", "Seen (3 areas)", *SEEN, *UNSEEN]
    tests_notes = ["table_tests' protocol (its goals and seeds, fog 0.03, no sensor noise) for every policy. Cells: "
                   "successes/episodes (95 % Wilson score interval)."]
    written_tests = tables.write_table(f"{STEM}_tests", tests_header, tests_body,
                                       caption="HL success rates with and without the smoothness term",
                                       notes=tests_notes)
    written_seeds = write_seeds_table(raw) or {}
    for row in trajectory_body + tests_body:
        print("  " + " | ".join("" if c is None else f"{c:.3g}" if isinstance(c, float) else str(c) for c in row))
    for path in [*written.values(), *written_tests.values(), *written_seeds.values(), written_results]:
        print(f"  wrote {path}")
    return {"records": written_results, "table": written, "tests_table": written_tests, "seeds_table": written_seeds}
