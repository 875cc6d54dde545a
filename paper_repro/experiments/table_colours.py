"""``table-colours`` (beyond the paper): is it the capsule's shape or its colour that the cube-and-cone
policies fail to avoid?

Every policy trained on layouts of cubes and cones alone flew into the paper's lying capsule on the
way to the occluded area behind it (``table-generalisation``), and stretching the cubes into boxes of
the capsule's length did not fix it. Those layouts paint every cube orange and every cone yellow;
the capsule is grey-blue, close to the water's colour. This table asks which cue the policies use:

* **the colour diagnostic**: every policy below to the two goal areas behind the cylinder in the
  paper's scene as it is, with the capsule painted the cube's orange
  (``scenario.TRAINING_OCCLUDED_ORANGE_CAPSULE``; nothing else changes), and with every obstacle a new
  random colour on each episode (``scenario.TRAINING_OCCLUDED_RANDOM_COLOURS``, drawn as the colour
  layouts draw theirs): a policy that trained in the paper's scene as it is may know it by its
  colours, and the second asks whether that is what steers it into the capsule;
* **appearance randomisation**: the twin, ``make train-hl-randomised ARGS=--colours``, trained on the
  same layouts, seed for seed, with every obstacle in a random colour (``random_layout(colours=True)``),
  from its own demos and a trunk pretrained on their imagery; each on the generalisation benchmark's
  episodes (the same reset seeds and layouts as ``table-generalisation``'s sets (a)-(c)). The capsule
  stays out of its training, so (c) is still a new shape for both;
* **appearance randomisation with the nominal scene**: a second twin, ``make train-hl-randomised
  ARGS="--colours --plus-training"``, trained on the same colour-randomised layouts with the paper's
  scene mixed in (``scenario.TRAINING_SCENE_SHARE`` of its episodes, to its seen areas) and the
  paper's demos beside its own: the first twin gained behind the capsule but lost the seen areas,
  which lie in narrow gaps that no layout trains, and mixing the scene in kept them for the plain
  layouts' policy;
* **the nominal scene repainted**: a third twin, ``make train-hl-randomised ARGS="--colours
  --plus-training --recoloured-training"``, the second's mixture with the paper's scene in new random
  colours each episode, its demos recorded so: mixed in as it is, the scene is the one draw whose
  colours never change;
* **gap goals**: a fourth twin, ``make train-hl-randomised ARGS="--colours --gaps"``, trained on the
  colour layouts with a third goal area in the gap between two obstacles (``random_layout(gaps=True)``),
  from its own demos and the first twin's trunk: the paper's near areas lie in such gaps, 0.7-1.3 m
  from an obstacle, closer than any behind-goal of a layout (1.5 m and more), and the first twin's
  misses there were collisions with the obstacle beside them.

Every policy is evaluated here, by this code on this machine, rather than borrowing the
generalisation table's records (made elsewhere: records agree across CPUs only statistically).
Finished episodes are kept in ``build/`` as they end, so a killed run resumes; the records go to
``data/results/table_colours.json`` at paper scale, and the table is drawn from them.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Mapping, Sequence

from paper_repro import paths
from paper_repro.config import by_scale, is_smoke, scale
from paper_repro.experiments import generalisation_seeds, parallel, results
from paper_repro.experiments import table_generalisation as tg
from paper_repro.report import tables
from paper_repro.scenario import (OBSTACLE_VALUE, TRAINING_OCCLUDED_ORANGE_CAPSULE, TRAINING_OCCLUDED_RANDOM_COLOURS,
                                  TRAINING_SCENE_SHARE)

STEM = "table_colours"
SEEDS_STEM = "table_colours_seeds"  # written when a policy has two or more RLPD seeds
PLAIN, COLOURS = "randomised", "randomised colours"  # the policies' row names
COLOURS_PLUS = "randomised colours + paper scene"  # the twin with the paper's scene mixed into its training
COLOURS_PLUS_RECOLOURED = "randomised colours + recoloured paper scene"  # the scene mixed in, repainted
COLOURS_GAPS = "randomised colours + gap goals"  # the colour layouts with a goal between two obstacles
POLICIES = {PLAIN: {}, COLOURS: {"colours": True},
            COLOURS_PLUS: {"colours": True, "plus_training": True},
            COLOURS_PLUS_RECOLOURED: {"colours": True, "plus_training": True, "recoloured_training": True},
            COLOURS_GAPS: {"colours": True, "gaps": True}}  # randomised_hl's flags
SETS = ("paper_scene", "held_out", "held_out_capsule")  # the sets (a)-(c) of table-generalisation
ORANGE = "paper_scene_orange"  # the diagnostic's sets: the paper's scene, the capsule painted orange,
RANDOM_COLOURS = "paper_scene_random_colours"  # and every obstacle a new random colour each episode
DIAGNOSTICS = {ORANGE: TRAINING_OCCLUDED_ORANGE_CAPSULE, RANDOM_COLOURS: TRAINING_OCCLUDED_RANDOM_COLOURS}
PAINTS = {"paper_scene": "capsule grey-blue, as in the paper", ORANGE: "capsule painted orange",
          RANDOM_COLOURS: "every obstacle a new random colour each episode"}  # the diagnostic's row labels
CYLINDER_AREAS = ("behind_cylinder", "behind_cylinder_occluded")
HEADER = ["Set / area", "Policy", "Successes", "Collisions", "Path / RRT*", "Course vs subgoal (deg)"]


def policy_dirs() -> dict[str, Path | None]:
    """The policies' folders (None: not trained), each followed by its other RLPD seeds that exist."""
    from paper_repro.experiments import randomised_hl

    out: dict[str, Path | None] = {}
    for name, flags in POLICIES.items():
        folder = randomised_hl.shipped_dir(0, **flags)
        out[name] = folder if (folder / "policy.npz").exists() else None
        out.update({tg.seed_label(name, k): other for k, other in randomised_hl.other_seeds(0, **flags).items()})
    return out


def episodes(per_area: int, layouts: int) -> dict[str, list[tg.Episode]]:
    """The benchmark's episodes of sets (a)-(c), and the diagnostic's: the same reset seeds as the
    paper's scene's episodes to the areas behind the cylinder, in each recoloured scene."""
    specs = tg.episodes(per_area, layouts)
    out = {name: specs[name] for name in SETS}
    for diagnostic in DIAGNOSTICS:
        out[diagnostic] = [dataclasses.replace(e, set=diagnostic) for e in specs["paper_scene"]
                           if e.goal_area in CYLINDER_AREAS]
    return out


def scenario_of(set_name: str) -> str:
    return DIAGNOSTICS[set_name].name if set_name in DIAGNOSTICS else tg.SETS[set_name][0]


def evaluate(folder: Path, specs: Mapping[str, Sequence[tg.Episode]], workers: int | None,
             store: tg.Checkpoint) -> list[dict]:
    """``folder``'s policy on every set's episodes, each set in its own scene; finished episodes from
    ``store`` are reused and each new one is saved to it as it ends."""
    key = tg.policy_key(folder)
    done = store.done(key)
    for name, chosen in specs.items():
        todo = [spec for spec in chosen if tg.episode_key(spec) not in done]

        def keep(index: int, record: dict, todo=todo) -> None:
            store.add(key, tg.episode_key(todo[index]), record)

        if todo:
            parallel.run_episodes(tg.run_one, todo, tg.Worker, (str(folder), scenario_of(name)), workers=workers,
                                  desc=f"{STEM} {name}", on_result=keep,
                                  name=lambda s: f"{s.set} {s.goal_area} #{s.index} (seed {s.seed})")
    return [done[tg.episode_key(spec)] for chosen in specs.values() for spec in chosen]


def rows(by_policy: Mapping[str, list[dict] | None]) -> list[list[Any]]:
    """The diagnostic's rows first (each cylinder area as it is and as painted), then the benchmark's."""
    from paper_repro.experiments.table_tests import cell

    out = []
    for area in CYLINDER_AREAS:
        for policy, records in by_policy.items():
            for set_name, paint in PAINTS.items():
                chosen = [r for r in records or [] if r["set"] == set_name and r["goal_area"] == area]
                if chosen:
                    s = tg.summary(chosen)
                    out.append([f"{tg.row_label(area)}, {paint}", policy, cell(s["successes"], s["episodes"]),
                                s["collisions"], _rounded(s["length_over_rrt"], 3), _rounded(s["course_error_deg"], 1)])
    benchmark = {name: None if records is None else [r for r in records if r["set"] not in DIAGNOSTICS]
                 for name, records in by_policy.items()}
    dense = tg.SETS["held_out_dense"][1]  # not among this table's sets
    return out + [row for row in tg.rows(benchmark) if row[0] != dense]


def _rounded(value: float | None, digits: int) -> float | None:
    return None if value is None else round(value, digits)


def notes(per_area: int, layouts: int, dirs: Mapping[str, Path | None]) -> list[str]:
    seeds = {name: folder for name, folder in dirs.items() if tg.SEED_MARK in name}
    return [
        f"First rows: the colour diagnostic, {per_area} episode(s) to each area behind the lying capsule in the "
        "paper's scene, with the reset seeds of table-generalisation's: as the scene is, with the capsule "
        "painted the cube's orange (nothing else changes), and with every obstacle a new colour at each "
        "episode's start, drawn as the colour layouts draw theirs. Then the generalisation benchmark's sets (a)-(c): "
        f"{per_area} episode(s) per area of the paper's scene, {layouts} held-out layouts per set, as "
        "table-generalisation, whose cells these are.",
        f"Policies: {PLAIN} = {_portable(dirs[PLAIN])} (cubes orange, cones yellow, as every "
        f"layout draws them; '{tg.NOT_TRAINED}': make train-hl-randomised); {COLOURS} = "
        f"{_portable(dirs[COLOURS])}, the same pipeline on the same layouts with every "
        f"obstacle in a random colour (any hue and saturation, value {OBSTACLE_VALUE[0]:g}-{OBSTACLE_VALUE[1]:g}), from "
        "its own demos and a trunk "
        f"pretrained on their imagery ('{tg.NOT_TRAINED}': make train-hl-randomised ARGS=--colours); {COLOURS_PLUS} = "
        f"{_portable(dirs.get(COLOURS_PLUS))}, the twin's pipeline with the paper's scene "
        f"(as it is) in {TRAINING_SCENE_SHARE:.0%} of its RLPD episodes, to its seen areas, and the paper's demos "
        f"beside its own ('{tg.NOT_TRAINED}': make train-hl-randomised ARGS=\"--colours --plus-training\"); "
        f"{COLOURS_PLUS_RECOLOURED} = {_portable(dirs.get(COLOURS_PLUS_RECOLOURED))}, "
        "the same mixture with the paper's scene in a new random colour per obstacle each episode, and the paper's "
        f"demos recorded so, one draw each ('{tg.NOT_TRAINED}': make train-hl-randomised ARGS=\"--colours "
        f"--plus-training --recoloured-training\"); {COLOURS_GAPS} = {_portable(dirs.get(COLOURS_GAPS))}, the first "
        "twin's pipeline on its layouts with a third goal area in the gap between two obstacles, as the paper's near "
        f"areas lie, from demos of its own and the first twin's trunk ('{tg.NOT_TRAINED}': make train-hl-randomised "
        f"ARGS=\"--colours --gaps\"). The {PLAIN} policy and the first and fourth twins never met the capsule, so "
        "(c) is a new shape for them; the second and third twins flew past it in the paper's scene (grey-blue, or "
        "repainted), never to the areas behind it. Unmarked rows: RLPD seed 0, the shipped policies"
        + ("; seed rows: the same pipeline with another RLPD seed, on the same demos and trunk (make "
           "train-hl-randomised ARGS=\"[--colours [--gaps | --plus-training [--recoloured-training]]] --seed K\"): "
           + ", ".join(f"{name} = {paths.portable(folder)}" for name, folder in seeds.items()) if seeds else "")
        + ".",
        "All evaluated by this code on one machine (table-generalisation's records come from another CPU and "
        "agree with these only statistically).",
    ]


def _portable(folder: Path | None) -> str | None:
    return folder and paths.portable(folder)


def check_protocol(per_area: Any, layouts: Any) -> None:
    tg.check_protocol(per_area, layouts)


def run(workers: int | None = None, episodes_per_area: int | None = None, layouts: int | None = None,
        fresh: bool = False) -> dict[str, Any]:
    """Evaluate the policies (those trained), write the table and, at paper scale, the records."""
    parallel.check_workers(workers)
    per_area = by_scale(smoke=1, paper=20) if episodes_per_area is None else episodes_per_area
    n_layouts = by_scale(smoke=1, paper=100) if layouts is None else layouts
    check_protocol(per_area, n_layouts)
    dirs = policy_dirs()
    if all(folder is None for folder in dirs.values()):
        raise SystemExit(f"{STEM}: no policy is trained: make train-hl-randomised (ARGS=--colours for the twin)")
    specs = episodes(per_area, n_layouts)
    protocol = {**tg.protocol_of(per_area, n_layouts), "sets": list(specs), "orange_scene": scenario_of(ORANGE),
                "random_colours_scene": scenario_of(RANDOM_COLOURS)}
    committed = None if fresh else results.read(results.TABLE_COLOURS)
    store = tg.Checkpoint(protocol, path=paths.build_dir() / f"{STEM}_checkpoint_{scale()}.jsonl", fresh=fresh,
                          code=tg.code_key(STEM), committed=committed)
    by_policy = {name: None if folder is None else evaluate(folder, specs, workers, store)
                 for name, folder in dirs.items()}
    raw = {"protocol": protocol, "fingerprint": store.fingerprint,
           "policies": {name: folder and paths.portable(folder) for name, folder in dirs.items()},
           "policy_keys": {name: tg.policy_key(folder) for name, folder in dirs.items() if folder},
           "records": [{**r, "policy": p} for p, recs in by_policy.items() for r in (recs or [])]}
    results_path = None if is_smoke() else results.write(results.TABLE_COLOURS, raw, default=str)
    return {"table": write(raw), "records": results_path, "raw": raw}


def by_policy_of(raw: Mapping[str, Any]) -> dict[str, list[dict] | None]:
    """A results file's records by policy (a policy without records: None, 'not trained')."""
    out: dict[str, list[dict] | None] = {name: None for name in raw["policies"]}
    for policy, records in generalisation_seeds.records_by_policy(raw).items():
        out[policy] = records
    return out


def rows_from(raw: Mapping[str, Any]) -> list[list[Any]]:
    """The table's rows from a results file's records."""
    return rows(by_policy_of(raw))


def seeds_layout() -> generalisation_seeds.Layout:
    """The policies over their RLPD seeds on the benchmark's rows (the diagnostic's left out)."""
    base = tg.seeds_layout()
    return dataclasses.replace(base, variants=tuple(POLICIES), layout_sets=SETS[1:])


def seeds_rows(by_policy: Mapping[str, list[dict] | None]) -> list[list[Any]]:
    """Issue 16's targets over each policy's RLPD seeds (empty: none has two seeds)."""
    benchmark = {name: None if records is None else [r for r in records if r["set"] not in DIAGNOSTICS]
                 for name, records in by_policy.items()}
    return generalisation_seeds.rows(benchmark, seeds_layout())


def write(raw: Mapping[str, Any]) -> dict[str, Path]:
    """The table (and, with two seeds of a policy, the one over seeds) from a results file's records
    (``make figures`` redraws them without an episode)."""
    protocol = raw["protocol"]
    dirs = {name: None if folder is None else Path(folder) for name, folder in raw["policies"].items()}
    by_policy = by_policy_of(raw)
    table_rows = rows(by_policy)
    print(tables.to_markdown(HEADER, table_rows))
    written = tables.write_table(STEM, HEADER, table_rows, caption="Shape or colour? The randomised policy and its "
                                 "colour-randomised twins", notes=notes(protocol["episodes_per_area"],
                                                                       protocol["layouts"], dirs))
    over_seeds = seeds_rows(by_policy)
    if over_seeds:
        written.update({f"seeds_{k}": v for k, v in tables.write_table(
            SEEDS_STEM, generalisation_seeds.HEADER, over_seeds,
            caption="Shape or colour over RLPD seeds: issue 16's targets",
            notes=["Per seed: successes / episodes of the row above for that seed, in %; (a) seen (3 areas): the "
                   "three seen areas together. Target: issue 16's for a randomised policy (>= 59/60 seen, >= 18/20 "
                   "on every unseen and occluded area of the paper's scene, >= 85 % on (b), >= 75 % on (c)); the "
                   "last rows: the share of the targets each seed meets.",
                   "IQM: interquartile mean, shown with >= 5 seeds. 95 % interval: stratified bootstrap over seeds "
                   "(Agarwal et al. 2021; 2000 resamples, fixed RNG seed), of the IQM where shown, else of the "
                   "mean."]).items()})
    return written


def from_results() -> dict[str, Path] | str:
    """The table from the shipped records, or why not."""
    raw = results.read(results.TABLE_COLOURS)
    if raw is None:
        return f"skipped: no data/results/{results.TABLE_COLOURS} (run make table-colours)"
    return write(raw)


def capsule_views(start_pose: Sequence[float] = (3.0, -2.0, 2.0, -0.5)) -> Any:
    """The HL camera (84 x 84, training fog) from ``start_pose``, on the way to the areas behind the
    capsule, in the paper's scene and in the diagnostic's (the random colours of reset seed 0) side by
    side: what the policies see change."""
    import numpy as np

    from paper_repro.config import HighLevelEnvConfig
    from paper_repro.envs.high_level import HighLevelEnv

    views = []
    for scene in (tg.SETS["paper_scene"][0], *(s.name for s in DIAGNOSTICS.values())):
        env = HighLevelEnv(HighLevelEnvConfig(scenario=scene), controller="pd")
        try:
            obs, _ = env.reset(seed=0, options={"start_pose": list(start_pose)})
            views.append(obs["camera"])
        finally:
            env.close()
    gap = np.full_like(views[0][:, :4], 255)
    return np.concatenate([part for view in views for part in (gap, view)][1:], axis=1)
