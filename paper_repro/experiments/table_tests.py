"""``table-tests``: the shipped HL policy to seen and unseen goal areas, beside the paper's table.

The paper's protocol (its Table "tests", ``config.TESTS_PROTOCOL``): 20 episodes to each of the
three training (seen) goal areas, near the cube, behind the cone and near the cylinder, and 20 to
each of three areas further away that training never visited (behind the cube, far behind the
cone, behind the cylinder), in the training conditions (fog 0.03, no sensor noise). Writes

  figures/table_tests.md|csv|tex       successes per area with 95 % Wilson intervals, paper beside ours
  data/results/table_tests.json        the per-episode records behind the table (paths at 10 Hz)
  figures/trajectories_seen.png        top-down paths to the seen goal areas
  figures/trajectories_unseen.png      top-down paths to the unseen goal areas

The protocol code it shares with ``table_noise`` and ``table_fog`` is ``success_tables``'.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from paper_repro import paths
from paper_repro.config import TESTS_PROTOCOL
from paper_repro.experiments import paper_numbers, parallel, results, success_tables
from paper_repro.experiments.success_tables import SEEN, UNSEEN, cell, counts, trajectory_figure
from paper_repro.report import tables

STEM = "table_tests"
RESULTS_NAME = results.TABLE_TESTS
PROTOCOL = TESTS_PROTOCOL


def evaluate_policy(episodes: int | None = None, record: bool = False, workers: int | None = 1) -> list[Any]:
    """Episodes of the shipped HL policy to every seen and unseen area in the training conditions
    (``episodes`` per area; None: the protocol's at this scale)."""
    protocol = PROTOCOL if episodes is None else dataclasses.replace(PROTOCOL, episodes_per_area=episodes,
                                                                      smoke_episodes_per_area=episodes)
    return success_tables.evaluate_protocol(protocol, STEM if record else None, workers=workers)


def run(record: bool = False, workers: int | None = None) -> dict[str, Any]:
    """Evaluate (``workers`` processes, default one per core), then write the table, the raw
    records and both trajectory figures."""
    from paper_repro.agents.high_level import policy as policy_lib

    parallel.check_workers(workers)
    try:
        policy = policy_lib.load_policy()
    except FileNotFoundError as error:
        raise SystemExit(f"table-tests: {error}") from None
    episodes = PROTOCOL.per_area_count()
    records = evaluate_policy(episodes=episodes, record=record, workers=workers)
    meta = {k: policy.metadata.get(k) for k in ("env_steps", "eval_success_rate", "trunk", "demos")}
    raw = {"protocol": {"seed": PROTOCOL.seed, "episodes_per_area": episodes,
                        "fog_density": PROTOCOL.recorded_fog_density, "noise": PROTOCOL.recorded_noise,
                        "seen": SEEN, "unseen": UNSEEN},
           "policy": meta, "ll_controller": success_tables.ll_controller_name(),
           "records": [r.as_dict() for r in records]}
    results_path = results.write(RESULTS_NAME, raw, default=str)
    trained = meta.get("env_steps")
    notes = [f"Ours: the shipped HL policy (RLPD, {trained} env steps of training), {episodes} episode(s) per area from "
             f"seed {PROTOCOL.seed}, training conditions (fog {PROTOCOL.recorded_fog_density:g}, no noise), "
             f"LL controller: {raw['ll_controller']}."]
    written = success_tables.write_success_table(STEM, records, paper_numbers.TESTS,
                                                 "HL success rates to seen and unseen goal areas (paper vs ours)", notes)
    figures = {
        "seen": trajectory_figure(records, SEEN, "Seen goal areas", paths.figures_dir() / "trajectories_seen.png"),
        "unseen": trajectory_figure(records, UNSEEN, "Unseen goal areas", paths.figures_dir() / "trajectories_unseen.png"),
    }
    summary = counts(records)
    print(tables.to_markdown(["Area", "Successes"], [[a, cell(*summary[a])] for a in SEEN + UNSEEN]))
    return {"records": results_path, "table": written, "figures": figures, "counts": summary}
