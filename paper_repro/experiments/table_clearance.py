"""``table-clearance`` (beyond the paper): does paying the HL for clearance turn the colour twin's
collisions in the paper's scene into successes, without losing the held-out layouts?

``table-colours`` shows the colour twin's seeds missing issue 16's targets by collisions, and
passing obstacles closer than the expert's route does. ``train-hl-clearance`` trains the same
pipeline with one change, clearance shaping in its RLPD reward (``agents.high_level.clearance``).
This table flies its seeds on ``table-colours``' episodes of sets (a)-(c) (the same reset seeds and
layouts, ``clearance_episodes``) and sets them beside the colour twin's seeds from
``table_colours.json`` (used only for the same protocol):

    figures/table_clearance.{md,csv,tex}         per area: successes, collisions, path / RRT*
    figures/table_clearance_seeds.{md,csv,tex}   both pipelines over their seeds, on issue 16's targets
    figures/table_clearance_passes.{md,csv,tex}  both pipelines' closest passes to an obstacle

Finished episodes are kept in ``build/`` as they end, so a killed run resumes; the records go to
``data/results/table_clearance.json`` at paper scale, and ``make figures`` redraws the tables from them.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from paper_repro import paths
from paper_repro.config import DemoConfig, is_smoke, scale
from paper_repro.experiments import clearance_episodes, clearance_hl, results
from paper_repro.experiments import generalisation_seeds as gs
from paper_repro.experiments import table_colours as tc
from paper_repro.experiments import table_generalisation as tg
from paper_repro.experiments import table_parts
from paper_repro.experiments.results_file import ResultsFile

STEM = "table_clearance"
SEEDS_STEM = "table_clearance_seeds"
PASSES_STEM = "table_clearance_passes"
LABEL = "randomised colours + clearance shaping"
BASELINE = tc.COLOURS  # the same pipeline without the shaping
# Kept here, not in results.SCHEMAS (experiments/results_file.py says why).
RESULTS = "table_clearance.json"
SCHEMA = {"protocol": dict, "fingerprint": str, "policies": dict, "policy_keys": dict, "shaping": dict,
          "records": list}
NEAR = DemoConfig().expert.hard_clearance  # m from a footprint: the expert's hard limit (the hull: ~0.43 m)
PASSES_HEADER = ["Set", "Pipeline", "Seeds", "Successful runs", "Median closest pass (m)",
                 f"Within {NEAR:g} m (% of successful runs)"]
RESULTS_FILE = ResultsFile(RESULTS, SCHEMA, "table-clearance")


def read_results() -> dict[str, Any] | None:
    """The shipped records, validated; None when there are none yet."""
    return RESULTS_FILE.read()


def write_results(raw: Mapping[str, Any]) -> Path:
    return RESULTS_FILE.write(raw)


def policy_dirs() -> dict[str, Path]:
    """{row name: folder} of the shaped pipeline's trained seeds (seed 0: ``LABEL``)."""
    return {LABEL if seed == 0 else tg.seed_label(LABEL, seed): folder
            for seed, folder in clearance_hl.seed_folders().items()}


def run(workers: int | None = None, episodes_per_area: int | None = None, layouts: int | None = None,
        fresh: bool = False) -> dict[str, Any]:
    """Evaluate every trained seed, write the tables and, at paper scale, the records."""
    per_area, n_layouts = table_parts.protocol(workers, episodes_per_area, layouts)
    dirs = policy_dirs()
    if not dirs:
        raise SystemExit(f"{STEM}: no seed of the clearance-shaped pipeline is trained: make train-hl-clearance")
    protocol, fingerprint, by_policy = clearance_episodes.measure(
        dirs, per_area, n_layouts, workers, paths.build_dir() / f"{STEM}_checkpoint_{scale()}.jsonl", fresh=fresh,
        committed=None if fresh else read_results())
    raw = {"protocol": protocol, "fingerprint": fingerprint,
           "policies": {name: paths.portable(folder) for name, folder in dirs.items()},
           "policy_keys": {name: tg.policy_key(folder) for name, folder in dirs.items()},
           "shaping": dataclasses.asdict(clearance_hl.SHAPING),
           "records": [{**r, "policy": name} for name, recs in by_policy.items() for r in recs]}
    results_path = None if is_smoke() else write_results(raw)
    return {"table": write(raw), "records": results_path, "raw": raw}


def baseline_of(raw: Mapping[str, Any]) -> dict[str, list[dict]]:
    """The colour twin's seeds' records on sets (a)-(c) from table-colours' results file, by row name
    (empty: none, or made under another protocol, so not on these episodes)."""
    colours = results.read(results.TABLE_COLOURS)
    protocol = raw["protocol"]
    if colours is None or any(colours["protocol"].get(k) != protocol.get(k) for k in ("episodes_per_area", "layouts")):
        return {}
    out = {}
    for name, records in tc.by_policy_of(colours).items():
        if records and gs.seed_of(name, BASELINE, tg.SEED_MARK) is not None:
            out[name] = [r for r in records if r["set"] in tc.SETS]
    return out


def seeds_layout() -> gs.Layout:
    return dataclasses.replace(tc.seeds_layout(), variants=(BASELINE, LABEL))


@functools.lru_cache(maxsize=None)
def _footprints(set_name: str, layout_seed: int | None):
    """The uninflated footprint map of an episode's scene."""
    from paper_repro.planning.map2d import ObstacleMap
    from paper_repro.scenario import get_scenario, randomised_scenes

    name = tg.SETS[set_name][0]
    scenes = randomised_scenes(name)
    scene = get_scenario(name) if scenes is None else scenes.layout(int(layout_seed))
    return ObstacleMap.from_scenario(scene, inflate=0.0)


def closest_pass(record: Mapping[str, Any]) -> float:
    """An episode's closest pass (m): the least distance from the vehicle's centre, along its path, to an
    obstacle's footprint (negative: over one, as above the lying capsule)."""
    path = np.asarray(record["path"], dtype=np.float64)
    return float(_footprints(record["set"], record["layout_seed"]).clearance(path[:, :2]).min())


def passes_rows(pipelines: Mapping[str, Sequence[Sequence[dict]]]) -> list[list[Any]]:
    """Per set and pipeline ({name: [records of each seed]}): the successful runs' closest passes."""
    out = []
    for set_name in tc.SETS:
        for name, seeds in pipelines.items():
            chosen = [r for records in seeds for r in records if r["set"] == set_name and r["success"]]
            if not chosen:
                continue
            passes = np.array([closest_pass(r) for r in chosen])
            out.append([tg.SETS[set_name][1], name, len(seeds), len(chosen), round(float(np.median(passes)), 3),
                        round(float(100 * np.mean(passes < NEAR)), 1)])
    return out


def _pipelines(by_policy: Mapping[str, Sequence[dict]]) -> dict[str, list[Sequence[dict]]]:
    """{pipeline: [each seed's records]}, the baseline first."""
    out: dict[str, list[Sequence[dict]]] = {}
    for variant in (BASELINE, LABEL):
        found = [records for name, records in by_policy.items()
                 if records and gs.seed_of(name, variant, tg.SEED_MARK) is not None]
        if found:
            out[variant] = found
    return out


def notes(raw: Mapping[str, Any], baseline: Mapping[str, Sequence[dict]]) -> list[str]:
    protocol, shaping = raw["protocol"], raw["shaping"]
    twins = ", ".join(baseline) or "none (make table-colours)"
    return [
        f"{LABEL}: the colour twin's pipeline (train-hl-randomised --colours: its demos, trunk, layouts, RLPD "
        f"settings and budget) trained with clearance shaping in its reward (make train-hl-clearance): each HL step "
        f"is charged {shaping['weight']:g} x the mean over its LL steps of the clearance missing below "
        f"{shaping['margin']:g} m (vehicle centre to an obstacle's footprint, the expert's route clearance), times "
        "the env's reward scale (agents/high_level/clearance.py); evaluation flies the plain env. Seeds: "
        + ", ".join(f"{name} = {folder}" for name, folder in raw["policies"].items()) + ".",
        f"Episodes: table-colours' sets (a)-(c), {protocol['episodes_per_area']} episode(s) per area of the paper's "
        f"scene and {protocol['layouts']} held-out layouts per set, the same reset seeds and layouts. {BASELINE}: "
        f"the colour twin's seeds' records there (data/results/table_colours.json): {twins}.",
        "Seeds table: per seed, successes / episodes in %; targets: issue 16's for a randomised policy (>= 59/60 "
        "seen, >= 18/20 on every unseen and occluded area of the paper's scene, >= 85 % on (b), >= 75 % on (c)); the "
        "last rows: the share of the targets each seed meets. IQM: interquartile mean, with >= 5 seeds; 95 % "
        "interval: stratified bootstrap over seeds.",
        f"Closest pass: the least distance from the vehicle's centre, along a successful run's path, to an obstacle's "
        f"footprint (planning.map2d, uninflated; negative: over a low obstacle); within {NEAR:g} m: nearer than the "
        "expert's hard clearance (the hull's half-diagonal is about 0.43 m).",
    ]


def parts(raw: Mapping[str, Any]) -> list[tuple[str, list[str], list[list[Any]], str]]:
    """The tables, (stem, header, rows, caption) each, from the shaped seeds' records and the colour
    twin's (table-colours'); the seeds table only when a pipeline has two or more seeds."""
    ours = tc.by_policy_of(raw)  # by row name, as table-colours reads its own
    by_policy = {**baseline_of(raw), **ours}
    out = [(STEM, tc.HEADER, [row for row in tg.rows(ours) if row[0] != tg.SETS["held_out_dense"][1]],
            "Clearance shaping: the colour twin paid for keeping the expert's clearance")]
    over_seeds = gs.rows(by_policy, seeds_layout())
    if over_seeds:
        out.append((SEEDS_STEM, gs.HEADER, over_seeds, "Clearance shaping over RLPD seeds: issue 16's targets"))
    out.append((PASSES_STEM, PASSES_HEADER, passes_rows(_pipelines(by_policy)),
                "Clearance shaping: how close each pipeline's successful runs pass an obstacle"))
    return out


def write(raw: Mapping[str, Any]) -> dict[str, Path]:
    """The tables from the shaped seeds' records and the colour twin's (``make figures`` redraws them)."""
    return table_parts.write(STEM, parts(raw), notes(raw, baseline_of(raw)))


def from_results() -> dict[str, Path] | str:
    """The tables from the shipped records, or why not."""
    return table_parts.from_results(read_results(), write, RESULTS, "table-clearance")
