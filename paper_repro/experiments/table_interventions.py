"""``table-interventions`` (beyond the paper): does training with expert interventions turn the colour
twin's collisions in the paper's scene into successes, seed after seed?

``train-hl-interventions`` trains the colour twin with one change, HIL-SERL's: the scripted expert
takes over before a subgoal passes nearer than 0.6 m to an obstacle, and the refused subgoal is
charged as a collision (``agents.high_level.interventions``); ``train-hl-clearance-interventions``
trains it with ``train-hl-clearance``'s shaped reward as well, ``train-hl-wide-interventions`` with
the expert taking over from 0.8 m instead, and ``train-hl-interventions-in-demos`` with the expert's
flown steps also in the demos' half of every batch (HIL-SERL's demo buffer). This table flies every
such pipeline's seeds on ``table-colours``' episodes of sets (a)-(c), as ``table-clearance`` flies
the clearance-shaped seeds (``clearance_episodes.measure``: the same episodes, reset seeds, layouts
and flight code), and sets them beside the colour twin's seeds (``table_colours.json``) and the
clearance-shaped twin's (``table_clearance.json``), each used only for the same protocol:

    figures/table_interventions.{md,csv,tex}           per area: successes, collisions, path / RRT*
    figures/table_interventions_seeds.{md,csv,tex}     the pipelines over their seeds, on issue 16's targets
    figures/table_interventions_passes.{md,csv,tex}    their successful runs' closest passes to an obstacle
    figures/table_interventions_training.{md,csv,tex}  how often the expert flew, over each seed's training

The training rows come from each run's ``interventions.csv`` (``data/runs``, not committed) and are
kept in the results file, so a clone without the runs redraws them. Finished episodes are kept in
``build/`` as they end, so a killed run resumes; the records go to ``data/results/table_interventions.json``
at paper scale, and ``make figures`` redraws the tables from them.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Mapping

from paper_repro import paths
from paper_repro.config import is_smoke, scale
from paper_repro.experiments import clearance_episodes, clearance_interventions_hl, interventions_hl
from paper_repro.experiments import interventions_in_demos_hl, wide_interventions_hl
from paper_repro.experiments import generalisation_seeds as gs
from paper_repro.experiments import table_clearance as tcl
from paper_repro.experiments import table_colours as tc
from paper_repro.experiments import table_generalisation as tg
from paper_repro.experiments import table_parts
from paper_repro.experiments.results_file import ResultsFile

STEM = "table_interventions"
SEEDS_STEM = f"{STEM}_seeds"
PASSES_STEM = f"{STEM}_passes"
TRAINING_STEM = f"{STEM}_training"
LABEL = "randomised colours + expert interventions"
BOTH = "randomised colours + clearance shaping + expert interventions"
WIDE = f"{LABEL} ({wide_interventions_hl.TRIGGER:g} m trigger)"
IN_DEMOS = f"{LABEL} (expert steps in the demo half)"
# {row label: its training module}
PIPELINES = {LABEL: interventions_hl, BOTH: clearance_interventions_hl, WIDE: wide_interventions_hl,
             IN_DEMOS: interventions_in_demos_hl}
BASELINE = tc.COLOURS  # the same pipeline trained alone
CLEARANCE = tcl.LABEL  # the same pipeline with clearance shaping instead
QUARTERS = 4  # the training rows' stretches of env steps
RESULTS = "table_interventions.json"  # kept here, not in results.SCHEMAS (experiments/results_file.py says why)
SCHEMA = {"protocol": dict, "fingerprint": str, "policies": dict, "policy_keys": dict, "rule": dict,
          "training": dict, "records": list}
TRAINING_HEADER = ["Policy", "Env steps", "Training episodes", "Interventions", "Episodes with one (%)",
                   *(f"Expert's share, quarter {q + 1} (%)" for q in range(QUARTERS))]
RESULTS_FILE = ResultsFile(RESULTS, SCHEMA, "table-interventions")


def read_results() -> dict[str, Any] | None:
    """The shipped records, validated; None when there are none yet."""
    return RESULTS_FILE.read()


def row_name(seed: int, label: str = LABEL) -> str:
    return label if seed == 0 else tg.seed_label(label, seed)


def _seeds() -> list[tuple[str, Any, int, Path]]:
    """(row name, training module, seed, shipped folder) of every trained seed of ``PIPELINES``, in order."""
    return [(row_name(seed, label), module, seed, folder) for label, module in PIPELINES.items()
            for seed, folder in module.seed_folders().items()]


def policy_dirs(seeds: list[tuple[str, Any, int, Path]] | None = None) -> dict[str, Path]:
    """{row name: folder} of ``seeds`` (default: the intervention-trained pipelines' trained seeds; seed 0: the
    pipeline's label)."""
    return {name: folder for name, _, _, folder in (_seeds() if seeds is None else seeds)}


def training_summary(log: list[dict[str, int]]) -> dict[str, Any]:
    """A run's interventions over its training (``interventions_train.read_log``'s rows): totals, and the
    share of env steps the expert flew in each quarter of the run's env steps."""
    if not log:
        raise ValueError("training_summary: the run's interventions log has no episodes")
    total = log[-1]["env_steps"]
    quarters = [[r for r in log if q * total / QUARTERS < r["env_steps"] <= (q + 1) * total / QUARTERS]
                for q in range(QUARTERS)]
    shares = [100 * sum(r["expert_steps"] for r in rows) / max(sum(r["steps"] for r in rows), 1) for rows in quarters]
    return {"env_steps": total, "episodes": len(log), "interventions": sum(r["interventions"] for r in log),
            "episodes_with": sum(r["interventions"] > 0 for r in log), "expert_share_by_quarter": shares}


def _training(committed: Mapping[str, Any] | None, seeds: list[tuple[str, Any, int, Path]]) -> dict[str, dict]:
    """{row name: training summary} of ``seeds`` (``_seeds()``'s rows) from each seed's run folder, else the log
    shipped beside its policy (``interventions_hl.keep_log``), else the committed one for the same policy."""
    from paper_repro.agents.high_level.interventions_train import LOG_FILE, read_log

    kept = (committed or {}).get("training", {})
    keys = (committed or {}).get("policy_keys", {})
    out = {}
    for name, module, seed, folder in seeds:
        log = read_log(paths.run_dir(module.train_config(seed).run_name, make=False) / LOG_FILE) or \
            read_log(folder / LOG_FILE)
        if log:
            out[name] = training_summary(log)
        elif name in kept and keys.get(name) == tg.policy_key(folder):
            out[name] = kept[name]
    return out


def run(workers: int | None = None, episodes_per_area: int | None = None, layouts: int | None = None,
        fresh: bool = False) -> dict[str, Any]:
    """Evaluate every trained seed, write the tables and, at paper scale, the records."""
    per_area, n_layouts = table_parts.protocol(workers, episodes_per_area, layouts)
    seeds = _seeds()  # once: a seed shipped while this runs waits for the next run, records and training row alike
    dirs = policy_dirs(seeds)
    if not dirs:
        raise SystemExit(f"{STEM}: no seed of an intervention-trained pipeline is trained: make "
                         "train-hl-interventions (or train-hl-clearance-interventions, train-hl-wide-interventions, "
                         "train-hl-interventions-in-demos)")
    committed = None if fresh else read_results()
    protocol, fingerprint, by_policy = clearance_episodes.measure(
        dirs, per_area, n_layouts, workers, paths.build_dir() / f"{STEM}_checkpoint_{scale()}.jsonl", fresh=fresh,
        committed=committed)
    raw = {"protocol": protocol, "fingerprint": fingerprint,
           "policies": {name: paths.portable(folder) for name, folder in dirs.items()},
           "policy_keys": {name: tg.policy_key(folder) for name, folder in dirs.items()},
           "rule": interventions_hl.RULE.settings(), "training": _training(committed, seeds),
           "shaping": dataclasses.asdict(clearance_interventions_hl.SHAPING),
           "rules": {label: module.RULE.settings() for label, module in PIPELINES.items()},
           "records": [{**r, "policy": name} for name, recs in by_policy.items() for r in recs]}
    results_path = None if is_smoke() else RESULTS_FILE.write(raw)
    return {"table": write(raw), "records": results_path, "raw": raw}


def clearance_of(raw: Mapping[str, Any]) -> dict[str, list[dict]]:
    """The clearance-shaped twin's seeds' records from table-clearance's results file, by row name (empty:
    none, or made under another protocol)."""
    shaped = tcl.read_results()
    protocol = raw["protocol"]
    if shaped is None or any(shaped["protocol"].get(k) != protocol.get(k) for k in ("episodes_per_area", "layouts")):
        return {}
    return {name: records for name, records in tc.by_policy_of(shaped).items() if records}


def seeds_layout() -> gs.Layout:
    return dataclasses.replace(tc.seeds_layout(), variants=(BASELINE, CLEARANCE, *PIPELINES))


def _pipelines(by_policy: Mapping[str, list[dict]]) -> dict[str, list[list[dict]]]:
    """{pipeline: [each seed's records]}, in ``seeds_layout``'s order."""
    out: dict[str, list[list[dict]]] = {}
    for variant in seeds_layout().variants:
        found = [records for name, records in by_policy.items()
                 if records and gs.seed_of(name, variant, tg.SEED_MARK) is not None]
        if found:
            out[variant] = found
    return out


def training_rows(training: Mapping[str, Mapping[str, Any]]) -> list[list[Any]]:
    return [[name, t["env_steps"], t["episodes"], t["interventions"], round(100 * t["episodes_with"] / t["episodes"], 1),
             *(round(float(share), 1) for share in t["expert_share_by_quarter"])] for name, t in training.items()]


def notes(raw: Mapping[str, Any], others: Mapping[str, list[dict]]) -> list[str]:
    protocol, rule = raw["protocol"], raw["rule"]
    compared = ", ".join(others) or "none (make table-colours, make table-clearance)"
    return [
        f"{LABEL}: the colour twin's pipeline (train-hl-randomised --colours: its demos, trunk, layouts, RLPD "
        "settings and budget) trained with expert interventions (make train-hl-interventions): whenever the "
        "straight line from the vehicle to the policy's subgoal passes nearer than "
        f"{rule['trigger']:g} m to an obstacle's footprint, the scripted expert replans from the vehicle's pose "
        f"and flies {rule['hold']} HL step(s); the online buffer stores what was flown"
        + (", and the refused subgoal as a transition that ends in the collision penalty" if rule["penalty"] else "")
        + " (agents/high_level/interventions.py). Evaluation flies the policy alone."
        + both(raw) + wide(raw) + in_demos(raw) + " Seeds: "
        + ", ".join(f"{name} = {folder}" for name, folder in raw["policies"].items()) + ".",
        f"Episodes: table-colours' sets (a)-(c), {protocol['episodes_per_area']} episode(s) per area of the paper's "
        f"scene and {protocol['layouts']} held-out layouts per set, the same reset seeds and layouts. Beside it: "
        f"{BASELINE} (data/results/table_colours.json) and {CLEARANCE} (data/results/table_clearance.json): "
        f"{compared}.",
        "Seeds table: per seed, successes / episodes in %; targets: issue 16's for a randomised policy (>= 59/60 "
        "seen, >= 18/20 on every unseen and occluded area of the paper's scene, >= 85 % on (b), >= 75 % on (c)); the "
        "last rows: the share of the targets each seed meets. IQM: interquartile mean, with >= 5 seeds; 95 % "
        "interval: stratified bootstrap over seeds.",
        "Closest pass: as in table-clearance (vehicle centre to an obstacle's footprint along a successful run's "
        f"path). Training: the expert's share of the env steps in each quarter of a run's {QUARTERS} stretches.",
    ]


def both(raw: Mapping[str, Any]) -> str:
    """The note's sentence on the pipeline with both changes (none before it has a seed in the records)."""
    shaping = raw.get("shaping")
    if not shaping or not any(gs.seed_of(name, BOTH, tg.SEED_MARK) is not None for name in raw["policies"]):
        return ""
    return (f" {BOTH}: the same, trained with the clearance-shaped twin's reward as well (make "
            f"train-hl-clearance-interventions): each HL step charged {shaping['weight']:g} per metre of clearance "
            f"missing below {shaping['margin']:g} m (agents/high_level/clearance.py).")


def wide(raw: Mapping[str, Any]) -> str:
    """The note's sentence on the pipeline with the wider trigger (none before it has a seed in the records)."""
    rule = raw.get("rules", {}).get(WIDE)
    if not rule or not any(gs.seed_of(name, WIDE, tg.SEED_MARK) is not None for name in raw["policies"]):
        return ""
    return (f" {WIDE}: the same rule with the expert taking over from {rule['trigger']:g} m (make "
            "train-hl-wide-interventions): the hull plus the LL's worst cross-track error on turning paths.")


def in_demos(raw: Mapping[str, Any]) -> str:
    """The note's sentence on the pipeline whose expert steps join the demos (none before it has a seed in the
    records)."""
    rule = raw.get("rules", {}).get(IN_DEMOS)
    if not rule or not any(gs.seed_of(name, IN_DEMOS, tg.SEED_MARK) is not None for name in raw["policies"]):
        return ""
    return (f" {IN_DEMOS}: the same rule, with every step the expert flew also drawn into the demos' half of each "
            "update batch beside the demos' own rows (make train-hl-interventions-in-demos; HIL-SERL's demo buffer).")


def parts(raw: Mapping[str, Any]) -> list[tuple[str, list[str], list[list[Any]], str]]:
    """The tables, (stem, header, rows, caption) each; the seeds table only when a pipeline has two or more seeds."""
    ours = tc.by_policy_of(raw)
    by_policy = {**tcl.baseline_of(raw), **clearance_of(raw), **ours}
    out = [(STEM, tc.HEADER, [row for row in tg.rows(ours) if row[0] != tg.SETS["held_out_dense"][1]],
            "Expert interventions: the colour twin trained with the expert taking over before close passes "
            f"(from {raw['rule']['trigger']:g} m, with clearance shaping, from {wide_interventions_hl.TRIGGER:g} m, "
            "with the expert's steps in the demos)")]
    over_seeds = gs.rows(by_policy, seeds_layout())
    if over_seeds:
        out.append((SEEDS_STEM, gs.HEADER, over_seeds, "Expert interventions over RLPD seeds: issue 16's targets"))
    out.append((PASSES_STEM, tcl.PASSES_HEADER, tcl.passes_rows(_pipelines(by_policy)),
                "Expert interventions: how close each pipeline's successful runs pass an obstacle"))
    if raw["training"]:
        out.append((TRAINING_STEM, TRAINING_HEADER, training_rows(raw["training"]),
                    "Expert interventions: how often the expert flew over each seed's training"))
    return out


def write(raw: Mapping[str, Any]) -> dict[str, Path]:
    """The tables from the records (``make figures`` redraws them)."""
    return table_parts.write(STEM, parts(raw), notes(raw, {**tcl.baseline_of(raw), **clearance_of(raw)}))


def from_results() -> dict[str, Path] | str:
    """The tables from the shipped records, or why not."""
    return table_parts.from_results(read_results(), write, RESULTS, "table-interventions")
