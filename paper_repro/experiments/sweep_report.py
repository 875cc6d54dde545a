"""``sweep-report``: the tables over seeds and the claim table, from the sweep's results files only.

Reads every ``data/results/sweep/<kind>_seed<k>.json`` (validated, all before anything is written)
and writes, with ``report.tables.write_table``:

  figures/table_seeds_ll.md|csv|tex          the LL 20-goal test over LL seeds
  figures/table_seeds_tests.md|csv|tex       HL success per area in the three conditions over HL seeds
  figures/table_seeds_trajectory.md|csv|tex  learned path lengths per goal over HL seeds, vs RRT* + PD
  figures/table_claims.md|csv|tex            each claim of the paper: its number, ours, a tolerance, a verdict
  figures/seeds_spread.png                   the success rates' spread: per-seed dots, mean, interval, paper

Each quantity shows its per-seed values (seed order), their mean, the IQM where there are >= 5
seeds and a 95 % stratified bootstrap interval over seeds (``report.seeds``; the interval is of the
IQM where there is one, else of the mean). The paper's numbers come from ``paper_numbers``; no
number of ours is typed here. Without sweep results the claim table says "not measured".

Verdicts compare ``point`` (IQM with >= 5 seeds, else the mean) with the claim's tolerance band:
inside it "reproduced", beyond it on the better side "exceeded", on the worse side "not
reproduced". The interval is shown beside it, so a reader sees how much the seed can move it.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, Mapping, Sequence

from paper_repro import paths
from paper_repro.experiments import paper_numbers, results, sweep_trials, table_trajectory
from paper_repro.experiments.sweep_trials import CONDITIONS, KINDS
from paper_repro.experiments.success_tables import COLUMN, SEEN, UNSEEN
from paper_repro.report import plots, seeds as stats
from paper_repro.report import tables

# Area -> (the paper's row, its column) in its success tables.
AREA_PAPER = {area: ("seen" if area in SEEN else "unseen", COLUMN[area]) for area in SEEN + UNSEEN}
PAPER_TABLES = {"tests": paper_numbers.TESTS, "noise": paper_numbers.TESTS_NOISE, "fog": paper_numbers.TESTS_FOG}
CONDITION_LABELS = {"tests": "Training conditions", "noise": "Sensor noise", "fog": "Fog 0.1 + noise (not sonar)"}
SEED_HEADER = ["Seeds", "Per seed", "Mean", "IQM", "95 % interval"]
SEED_NOTE = ("Per seed: seeds 1..N in order. IQM: interquartile mean, shown with >= 5 seeds. 95 % interval: "
             "stratified bootstrap over seeds (Agarwal et al. 2021; 2000 resamples, fixed RNG seed), of the IQM "
             "where shown, else of the mean.")


# ---------------------------------------------------------------------- reading


def read_trials() -> dict[str, list[dict[str, Any]]]:
    """{kind: trial results in seed order} from this scale's ``data/results/sweep/``, all validated."""
    folder = paths.results_dir() / "sweep"
    out: dict[str, list[dict[str, Any]]] = {kind: [] for kind in KINDS}
    for kind in KINDS:
        found = []
        for path in folder.glob(f"{kind}_seed*.json"):
            found.append(results.read_at(f"sweep/{path.name}", path, fix="rerun `make sweep`"))
        out[kind] = sorted(found, key=lambda r: r["seed"])
    return out


# ---------------------------------------------------------------------- the tables over seeds


def ll_rows(trials: Sequence[Mapping[str, Any]]) -> list[list[Any]]:
    def row(label, paper, values, scale=1.0):
        return [label, paper, *stats.seed_cells(values, scale=scale)]

    return [
        row("Goals reached (final pose, of 20)", f"{paper_numbers.LOW_LEVEL[0]}/{paper_numbers.LOW_LEVEL[1]}",
            [t["ll"]["successes"] for t in trials]),
        row("Mean final position error (cm)", None, [t["ll"]["mean_final_position_error_m"] for t in trials], 100.0),
        row("Mean final heading error (deg)", None, [t["ll"]["mean_final_yaw_error_deg"] for t in trials]),
        row("Training env steps", 150_000, [t["training"]["env_steps"] for t in trials]),
        row("First all-goals evaluation in training (env steps)", None,
            [t["training"]["first_perfect_step"] for t in trials]),
    ]


def _rate(count: Sequence[int]) -> float:
    return count[0] / count[1]


def tests_rows(trials: Sequence[Mapping[str, Any]]) -> list[list[Any]]:
    rows = []
    for condition in CONDITIONS:
        paper = PAPER_TABLES[condition]
        for area in SEEN + UNSEEN:
            kind, column = AREA_PAPER[area]
            s, n = paper[kind][column]
            values = [_rate(t["hl"]["conditions"][condition]["counts"][area]) for t in trials]
            rows.append([CONDITION_LABELS[condition], area, f"{s}/{n} ({100 * s / n:.0f} %)",
                         *stats.seed_cells(values, scale=100.0)])
        for label, areas in (("seen (3 areas)", SEEN), ("unseen (3 areas)", UNSEEN)):
            rows.append([CONDITION_LABELS[condition], label, f"{100 * _paper_rate(condition, areas):.0f} %",
                         *stats.seed_cells(*_group(trials, condition, areas), scale=100.0)])
    return rows


def _paper_rate(condition: str, areas: Sequence[str]) -> float:
    counts = [PAPER_TABLES[condition][AREA_PAPER[a][0]][AREA_PAPER[a][1]] for a in areas]
    return sum(c[0] for c in counts) / sum(c[1] for c in counts)


def _group(trials: Sequence[Mapping[str, Any]], condition: str, areas: Sequence[str]):
    """Per-seed success rate over ``areas`` (their mean) and the per-area rates: the strata."""
    per_area = [[_rate(t["hl"]["conditions"][condition]["counts"][a]) for a in areas] for t in trials]
    return [sum(r) / len(r) for r in per_area], per_area


def _mean_length(runs: Sequence[Mapping[str, Any]]) -> float | None:
    lengths = [r["length"] for r in runs if r["success"] and r["length"] is not None]
    return sum(lengths) / len(lengths) if lengths else None


def our_rrt_star() -> dict[str, float | None]:
    """Our RRT* + PD mean length per goal, from the trajectory table's records (None where none)."""
    records = results.read(results.TRAJECTORY_RUNS)
    if records is None:
        return {}
    summary = table_trajectory.summarize(records)
    return {goal: summary[("rrt_star", goal)]["avg"] for goal in records["goals"]}


def _trajectory(trial: Mapping[str, Any]) -> Mapping[str, Any]:
    """A trial's learned runs per goal; none if they ended by another rule than today's (their lengths
    would not compare with RRT* + PD's: see ``learned_trajectories``)."""
    hl = trial["hl"]
    return hl["trajectory"] if hl.get("trajectory_end") == sweep_trials.trajectory_end() else {}


def stale_trajectories(trials: Sequence[Mapping[str, Any]]) -> list[str]:
    """The HL trials whose trajectory runs ended by another rule (left out of the trajectory rows)."""
    return [t["trial"] for t in trials if t["hl"].get("trajectory_end") != sweep_trials.trajectory_end()]


def trajectory_rows(trials: Sequence[Mapping[str, Any]], rrt: Mapping[str, float | None]) -> list[list[Any]]:
    rows = []
    for goal, label in table_trajectory.GOAL_LABELS.items():
        lengths = [_mean_length(_trajectory(t).get(goal, [])) for t in trials]
        rows.append([label, "length (m)", paper_numbers.TRAJECTORY_LEARNED[goal][0],
                     paper_numbers.TRAJECTORY_RRT_STAR[goal][0], rrt.get(goal), *stats.seed_cells(lengths)])
        base = rrt.get(goal)
        excess = [None if v is None or not base else 100.0 * (v / base - 1.0) for v in lengths]
        paper_excess = 100.0 * (paper_numbers.TRAJECTORY_LEARNED[goal][0] / paper_numbers.TRAJECTORY_RRT_STAR[goal][0] - 1)
        rows.append([label, "vs RRT* + PD (%)", paper_excess, None, None, *stats.seed_cells(excess)])
    return rows


# ---------------------------------------------------------------------- claims


@dataclasses.dataclass(frozen=True)
class Claim:
    """One claim of the paper: how to measure it per seed, the paper's value and the tolerance band.

    ``better``: "higher" or "lower" (the side on which beyond the band is "exceeded"); None where
    beyond the band on either side is not worse (the band's far side is open)."""

    text: str
    unit: str
    paper: float
    low: float
    high: float
    better: str | None
    tolerance: str
    per_seed: Callable[[dict[str, list[dict[str, Any]]]], tuple[list[float | None], list[list[float]] | None]]
    kind: str
    missing: str = "without a value"  # what a seed without a value means


def _ll_success(trials):
    return [100.0 * t["ll"]["successes"] / t["ll"]["episodes"] for t in trials["ll"]], None


def _group_rate(condition, areas):
    def measure(trials):
        values, strata = _group(trials["hl"], condition, areas)
        return [100.0 * v for v in values], [[100.0 * x for x in row] for row in strata]

    return measure


def _drop(condition, areas):
    """Success in ``condition`` minus success in training conditions, over ``areas``, per seed (pp)."""
    def measure(trials):
        a, sa = _group(trials["hl"], condition, areas)
        b, sb = _group(trials["hl"], "tests", areas)
        return ([100.0 * (x - y) for x, y in zip(a, b)],
                [[100.0 * (x - y) for x, y in zip(ra, rb)] for ra, rb in zip(sa, sb)])

    return measure


def _path_excess(trials):
    """Per seed, the largest excess of the learned mean path length over RRT* + PD's among the goals (%)."""
    rrt = our_rrt_star()
    if not rrt:
        return [], None  # no RRT* + PD baseline measured: nothing to compare with
    values = []
    for t in trials["hl"]:
        excess = []
        for goal in table_trajectory.GOAL_LABELS:
            mean, base = _mean_length(_trajectory(t).get(goal, [])), rrt.get(goal)
            excess.append(None if mean is None or not base else 100.0 * (mean / base - 1.0))
        values.append(None if any(e is None for e in excess) else max(excess))
    return values, None


def _ll_steps(trials):
    return [t["training"]["first_perfect_step"] for t in trials["ll"]], None


def _paper_drop(condition: str, areas: Sequence[str]) -> float:
    return 100.0 * (_paper_rate(condition, areas) - _paper_rate("tests", areas))


PAPER_PATH_EXCESS = max(100.0 * (paper_numbers.TRAJECTORY_LEARNED[g][0] / paper_numbers.TRAJECTORY_RRT_STAR[g][0] - 1)
                        for g in paper_numbers.TRAJECTORY_RRT_STAR)


def claims() -> list[Claim]:
    """The paper's claims, each with the band we call "reproduced" (written here, reasoned per line)."""
    behind = 100.0 * _rate(paper_numbers.TESTS["unseen"]["Near Cylinder"])
    seen = 100.0 * _paper_rate("tests", SEEN)
    return [
        Claim("LL policy reaches 20/20 random goals", "% goals", 100.0 * _rate(paper_numbers.LOW_LEVEL), 95.0, 100.0,
              "higher", ">= 95 % (19/20: one goal of the 20)", _ll_success, "ll"),
        Claim("HL reaches the seen goal areas", "% episodes", seen, seen - 10.0, 100.0, "higher",
              "within 10 pp below the paper", _group_rate("tests", SEEN), "hl"),
        Claim("HL fails to the unseen area behind the cylinder", "% episodes", behind, 0.0, behind + 15.0, "higher",
              "at most 15 pp above the paper (more is 'exceeded': ours does not fail)",
              _group_rate("tests", ("behind_cylinder",)), "hl"),
        Claim("Learned paths within 4-6 % of RRT*", "% longest excess over RRT* + PD", PAPER_PATH_EXCESS,
              PAPER_PATH_EXCESS - 2.0, PAPER_PATH_EXCESS + 2.0, "lower",
              "within 2 pp of the paper's largest excess (ours vs our RRT* + PD, same goals)", _path_excess, "hl",
              "with a goal no run reached"),
        Claim("No drop with sensor noise (all six areas)", "pp, noise - none", _paper_drop("noise", SEEN + UNSEEN),
              -10.0, math.inf, None, "a drop of at most 10 pp", _drop("noise", SEEN + UNSEEN), "hl"),
        Claim("No drop on the seen areas in fog 0.1", "pp, fog - none", _paper_drop("fog", SEEN), -10.0, math.inf,
              None, "a drop of at most 10 pp", _drop("fog", SEEN), "hl"),
        Claim("LL trained in 150k env steps", "env steps to the first 20/20", 150_000.0, 0.0, 150_000.0, None,
              "every seed's first all-goals evaluation at <= 150k steps", _ll_steps, "ll",
              "never held every goal in training"),
    ]


def verdict(claim: Claim, values: Sequence[float | None], summary: stats.SeedSummary | None) -> str:
    if not values:
        return "not measured"
    missing = sum(v is None for v in values)
    if missing:
        return f"not reproduced ({missing} of {len(values)} seeds {claim.missing})"
    point = summary.point
    if claim.low <= point <= claim.high:
        return "reproduced"
    better_side = (point > claim.high) if claim.better == "higher" else (point < claim.low) if claim.better == "lower" \
        else False
    return "exceeded" if better_side else "not reproduced"


def claim_rows(trials: dict[str, list[dict[str, Any]]]) -> list[list[Any]]:
    rows = []
    for claim in claims():
        values, strata = claim.per_seed(trials) if trials[claim.kind] else ([], None)
        present = [v for v in values if v is not None]
        summary = stats.summarize(present, strata if strata is not None and len(present) == len(values) else None) \
            if present else None
        ours = None if summary is None else f"{stats.format_number(summary.point)} ({summary.statistic} of {len(values)})"
        rows.append([claim.text, claim.unit, claim.paper, ours,
                     None if summary is None else stats.format_interval(summary.interval),
                     stats.format_values(values) or None,
                     claim.tolerance, verdict(claim, values, summary)])
    return rows


def spread_categories(trials: dict[str, list[dict[str, Any]]]) -> list[tuple[str, list[float], float]]:
    """(label, per-seed success rates in %, the paper's %) for the spread figure."""
    out = []
    if trials["ll"]:
        out.append(("LL 20 goals", _ll_success(trials)[0], 100.0 * _rate(paper_numbers.LOW_LEVEL)))
    if trials["hl"]:
        for condition, short in (("tests", "none"), ("noise", "noise"), ("fog", "fog")):
            for label, areas in (("seen", SEEN), ("unseen", UNSEEN)):
                values = [100.0 * v for v in _group(trials["hl"], condition, areas)[0]]
                out.append((f"{label}, {short}", values, 100.0 * _paper_rate(condition, areas)))
    return out


def spread_figure(trials: dict[str, list[dict[str, Any]]]):
    """Per-seed success rates (grey dots), their mean (blue bar) with its 95 % interval, the paper's (red)."""
    categories = spread_categories(trials)
    if not categories:
        return None
    width = 120 * len(categories) + 90
    image = plots.canvas(width, 420)
    ax = plots.Axes(image, (0, 0, width, 420), (-0.5, len(categories) - 0.5), (0.0, 112.0),
                    title="Success rate over training seeds (%)", ylabel="success (%)")
    for i, (label, values, paper) in enumerate(categories):
        summary = stats.summarize(values)
        low, high = summary.interval
        ax.line([i, i], [low, high], plots.BLUE, thickness=2)
        ax.line([i - 0.25, i + 0.25], [summary.point] * 2, plots.BLUE, thickness=3)
        ax.line([i - 0.3, i + 0.3], [paper] * 2, plots.RED, thickness=1, dashed=True)
        for k, value in enumerate(values):
            ax.marker(i - 0.15 + 0.3 * (k + 0.5) / len(values), value, plots.GREY, size=3)
        ax.text(i - 0.45, 106.0, label, plots.BLACK, 0.38)
    ax.legend([("per seed", plots.GREY), ("mean / IQM + 95 % interval", plots.BLUE), ("paper", plots.RED)],
              corner="lower right")
    return plots.save_png(image, paths.figures_dir() / "seeds_spread.png")


CLAIM_HEADER = ["Claim", "Measure", "Paper", "Ours over seeds", "95 % interval", "Per seed", "Tolerance", "Verdict"]


def main() -> dict[str, Any]:
    """``sweep-report``: read the sweep's results, write the four tables."""
    trials = read_trials()
    scale_note = f"Seeds: LL {len(trials['ll'])}, HL {len(trials['hl'])} (results in {paths.portable(paths.results_dir() / 'sweep')})."
    written = {}
    written["ll"] = tables.write_table("table_seeds_ll", ["Quantity", "Paper", *SEED_HEADER], ll_rows(trials["ll"]),
                                       caption="Low-level policy on the 20-goal test, over training seeds",
                                       notes=[scale_note, SEED_NOTE])
    written["tests"] = tables.write_table(
        "table_seeds_tests", ["Condition", "Area", "Paper", *SEED_HEADER], tests_rows(trials["hl"]) if trials["hl"] else [],
        caption="HL success rate (%) per goal area, over training seeds",
        notes=[scale_note, SEED_NOTE, "Group rows: per seed the mean of its three areas; their interval resamples "
                                      "seeds within each area (the strata)."])
    rrt = our_rrt_star()
    written["trajectory"] = tables.write_table(
        "table_seeds_trajectory", ["Goal", "Quantity", "Paper (learned)", "Paper RRT*", "Our RRT* + PD", *SEED_HEADER],
        trajectory_rows(trials["hl"], rrt) if trials["hl"] else [],
        caption="Learned path length per goal, over HL training seeds",
        notes=[scale_note, SEED_NOTE, "Per seed: the mean length of its runs that reached the goal; 'vs RRT* + PD': "
                                      "that mean over our RRT* + PD mean (data/results/trajectory_runs.json) minus 1.",
               f"Learned runs end at the {sweep_trials.trajectory_end()}.",
               *([f"Left out (their runs ended by an older rule; `make sweep ARGS=--refresh-trajectory` measures "
                  f"them again): {', '.join(stale)}."] if (stale := stale_trajectories(trials["hl"])) else [])])
    written["claims"] = tables.write_table(
        "table_claims", CLAIM_HEADER, claim_rows(trials), caption="The paper's claims, checked over training seeds",
        notes=[scale_note, "Ours: the IQM with >= 5 seeds, else the mean; the verdict compares it with the tolerance: "
                           "inside, reproduced; beyond it on the better side, exceeded; on the worse side, not "
                           "reproduced; no sweep results, not measured.", SEED_NOTE])
    for files in written.values():
        for path in files.values():
            print(f"  wrote {path}")
    figure = spread_figure(trials)
    if figure is not None:
        written["spread"] = {"png": figure}
        print(f"  wrote {figure}")
    return written
