"""The HL success tables' shared protocol code: episodes, their records, the table and the figure.

``table_tests``, ``table_noise`` and ``table_fog`` (and ``table_currents``, ``table_vehicles``, the
sweep) are peers that differ only in their protocol (``config.protocols``): which conditions, how
many episodes per area. Everything they share lives here, once: episode ``i`` of the ``k``-th area
of ``config.AREA_ORDER`` resets with ``seed + 1000 k + i``, so every condition meets the same goals;
the evaluation runs in worker processes with the records of a serial run; the table puts the
paper's counts beside ours with 95 % Wilson intervals; the figure draws the paths top-down.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from paper_repro import paths
from paper_repro.config import AREA_ORDER, SUCCESS_TABLE_SEED, SuccessTableProtocol
from paper_repro.experiments import paper_numbers, parallel, results
from paper_repro.report import tables
from paper_repro.report.stats import wilson_interval
from paper_repro.scenario import SEEN_AREAS as SEEN, TRAINING, UNSEEN_AREAS as UNSEEN

# The paper's table labels each unseen area by the obstacle of the seen area in its column.
COLUMN = {area.name: area.label for area in TRAINING.goal_areas}
SUCCESS_BGR, FAILURE_BGR, GOAL_BGR = (60, 160, 40), (40, 40, 220), (20, 20, 20)

PaperCounts = Mapping[str, Mapping[str, tuple[int, int]]]  # paper_numbers.TESTS*: kind -> column -> (k, n)


# ---------------------------------------------------------------------------------- counting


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


def print_counts(counted: Mapping[str, tuple[int, int]]) -> None:
    for area, (successes, total) in counted.items():
        print(f"  {area:16s} {cell(successes, total)}")


# ---------------------------------------------------------------------------------- table and figure


def success_rows(records: Sequence[Any], paper: PaperCounts) -> list[list[Any]]:
    """Rows (goals, source, Near Cube, Behind Cone, Near Cylinder) for seen and unseen, paper then ours."""
    ours = counts(records)
    rows = []
    for kind, areas in (("seen", SEEN), ("unseen", UNSEEN)):
        label = "Seen goals" if kind == "seen" else "Unseen goals"
        rows.append([label, "paper"] + [cell(*paper[kind][COLUMN[a]]) for a in areas])
        rows.append([label, "ours"] + [cell(*ours[a]) if a in ours else None for a in areas])
    return rows


def write_success_table(stem: str, records: Sequence[Any], paper: PaperCounts,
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


# ---------------------------------------------------------------------------------- episodes


@dataclasses.dataclass(frozen=True)
class HLEpisode:
    """One HL evaluation episode: the goal area, its index there, its reset seed, and the name of
    its rerun recording (None: not recorded)."""

    goal_area: str
    index: int
    seed: int
    recording: str | None = None


def hl_episodes(episodes: Mapping[str, int], seed: int = SUCCESS_TABLE_SEED, record: str | None = None) -> list[HLEpisode]:
    """Episode ``i`` of area number ``a`` (in ``AREA_ORDER``) resets with ``seed + 1000 a + i``,
    as ``evaluate.evaluate`` seeds it: every condition meets the same goals. ``record``: a name
    prefix; the first episode of each area is then recorded."""
    for area in episodes:
        TRAINING.goal_area(area)  # clear error for unknown names
    return [HLEpisode(area, i, seed + 1000 * AREA_ORDER.index(area) + i,
                      f"{record}_{area}" if record and i == 0 else None)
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
        self.env = evaluate.make_env(fog_density, noise, env_config=self.policy.env_config(env_config))
        self.noise = evaluate.noise_name(noise)

    def close(self) -> None:
        self.env.close()


def hl_episode(worker: HLWorker, spec: HLEpisode) -> Any:
    """One episode from a seeded reset: the same record ``evaluate.evaluate`` makes."""
    from paper_repro.agents.high_level import evaluate

    recorder = evaluate.EpisodeRecorder(spec.recording, TRAINING) if spec.recording else None
    outcome = evaluate.run_episode(worker.env, worker.policy, spec.goal_area, spec.seed,
                                   on_step=recorder.log_step if recorder is not None else None)
    if recorder is not None:
        recorder.close()
    return evaluate.EpisodeRecord(goal_area=spec.goal_area, seen=TRAINING.goal_area(spec.goal_area).seen,
                                  index=spec.index, seed=spec.seed, noise=worker.noise,
                                  fog_density=float(worker.env.config.sim.camera.fog_density), **outcome)


def evaluate_episodes(episodes: Mapping[str, int], fog_density: float | None = None, noise: str | None = None,
                      seed: int = SUCCESS_TABLE_SEED, record: str | None = None, *, workers: int | None = 1,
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


def evaluate_protocol(protocol: SuccessTableProtocol, record: str | None = None, *, workers: int | None = 1,
                      current: tuple[float, float, float] | None = None, policy: str | Path | None = None,
                      dynamics: str | None = None, areas: Sequence[str] | None = None) -> list[Any]:
    """One protocol's episodes at this scale (``areas``: only those of its areas), its conditions
    and seed, in ``workers`` processes."""
    episodes = protocol.episodes()
    if areas is not None:
        episodes = {a: episodes[a] for a in areas}
    return evaluate_episodes(episodes, protocol.fog_density, protocol.noise, protocol.seed, record, workers=workers,
                             current=current, policy=policy, dynamics=dynamics)


def ll_controller_name() -> str:
    from paper_repro.control import learned

    return "learned SAC+HER" if learned.shipped_checkpoint_exists() else "PD (no learned LL policy shipped)"


# ---------------------------------------------------------------------------------- a condition's outputs


def write_condition(stem: str, results_name: str, protocol: SuccessTableProtocol, records: Sequence[Any],
                    paper: PaperCounts, caption: str, figure: str, figure_title: str) -> dict[str, Any]:
    """A robustness table's outputs (``table_noise``, ``table_fog``): its records (``results_name``),
    its table (``stem``), the seen-goal figure (``figure``); and the counts."""
    conditions = protocol.describe()
    raw = {"protocol": {"seed": protocol.seed, **conditions}, "ll_controller": ll_controller_name(),
           "records": [r.as_dict() if hasattr(r, "as_dict") else r for r in records]}
    written_results = results.write(results_name, raw, default=str)
    notes = [f"Ours: the shipped HL policy, conditions {conditions}; goals drawn from seed {protocol.seed} as "
             f"in table_tests (the same goals in every condition)."]
    written = write_success_table(stem, records, paper, caption, notes)
    picture = trajectory_figure(records, SEEN, figure_title, paths.figures_dir() / figure)
    return {"records": written_results, "table": written, "figure": picture, "counts": counts(records)}
