"""``table-generalisation``: the paper's HL policy and the randomised ones on scenes they did not train on.

Beyond the paper, whose generalisation "is currently tied to the diversity of the training data".
The policies (the paper's, ``data/checkpoints/hl_rlpd``; the one trained on randomised layouts,
``data/checkpoints/hl_rlpd_randomised``, ``make train-hl-randomised``; the one trained on randomised
layouts with the paper's scene mixed in, ``data/checkpoints/hl_rlpd_randomised_plus_training``,
``make train-hl-randomised ARGS=--plus-training``; the one trained on layouts of boxes and cones,
``data/checkpoints/hl_rlpd_randomised_boxes``, ``ARGS=--boxes``; the one trained on the training
layouts of (c)'s family, ``data/checkpoints/hl_rlpd_randomised_capsule``, ``ARGS=--capsule``; a missing
one is a row saying "not trained") fly,
in the training conditions (fog 0.03, no noise):

  (a) the paper's scene: its three seen and three unseen areas, and the occluded variants of
      behind the cube and behind the cylinder (``scenario.OCCLUDED_AREAS``), 20 episodes each;
  (b) 100 held-out layouts of cubes and cones (seeds from ``scenario.HELD_OUT_LAYOUT_SEED``);
  (c) 100 held-out layouts that also hold the lying capsule, a shape no layout of cubes and cones
      holds (the paper's scene has one: the paper's policy and the plus-training one have seen it;
      the capsule policy trained on this family's training seeds);
  (d) 100 held-out dense layouts, 6-8 cubes and cones instead of 3-5 (``random_layout(dense=True)``,
      a layout family no policy trained on): beyond the issue's sets, because on (b) a policy
      trained on one layout does as well as one trained on unlimited layouts, so (b) cannot show
      what layout diversity buys;

in (b)-(d) one episode per layout, to its areas in turn (in (c) the first area is behind the
capsule). Cells: successes with 95 % Wilson intervals, collisions, and the mean over successful
episodes of the path flown over the RRT* path to the same goal (the paper's 1 m map). The curve:
held-out success on (b) and on (d) against the number of distinct training layouts, for every
``hl_rlpd_randomised_<N>`` policy that exists (``make train-hl-randomised LAYOUTS=N``). About nine
minutes per policy at paper scale on two cores, so every finished episode is checkpointed in
``build/`` (keyed by the protocol, the code an episode imports and the machine's numerics
(``code_key``), the shipped LL and each policy's files): a killed run resumes where it stopped,
and the checkpoint stays, so a rerun evaluates only the policies whose files changed (a newly
trained one, say) and ``--fresh`` evaluates every one again. The results file carries the same
keys, so a fresh clone, with no ``build/``, reuses the committed records in the same way on a
machine of the same numerics. Writes

  figures/table_generalisation.md|csv|tex      the table
  figures/table_seeds_generalisation.md|csv|tex  each variant's RLPD seeds side by side (generalisation_seeds)
  figures/generalisation_curve.png             the curve
  figures/generalisation_cylinder_paths.png    every policy's paths behind the cylinder (figure_generalisation_paths)
  data/results/table_generalisation.json       the per-episode records and their keys (paper scale only)
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from paper_repro import atomic, paths
from paper_repro.config import by_scale, is_smoke, scale
from paper_repro.experiments import generalisation_seeds, parallel, results
from paper_repro.report import tables
from paper_repro.scenario import (BOX_HEIGHT, BOX_LENGTH, BOX_WIDTH, HELD_OUT_LAYOUT_SEED, LAYOUT_GOAL_AREAS,
                                  OCCLUDED_AREAS, TRAINING_SCENE_SHARE, get_scenario, randomised_scenes)

STEM = "table_generalisation"
HEADER = ["Set / area", "Policy", "Successes", "Collisions", "Path / RRT*", "Course vs subgoal (deg)"]
CURVE = "generalisation_curve.png"
SEED = 90_000  # reset seeds: apart from training's and the other tables'
PAPER_SCENE_AREAS = ("near_cube", "behind_cone", "near_cylinder", "behind_cube", "far_behind_cone",
                     "behind_cylinder") + tuple(a.name for a in OCCLUDED_AREAS)
SETS = {  # set -> (env scenario, label)
    "paper_scene": ("training_occluded", "(a) paper's scene"),
    "held_out": ("randomised", "(b) held-out layouts"),
    "held_out_capsule": ("randomised_capsule", "(c) held-out layouts + capsule"),
    "held_out_dense": ("randomised_dense", "(d) held-out dense layouts"),
}
LAYOUT_SETS = {"held_out": 100_000, "held_out_capsule": 200_000, "held_out_dense": 300_000}  # reset-seed offsets
CURVE_SETS = ("held_out", "held_out_dense")  # the curve's series
CURVE_LAYOUTS = (1, 16, 0)  # training layouts of the curve's policies (0: unlimited)
UNLIMITED_X = 6.0  # log10 position of "unlimited" on the curve: 10^6 training layout seeds
NOT_TRAINED = "not trained"


@dataclasses.dataclass(frozen=True)
class Episode:
    """One benchmark episode: its set, goal area, index, reset seed and layout (None: the paper's scene)."""

    set: str
    goal_area: str
    index: int
    seed: int
    layout_seed: int | None = None


def episodes(per_area: int, layouts: int) -> dict[str, list[Episode]]:
    """The benchmark's episodes per set: ``per_area`` to each area of the paper's scene, one to each of
    ``layouts`` held-out layouts per layout set (their areas in turn)."""
    out = {"paper_scene": [Episode("paper_scene", area, i, SEED + 1000 * a + i)
                           for a, area in enumerate(PAPER_SCENE_AREAS) for i in range(per_area)]}
    for name, offset in LAYOUT_SETS.items():
        out[name] = [Episode(name, LAYOUT_GOAL_AREAS[k % len(LAYOUT_GOAL_AREAS)], k, SEED + offset + k,
                             HELD_OUT_LAYOUT_SEED + k) for k in range(layouts)]
    return out


PLUS_TRAINING = "randomised + paper scene"  # the policy trained on layouts with the paper's scene mixed in
BOXES = "randomised boxes + cones"  # the policy trained on layouts of boxes (stretched cubes) and cones
CAPSULES = "randomised + capsule"  # the policy trained on the training layouts of (c)'s family
VARIANTS = {"randomised": {}, PLUS_TRAINING: {"plus_training": True}, BOXES: {"boxes": True},
            CAPSULES: {"capsule": True}}  # randomised_hl's flags


def policy_dirs() -> dict[str, Path | None]:
    """The table's policies: their folders (None: not trained), each randomised one followed by its
    other RLPD seeds that exist (``seed_label``)."""
    from paper_repro.agents.high_level import policy as policy_lib
    from paper_repro.experiments import randomised_hl

    paper = next((d for d in (policy_lib.output_dir(), policy_lib.shipped_dir()) if (d / "policy.npz").exists()), None)
    out: dict[str, Path | None] = {"paper": paper}
    for name, flags in VARIANTS.items():  # each with its other RLPD seeds
        folder = randomised_hl.shipped_dir(0, **flags)
        out[name] = folder if (folder / "policy.npz").exists() else None
        out.update({seed_label(name, k): other for k, other in randomised_hl.other_seeds(0, **flags).items()})
    return out


SEED_MARK = ", seed "  # in a row name: another RLPD seed of the policy named before it


def seed_label(policy: str, seed: int) -> str:
    """A policy's row name for RLPD seed ``seed`` (``make train-hl-randomised ARGS="--seed K"``)."""
    return f"{policy}{SEED_MARK}{seed}"


def curve_label(layouts: int) -> str:
    """A curve policy's name in the results file (its records are ``curve_records``)."""
    return f"curve {layouts or 'unlimited'}"


def curve_dirs() -> dict[int, Path]:
    """Every trained policy of the curve: {training layouts (0: unlimited): folder}."""
    from paper_repro.experiments import randomised_hl

    return {n: randomised_hl.shipped_dir(n) for n in CURVE_LAYOUTS
            if (randomised_hl.shipped_dir(n) / "policy.npz").exists()}


def policy_frame(folder: Path) -> str:
    """The subgoal frame a policy was trained in (``HLPolicy.subgoal_reference``), from its header."""
    from paper_repro.agents.high_level import checkpoint

    header, _ = checkpoint.load_policy_arrays(folder / checkpoint.POLICY_FILE)
    return str(header.get("subgoal_reference", "pose"))


class Worker:
    """One worker's HL policy and HL env on one set's scenes (built once, reused)."""

    def __init__(self, policy: str, scenario: str):
        from paper_repro.agents.high_level import evaluate, policy as policy_lib
        from paper_repro.config import HighLevelEnvConfig

        self.policy = policy_lib.load_policy(policy)
        self.env = evaluate.make_env(env_config=self.policy.env_config(HighLevelEnvConfig(scenario=scenario)))

    def close(self) -> None:
        self.env.close()


def rrt_length(scene, goal: Sequence[float]) -> float | None:
    """The RRT* path length from the scene's start to ``goal`` on the paper's 1 m map (None: no path)."""
    from paper_repro.config import RRTStarConfig
    from paper_repro.planning import rrt_star
    from paper_repro.planning.map2d import ObstacleMap, PlanningError

    config = RRTStarConfig()
    try:
        obstacle_map = ObstacleMap.from_scenario(scene, inflate=config.inflate, margin=config.bounds_margin)
        return float(rrt_star.plan(obstacle_map, scene.start_position, goal, config).length)
    except PlanningError:
        return None


class CommandLog:
    """A policy that remembers, for each HL step, the subgoal frame and position it acted from and its
    subgoal (``act(obs, info)`` as the evaluators call it)."""

    def __init__(self, policy: Any):
        self.policy = policy
        self.steps: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []  # (frame, position xy, subgoal)

    def reset(self, *args: Any) -> None:
        self.steps.clear()
        if hasattr(self.policy, "reset"):
            self.policy.reset(*args)

    def act(self, observation: Mapping[str, np.ndarray], info: Mapping[str, Any]) -> np.ndarray:
        action = self.policy.act(observation, info)
        self.steps.append((np.asarray(info["subgoal_frame"], float), np.asarray(info["pose"][:2], float),
                           np.asarray(action, float)))
        return action


MIN_COMMAND_M, MIN_MOVE_M = 0.5, 0.1  # a subgoal shorter, or a step's flight shorter, has no direction to compare


def course_error_deg(steps: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray]], final_xy: Sequence[float]) -> float | None:
    """Mean absolute angle (deg) between the horizontal course flown in each HL step and the horizontal
    direction of that step's subgoal: how closely the LL goes where the HL points, which tells a
    failure of the HL's choice from one of its execution. Steps whose subgoal lies under
    ``MIN_COMMAND_M`` away, or whose flight is under ``MIN_MOVE_M``, are left out (None: no step left)."""
    from paper_repro.geometry import wrap_angle

    ends = [position for _, position, _ in steps[1:]] + [np.asarray(final_xy, float)[:2]]
    errors = []
    for (frame, start, subgoal), end in zip(steps, ends):
        moved = end - start
        if np.hypot(subgoal[0], subgoal[1]) < MIN_COMMAND_M or np.hypot(*moved) < MIN_MOVE_M:
            continue
        commanded = frame[5] + np.arctan2(subgoal[1], subgoal[0])
        errors.append(abs(wrap_angle(np.arctan2(moved[1], moved[0]) - commanded)))
    return float(np.degrees(np.mean(errors))) if errors else None


def run_one(worker: Worker, spec: Episode) -> dict[str, Any]:
    """One episode and its RRT* reference: a JSON-able record."""
    from paper_repro.agents.high_level import evaluate

    log = CommandLog(worker.policy)
    outcome = evaluate.run_episode(worker.env, log, spec.goal_area, spec.seed, layout_seed=spec.layout_seed)
    scene = worker.env.scenario
    reference = rrt_length(scene, outcome["goal"])
    ratio = outcome["path_length"] / reference if outcome["success"] and reference else None
    return {**dataclasses.asdict(spec), **outcome, "scene": scene.name, "rrt_length": reference,
            "length_over_rrt": ratio, "course_error_deg": course_error_deg(log.steps, outcome["path"][-1])}


def policy_key(folder: Path) -> str:
    """A short hash of a policy folder's files (its manifest when it has one), so a checkpoint's
    records are reused only for the same weights."""
    from paper_repro.manifest import MANIFEST, sha256

    folder = Path(folder)
    files = [folder / MANIFEST] if (folder / MANIFEST).exists() else sorted(p for p in folder.rglob("*") if p.is_file())
    return hashlib.sha256("".join(sha256(f) for f in files).encode()).hexdigest()[:16]


def episode_key(spec: Episode | Mapping[str, Any]) -> str:
    """An episode's key in the checkpoint, of its spec or of its record (which holds the spec's fields)."""
    fields = dataclasses.asdict(spec) if isinstance(spec, Episode) else spec
    return f"{fields['set']}/{fields['goal_area']}/{fields['index']}"


def code_key(module: str = STEM) -> str:
    """A short hash of ``experiments/<module>.py``'s sources (default: this table's; its import closure,
    ``paper_repro.sources``), the machine's numerics (``info.numerics``: versions, CPU vector flags)
    and the shipped LL policy: what besides the protocol and the HL policy decides an episode, so records are reused only by
    the code, machine and LL that made them (another machine's records agree only statistically)."""
    from paper_repro import info, sources
    from paper_repro.control import learned

    digest = hashlib.sha256(sources.digest(paths.PACKAGE_DIR / "experiments" / f"{module}.py").encode())
    digest.update(json.dumps(info.numerics(), sort_keys=True).encode())
    ll = learned.shipped_checkpoint_dir()
    digest.update((policy_key(ll) if ll.is_dir() else "no LL").encode())
    return digest.hexdigest()[:16]


class Checkpoint:
    """Finished episodes per policy in ``build/``, one JSON line appended as each ends (a kill loses at
    most the line being written, which a resume skips), reused only under the same protocol and code
    (the first line's ``fingerprint``) and, per policy, for the same files (``policy_key``); ``fresh``
    starts it over. It stays after the table is written, so a rerun evaluates only changed policies.

    ``committed``, the table's results file (``data/results``, committed with the table), adds the
    episodes it records under the same fingerprint and policy keys: a fresh clone, which has no
    ``build/``, then evaluates only the policies that are new or changed since the table was made."""

    def __init__(self, protocol: Mapping[str, Any], path: Path | None = None, fresh: bool = False, code: str = "",
                 committed: Mapping[str, Any] | None = None):
        self.path = path or paths.build_dir() / f"{STEM}_checkpoint_{scale()}.jsonl"
        keyed = {"protocol": protocol, "code": code}
        self.fingerprint = hashlib.sha256(json.dumps(keyed, sort_keys=True, default=str).encode()).hexdigest()[:16]
        self.records: dict[str, dict[str, dict]] = {}
        text = self.path.read_text() if self.path.exists() and not fresh else ""
        lines = text.splitlines()
        if lines and _parsed(lines[0]).get("fingerprint") == self.fingerprint:
            for line in lines[1:]:
                entry = _parsed(line)
                if "record" in entry:
                    self.done(entry["policy"])[entry["episode"]] = entry["record"]
            if not text.endswith("\n"):  # end the cut line, so the next record starts a line of its own
                with open(self.path, "a") as handle:
                    handle.write("\n")
        else:  # none yet, another protocol's or code's, or fresh: start over
            atomic.write_json(self.path, {"fingerprint": self.fingerprint})
        if committed and not fresh and committed.get("fingerprint") == self.fingerprint:
            self._add_committed(committed)

    def _add_committed(self, committed: Mapping[str, Any]) -> None:
        """The results file's records, by their policy's key (those of a policy without one are skipped)."""
        keys = committed.get("policy_keys") or {}
        for record in [*committed.get("records", []), *committed.get("curve_records", [])]:
            key = keys.get(record.get("policy"))
            if key:
                episode = {k: v for k, v in record.items() if k != "policy"}
                self.done(key).setdefault(episode_key(episode), episode)

    def done(self, policy: str) -> dict[str, dict]:
        """The finished episodes of one policy (by ``policy_key``): {episode key: record}."""
        return self.records.setdefault(policy, {})

    def add(self, policy: str, episode: str, record: dict) -> None:
        self.done(policy)[episode] = record
        with open(self.path, "a") as handle:
            handle.write(json.dumps({"policy": policy, "episode": episode, "record": record}) + "\n")
            handle.flush()
            os.fsync(handle.fileno())


def _parsed(line: str) -> dict:
    try:
        value = json.loads(line)
    except json.JSONDecodeError:  # the line a kill cut short
        return {}
    return value if isinstance(value, dict) else {}


def evaluate_policy(folder: Path, specs: Mapping[str, Sequence[Episode]], workers: int | None = 1,
                    store: Checkpoint | None = None) -> list[dict]:
    """``folder``'s policy on every set's episodes (``workers`` processes; the same records for any),
    in spec order; with ``store``, episodes it holds are reused and each new one is saved to it."""
    key = policy_key(folder)
    done = store.done(key) if store else {}
    if done:
        print(f"table-generalisation: reusing {len(done)} finished episodes of {paths.portable(folder)} from "
              f"{store.path} (--fresh evaluates them again)")
    for name, chosen in specs.items():
        todo = [spec for spec in chosen if episode_key(spec) not in done]

        def keep(index: int, record: dict, todo=todo) -> None:
            if store:
                store.add(key, episode_key(todo[index]), record)
            else:
                done[episode_key(todo[index])] = record

        if todo:
            parallel.run_episodes(run_one, todo, Worker, (str(folder), SETS[name][0]), workers=workers,
                                  desc=f"generalisation {name}", on_result=keep,
                                  name=lambda s: f"{s.set} {s.goal_area} #{s.index} (seed {s.seed})")
    return [done[episode_key(spec)] for chosen in specs.values() for spec in chosen]


def summary(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Successes, episodes, collisions and the mean path over RRT* of a group of records."""
    ratios = [r["length_over_rrt"] for r in records if r.get("length_over_rrt") is not None]
    courses = [r["course_error_deg"] for r in records if r.get("course_error_deg") is not None]
    return {"successes": sum(bool(r["success"]) for r in records), "episodes": len(records),
            "collisions": sum(bool(r["collision"]) for r in records),
            "length_over_rrt": float(np.mean(ratios)) if ratios else None,
            "course_error_deg": float(np.mean(courses)) if courses else None}


def groups(records: Sequence[Mapping[str, Any]]) -> dict[str, list[Mapping[str, Any]]]:
    """Records by row: each area of the paper's scene, then each layout set."""
    out: dict[str, list[Mapping[str, Any]]] = {}
    for r in records:
        out.setdefault(r["goal_area"] if r["set"] == "paper_scene" else r["set"], []).append(r)
    return out


def row_label(key: str) -> str:
    if key in SETS:
        return SETS[key][1]
    area = get_scenario("training_occluded").goal_area(key)
    kind = "occluded" if area in OCCLUDED_AREAS else "seen" if area.seen else "unseen"
    return f"(a) {key} ({kind})"


def rows(by_policy: Mapping[str, list[dict] | None]) -> list[list[Any]]:
    """Table rows: set/area, policy, successes (95 % CI), collisions, path / RRT*."""
    from paper_repro.experiments.table_tests import cell

    keys = list(PAPER_SCENE_AREAS) + list(LAYOUT_SETS)
    out = []
    for key in keys:
        for policy, records in by_policy.items():
            if records is None:
                out.append([row_label(key), policy, NOT_TRAINED, None, None, None])
                continue
            chosen = groups(records).get(key, [])
            if not chosen:
                continue
            s = summary(chosen)
            out.append([row_label(key), policy, cell(s["successes"], s["episodes"]), s["collisions"],
                        None if s["length_over_rrt"] is None else round(s["length_over_rrt"], 3),
                        None if s["course_error_deg"] is None else round(s["course_error_deg"], 1)])
    return out


def curve_points(curve: Mapping[int, Sequence[Mapping[str, Any]]], set_name: str = "held_out") -> list[dict[str, Any]]:
    """{layouts, x (log10), successes, episodes, rate, Wilson interval} per curve policy on one layout
    set, sorted by x."""
    from paper_repro.report.stats import wilson_interval

    points = []
    for n, records in curve.items():
        s = summary([r for r in records if r["set"] == set_name])
        if not s["episodes"]:
            continue
        low, high = wilson_interval(s["successes"], s["episodes"])
        points.append({"layouts": n, "x": UNLIMITED_X if n == 0 else math.log10(n), "successes": s["successes"],
                       "episodes": s["episodes"], "rate": s["successes"] / s["episodes"], "low": low, "high": high})
    return sorted(points, key=lambda p: p["x"])


CURVE_COLORS = {"held_out": (200, 90, 30), "held_out_dense": (40, 130, 40)}  # BGR, per layout set


def curve_image(points: Mapping[str, Sequence[Mapping[str, Any]]]) -> np.ndarray:
    """Held-out success (with its 95 % interval) against log10 of the training layouts (OpenCV), one
    series per layout set: ``points`` is {set: curve_points(curve, set)}."""
    from paper_repro.report import plots

    by_set = {name: chosen for name, chosen in points.items() if chosen}
    if not by_set:
        image = plots.canvas(640, 360)
        plots.put_text(image, "no hl_rlpd_randomised_<N> policy trained yet: make train-hl-randomised LAYOUTS=N",
                       (20, 180))
        return image
    series = []
    for name, chosen in by_set.items():
        xs, color, label = [p["x"] for p in chosen], CURVE_COLORS.get(name, (0, 0, 0)), SETS[name][1]
        series += [plots.Series(xs, [p["rate"] for p in chosen], label, color=color),
                   plots.Series(xs, [p["low"] for p in chosen], f"{label.split()[0]} 95 % interval", color=color,
                                markers=False, dashed=True),
                   plots.Series(xs, [p["high"] for p in chosen], "", color=color, markers=False, dashed=True)]
    return plots.line_plot(series, title="Held-out layouts: success vs training layouts",
                           xlabel=f"log10 training layouts (unlimited at {UNLIMITED_X:g})", ylabel="success rate",
                           xlim=(-0.3, UNLIMITED_X + 0.3), ylim=(0.0, 1.05))


def protocol_of(per_area: int, layouts: int) -> dict[str, Any]:
    """What the records depend on besides the policy (the checkpoint's key, the results' header)."""
    return {"seed": SEED, "episodes_per_area": per_area, "layouts": layouts, "held_out_seed": HELD_OUT_LAYOUT_SEED,
            "areas": PAPER_SCENE_AREAS, "layout_sets": LAYOUT_SETS, "fog_density": 0.03, "noise": "none"}


def run(workers: int | None = None, episodes_per_area: int | None = None, layouts: int | None = None,
        fresh: bool = False) -> dict[str, Any]:
    """Evaluate the policies (and the curve's), write the table and the curve (and, at paper scale,
    the records). ``episodes_per_area`` / ``layouts``: smaller protocols (default: the scale's);
    ``fresh``: evaluate every policy again instead of reusing the checkpoint's episodes."""
    from paper_repro import info
    from paper_repro.report.images import save_png

    parallel.check_workers(workers)
    per_area = by_scale(smoke=1, paper=20) if episodes_per_area is None else episodes_per_area
    n_layouts = by_scale(smoke=2, paper=100) if layouts is None else layouts
    check_protocol(per_area, n_layouts)
    specs = episodes(per_area, n_layouts)
    for name in LAYOUT_SETS:  # every layout drawable, up front
        scenes = randomised_scenes(SETS[name][0])
        for spec in specs[name]:
            scenes.layout(spec.layout_seed)
    protocol = protocol_of(per_area, n_layouts)
    store = Checkpoint(protocol, fresh=fresh, code=code_key(),
                       committed=None if fresh else results.read(results.TABLE_GENERALISATION))
    dirs = policy_dirs()
    by_policy = {name: None if folder is None else evaluate_policy(folder, specs, workers, store)
                 for name, folder in dirs.items()}
    curve: dict[int, list[dict]] = {}
    for n, folder in curve_dirs().items():
        if n == 0 and by_policy["randomised"] is not None:
            curve[n] = by_policy["randomised"]
        else:
            curve[n] = evaluate_policy(folder, {name: specs[name] for name in CURVE_SETS}, workers, store)
    points = {name: curve_points(curve, name) for name in CURVE_SETS}
    frames = {name: policy_frame(folder) for name, folder in dirs.items() if folder is not None}
    seed_rows = {name: folder for name, folder in dirs.items() if SEED_MARK in name}
    frames.update({curve_label(n): policy_frame(folder) for n, folder in curve_dirs().items()})
    notes = [f"{per_area} episode(s) per area of the paper's scene (with the occluded variants), {n_layouts} held-out "
             f"layouts per layout set (seeds from {HELD_OUT_LAYOUT_SEED}; training uses seeds below it), one episode "
             "each; training conditions (fog 0.03, no noise). (d): 6-8 cubes and cones per layout instead of 3-5, a "
             "family no policy trained on (beyond the issue's sets).",
             "Cells: successes/episodes (95 % Wilson interval); collisions; path flown / RRT* path to the same goal "
             "(paper's 1 m map), mean over successful episodes (a flight ends within 1.9 m of its goal and RRT* keeps "
             "1 m from every footprint, so a ratio below 1 happens); course vs subgoal: the angle between the course "
             f"flown in each HL step and its subgoal's direction, mean over an episode's steps (subgoals >= {MIN_COMMAND_M} m), "
             "averaged over episodes: small where the LL goes where the HL points.",
             f"Policies: paper = {dirs['paper'] and paths.portable(dirs['paper'])}; randomised = "
             f"{dirs['randomised'] and paths.portable(dirs['randomised'])} ('{NOT_TRAINED}': make train-hl-randomised); "
             f"{PLUS_TRAINING} = {dirs[PLUS_TRAINING] and paths.portable(dirs[PLUS_TRAINING])}, trained on the same "
             f"layouts with the paper's scene in {TRAINING_SCENE_SHARE:.0%} of its episodes, to the seen areas, and "
             "the paper's demos beside the layouts' ('not trained': make train-hl-randomised ARGS=--plus-training). "
             f"{BOXES} = {dirs[BOXES] and paths.portable(dirs[BOXES])}, trained on layouts whose cubes are boxes "
             f"{BOX_LENGTH[0]:g}-{BOX_LENGTH[1]:g} m long, {BOX_WIDTH[0]:g}-{BOX_WIDTH[1]:g} m wide and "
             f"{BOX_HEIGHT[0]:g}-{BOX_HEIGHT[1]:g} m tall, from the randomised policy's trunk ('{NOT_TRAINED}': "
             "make train-hl-randomised ARGS=--boxes). "
             f"{CAPSULES} = {dirs[CAPSULES] and paths.portable(dirs[CAPSULES])}, trained on the training layouts "
             "of (c)'s family (one obstacle the lying capsule, a goal area behind it), from the same trunk "
             f"('{NOT_TRAINED}': make train-hl-randomised ARGS=--capsule). "
             "The paper's scene holds the lying capsule, so in (c) the paper's policy and the plus-training one "
             f"have met it before, and (c) is {CAPSULES}'s own family (held-out seeds): a new shape for the others "
             "only.",
             *([f"Seed rows: the same pipeline again with another RLPD seed (initialisation, batch sampling, acting), "
                f"on the same demos, trunk and budget (make train-hl-randomised ARGS=\"--seed K\"): "
                + ", ".join(f"{name} = {paths.portable(folder)}" for name, folder in seed_rows.items())
                + ". The unmarked rows are seed 0, the shipped policies."] if seed_rows else []),
             "Subgoal frames the policies were trained in (each flies in its own): "
             + ", ".join(f"{name} {frame}" for name, frame in frames.items()) + "."]
    written = tables.write_table(STEM, HEADER,
                                 rows(by_policy),
                                 caption="HL generalisation: the paper's policy and the randomised ones", notes=notes)
    figure = save_png(curve_image(points), paths.figures_dir() / CURVE)
    curve_folders = {curve_label(n): folder for n, folder in curve_dirs().items() if n}
    raw = {"protocol": protocol, "fingerprint": store.fingerprint, "numerics": info.numerics(),
           "policies": {k: v and paths.portable(v) for k, v in dirs.items()},
           "policy_keys": {name: policy_key(folder) for name, folder in {**dirs, **curve_folders}.items() if folder},
           "records": [{**r, "policy": p} for p, recs in by_policy.items() for r in (recs or [])],
           "curve_records": [{**r, "policy": curve_label(n)} for n, recs in curve.items() if n for r in recs],
           "curve": points["held_out"], "curve_dense": points["held_out_dense"], "frames": frames}
    cylinder = save_cylinder_paths(raw)
    over_seeds = generalisation_seeds.write(by_policy, seeds_layout())
    results_path = None if is_smoke() else results.write(results.TABLE_GENERALISATION, raw, default=str)
    print(tables.to_markdown(HEADER,
                             rows(by_policy)))
    return {"table": written, "figure": figure, "cylinder_figure": cylinder, "seeds_table": over_seeds,
            "records": results_path, "raw": raw, "curves": points}


def check_protocol(per_area: Any, n_layouts: Any) -> None:
    for name, value in (("episodes_per_area", per_area), ("layouts", n_layouts)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{name} = {value!r} is not allowed: use a positive integer")


def preview(policies: Sequence[str] = ("paper", "randomised"), episodes_per_area: int = 1, layouts: int = 1,
            workers: int | None = 1) -> list[list[Any]]:
    """A few of the table's policies on a small protocol, measured now: the table's rows. Nothing is
    read from the checkpoint or written (a tutorial's look at the benchmark; ``run`` makes the table)."""
    parallel.check_workers(workers)
    check_protocol(episodes_per_area, layouts)
    dirs = policy_dirs()
    unknown = [name for name in policies if name not in dirs]
    if unknown:
        raise ValueError(f"policies {unknown} are not the table's; allowed: {', '.join(map(repr, dirs))}")
    specs = episodes(episodes_per_area, layouts)
    return rows({name: None if dirs[name] is None else evaluate_policy(dirs[name], specs, workers)
                 for name in policies})


def curves_of(raw: Mapping[str, Any]) -> dict[str, list[dict]]:
    """A results file's curve points, as ``curve_image`` takes them."""
    return {"held_out": raw.get("curve") or [], "held_out_dense": raw.get("curve_dense") or []}


def seeds_layout() -> generalisation_seeds.Layout:
    """This table's variants, rows and grouping, for the table over RLPD seeds."""
    unseen = [a for a in PAPER_SCENE_AREAS if not get_scenario("training_occluded").goal_area(a).seen]
    return generalisation_seeds.Layout(
        variants=tuple(VARIANTS), seed_mark=SEED_MARK, seen=[a for a in PAPER_SCENE_AREAS if a not in unseen],
        unseen=unseen, layout_sets=tuple(LAYOUT_SETS), label=row_label, group=groups)


def save_cylinder_paths(raw: Mapping[str, Any]) -> Path | None:
    """``figures/generalisation_cylinder_paths.png`` from the records (None: no episode behind the cylinder)."""
    from paper_repro.experiments import figure_generalisation_paths as figure
    from paper_repro.report.images import save_png

    picture = figure.image(raw)
    return None if picture is None else save_png(picture, paths.figures_dir() / figure.FIGURE_NAME)
