"""``table-tests``: the shipped HL policy to seen and unseen goal areas, beside the paper's table.

The paper's protocol (its Table "tests"): 20 episodes to each of the three training (seen)
goal areas, near the cube, behind the cone and near the cylinder, and 20 to each of three
areas further away that training never visited (behind the cube, far behind the cone,
behind the cylinder), in the training conditions (fog 0.03, no sensor noise). Writes

  figures/table_tests.md|csv|tex       successes per area with 95 % Wilson intervals, paper beside ours
  data/results/table_tests.json        the per-episode records behind the table (paths at 10 Hz)
  figures/trajectories_seen.png        top-down paths to the seen goal areas
  figures/trajectories_unseen.png      top-down paths to the unseen goal areas

``success_rows`` / ``write_success_table`` / ``trajectory_figure`` are generic over the
conditions, for the noise and fog tables.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from paper_repro import paths
from paper_repro.config import by_scale
from paper_repro.experiments import paper_numbers, parallel, results
from paper_repro.report import tables
from paper_repro.report.stats import wilson_interval
from paper_repro.scenario import TRAINING

STEM = "table_tests"
SEED = 70_000  # differs from training's evaluation seed: the table's goals never selected the policy
SEEN = ("near_cube", "behind_cone", "near_cylinder")
UNSEEN = ("behind_cube", "far_behind_cone", "behind_cylinder")
COLUMN = {"near_cube": "Near Cube", "behind_cone": "Behind Cone", "near_cylinder": "Near Cylinder",
          "behind_cube": "Near Cube", "far_behind_cone": "Behind Cone", "behind_cylinder": "Near Cylinder"}
SUCCESS_BGR, FAILURE_BGR, GOAL_BGR = (60, 160, 40), (40, 40, 220), (20, 20, 20)


def cell(successes: int, episodes: int) -> str:
    """``"19/20 (76-99 %)"``: a count with its 95 % Wilson score interval."""
    low, high = wilson_interval(int(successes), int(episodes))
    return f"{successes}/{episodes} ({100 * low:.0f}-{100 * high:.0f} %)"


def counts(records: Sequence[Any]) -> dict[str, tuple[int, int]]:
    """{goal area: (successes, episodes)} of evaluation records (objects or dicts)."""
    out: dict[str, list[int]] = {}
    for r in records:
        r = r if isinstance(r, Mapping) else r.as_dict()
        entry = out.setdefault(r["goal_area"], [0, 0])
        entry[0] += int(bool(r["success"]))
        entry[1] += 1
    return {k: (v[0], v[1]) for k, v in out.items()}


def success_rows(records: Sequence[Any], paper: Mapping[str, Mapping[str, tuple[int, int]]]) -> list[list[Any]]:
    """Rows (goals, source, Near Cube, Behind Cone, Near Cylinder) for seen and unseen, paper then ours."""
    ours = counts(records)
    rows = []
    for kind, areas in (("seen", SEEN), ("unseen", UNSEEN)):
        label = "Seen goals" if kind == "seen" else "Unseen goals"
        rows.append([label, "paper"] + [cell(*paper[kind][COLUMN[a]]) for a in areas])
        rows.append([label, "ours"] + [cell(*ours[a]) if a in ours else None for a in areas])
    return rows


def write_success_table(stem: str, records: Sequence[Any], paper: Mapping[str, Mapping[str, tuple[int, int]]],
                        caption: str, notes: Sequence[str] = ()) -> dict[str, Path]:
    header = ["Area type", "Source", *paper_numbers.AREAS]
    notes = [*notes, "Cells: successes/episodes (95 % Wilson score interval). Unseen columns: behind the cube, "
                     "far behind the cone, behind the cylinder (the paper's table labels them by the nearby obstacle)."]
    return tables.write_table(stem, header, success_rows(records, paper), caption=caption, notes=notes)


def trajectory_figure(records: Sequence[Any], areas: Sequence[str], title: str, path: Path) -> Path:
    """Top-down paths (green: success, red: failure), goals as black dots, over the scenario; saved."""
    from paper_repro.report.images import save_png

    return save_png(trajectory_image(records, areas, title), path)


def trajectory_image(records: Sequence[Any], areas: Sequence[str], title: str) -> np.ndarray:
    """The picture of :func:`trajectory_figure` as a BGR array (notebooks show it inline)."""
    from paper_repro.report.topdown import TopDown

    chosen = [r if isinstance(r, Mapping) else r.as_dict() for r in records]
    chosen = [r for r in chosen if r["goal_area"] in areas]
    points = np.concatenate([np.asarray(r["path"])[:, :2] for r in chosen]) if chosen else None
    unseen = any(not TRAINING.goal_area(a).seen for a in areas)
    canvas = TopDown.around(TRAINING, points=points, margin=1.5, pixels_per_metre=28.0, include_unseen=unseen)
    canvas.draw_grid(1.0).draw_scenario(TRAINING, include_unseen=unseen)
    for r in chosen:
        canvas.draw_polyline(np.asarray(r["path"]), SUCCESS_BGR if r["success"] else FAILURE_BGR, 1)
    for r in chosen:
        canvas.draw_point(r["goal"], GOAL_BGR, radius=3)
    successes = sum(bool(r["success"]) for r in chosen)
    canvas.draw_title(f"{title}: {successes}/{len(chosen)} reached")
    canvas.draw_legend([("success", SUCCESS_BGR), ("failure", FAILURE_BGR), ("goal", GOAL_BGR)]).draw_scale_bar(5.0)
    return canvas.image


@dataclasses.dataclass(frozen=True)
class HLEpisode:
    """One HL evaluation episode: the goal area, its index there, its reset seed, and the name of
    its rerun recording (None: not recorded)."""

    goal_area: str
    index: int
    seed: int
    recording: str | None = None


def hl_episodes(episodes: Mapping[str, int], seed: int = SEED, record: str | None = None) -> list[HLEpisode]:
    """Episode ``i`` of area number ``a`` (in SEEN + UNSEEN order) resets with ``seed + 1000 a + i``,
    as ``evaluate.evaluate`` seeds it: every condition meets the same goals. ``record``: a name
    prefix; the first episode of each area is then recorded."""
    order = SEEN + UNSEEN
    for area in episodes:
        TRAINING.goal_area(area)  # clear error for unknown names
    return [HLEpisode(area, i, seed + 1000 * order.index(area) + i, f"{record}_{area}" if record and i == 0 else None)
            for area, n in episodes.items() for i in range(n)]


class HLWorker:
    """One worker's HL policy (a policy folder; None: the shipped one) and HL env in the given
    conditions (built once, reused): fog, a noise preset, a water current (m/s, world frame;
    None: still water) and a vehicle preset (None: the default, with its LL policy)."""

    def __init__(self, fog_density: float | None, noise: str | None,
                 current: tuple[float, float, float] | None = None, policy: str | None = None,
                 dynamics: str | None = None):
        from paper_repro.agents.high_level import evaluate, policy as policy_lib
        from paper_repro.config import HighLevelEnvConfig

        env_config = HighLevelEnvConfig()
        if current is not None:
            env_config = dataclasses.replace(env_config, sim=dataclasses.replace(env_config.sim, current=tuple(current)))
        if dynamics is not None:
            env_config = dataclasses.replace(env_config, sim=dataclasses.replace(env_config.sim, dynamics=dynamics))
        self.policy = policy_lib.load_policy(policy)
        self.env = evaluate.make_env(fog_density, noise, env_config=env_config)
        self.noise = evaluate._noise_name(noise)

    def close(self) -> None:
        self.env.close()


def hl_episode(worker: HLWorker, spec: HLEpisode) -> Any:
    """One episode from a seeded reset: the same record ``evaluate.evaluate`` makes."""
    from paper_repro.agents.high_level import evaluate
    from paper_repro.agents.high_level.acting import Recorder

    recorder = Recorder(spec.recording, TRAINING) if spec.recording else None
    outcome = evaluate.run_episode(worker.env, worker.policy, spec.goal_area, spec.seed,
                                   on_step=recorder.log_step if recorder is not None else None)
    if recorder is not None:
        recorder.close()
    return evaluate.EpisodeRecord(goal_area=spec.goal_area, seen=TRAINING.goal_area(spec.goal_area).seen,
                                  index=spec.index, seed=spec.seed, noise=worker.noise,
                                  fog_density=float(worker.env.config.sim.camera.fog_density), **outcome)


def evaluate_episodes(episodes: Mapping[str, int], fog_density: float | None = None, noise: str | None = None,
                      seed: int = SEED, record: str | None = None, *, workers: int | None = 1,
                      current: tuple[float, float, float] | None = None,
                      policy: str | Path | None = None, dynamics: str | None = None) -> list[Any]:
    """The HL policy's episodes per area (counts may differ per area) in one condition, in
    ``workers`` processes; the records are those of a serial run whatever ``workers`` is.
    ``policy``: a policy folder (a sweep's run checkpoint); None: the shipped policy.
    ``dynamics``: the vehicle preset (None: the default)."""
    specs = hl_episodes(episodes, seed, record)
    current = None if current is None else tuple(float(v) for v in current)
    policy = None if policy is None else str(policy)
    return parallel.run_episodes(hl_episode, specs, HLWorker, (fog_density, noise, current, policy, dynamics),
                                 workers=workers,
                                 desc="HL evaluation", name=lambda s: f"{s.goal_area} #{s.index} (seed {s.seed})")


def evaluate_policy(episodes: int | None = None, seed: int = SEED, fog_density: float | None = None,
                    noise: str | None = None, record: bool = False, name: str = STEM,
                    workers: int | None = 1) -> list[Any]:
    """Episodes of the shipped HL policy to every seen and unseen area under the given conditions."""
    episodes = episodes or by_scale(smoke=1, paper=20)
    return evaluate_episodes({area: episodes for area in SEEN + UNSEEN}, fog_density, noise, seed,
                             name if record else None, workers=workers)


def run(record: bool = False, workers: int | None = None) -> dict[str, Any]:
    """Evaluate (``workers`` processes, default one per core), then write the table, the raw
    records and both trajectory figures."""
    from paper_repro.agents.high_level import policy as policy_lib

    parallel.check_workers(workers)
    try:
        policy = policy_lib.load_policy()
    except FileNotFoundError as error:
        raise SystemExit(f"table-tests: {error}") from None
    episodes = by_scale(smoke=1, paper=20)
    records = evaluate_policy(episodes=episodes, record=record, workers=workers)
    meta = {k: policy.metadata.get(k) for k in ("env_steps", "eval_success_rate", "trunk", "demos")}
    raw = {"protocol": {"seed": SEED, "episodes_per_area": episodes, "fog_density": 0.03,
                        "noise": "none", "seen": SEEN, "unseen": UNSEEN},
           "policy": meta, "ll_controller": ll_controller_name(), "records": [r.as_dict() for r in records]}
    results_path = results.write(f"{STEM}.json", raw, default=str)
    trained = meta.get("env_steps")
    notes = [f"Ours: the shipped HL policy (RLPD, {trained} env steps of training), {episodes} episode(s) per area from "
             f"seed {SEED}, training conditions (fog 0.03, no noise), LL controller: {raw['ll_controller']}."]
    written = write_success_table(STEM, records, paper_numbers.TESTS,
                                  "HL success rates to seen and unseen goal areas (paper vs ours)", notes)
    figures = {
        "seen": trajectory_figure(records, SEEN, "Seen goal areas", paths.figures_dir() / "trajectories_seen.png"),
        "unseen": trajectory_figure(records, UNSEEN, "Unseen goal areas",
                                    paths.figures_dir() / "trajectories_unseen.png"),
    }
    summary = counts(records)
    print(tables.to_markdown(["Area", "Successes"], [[a, cell(*summary[a])] for a in SEEN + UNSEEN]))
    return {"records": results_path, "table": written, "figures": figures, "counts": summary}


def ll_controller_name() -> str:
    from paper_repro.control import learned

    return "learned SAC+HER" if learned.shipped_checkpoint_exists() else "PD (no learned LL policy shipped)"
