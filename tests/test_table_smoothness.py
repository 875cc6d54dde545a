"""table-smoothness: its rows from records (excess over RRT* + PD, the 3 % verdict, the weave
measures) and one real run of each shipped policy at smoke scale."""

from __future__ import annotations

import dataclasses

import pytest

from paper_repro.experiments import table_smoothness
from paper_repro.experiments.success_tables import SEEN, UNSEEN


def _run(policy, goal, length, success=True, dpsi=(0.1, 0.2), travel=10.0):
    return {"policy": policy, "goal": goal, "success": success, "length": length, "dpsi": list(dpsi),
            "heading_travel_deg": travel}


def test_sign_flips_count_opposite_signs_of_consecutive_heading_subgoals():
    assert table_smoothness.sign_flip_share([0.3, -0.2, 0.1, 0.4]) == pytest.approx(2 / 3)
    assert table_smoothness.sign_flip_share([0.3, 0.2, 0.1]) == 0.0
    assert table_smoothness.sign_flip_share([0.3]) is None


def test_trajectory_rows_give_the_excess_over_rrt_star_and_the_3_percent_verdict():
    rrt = {"behind_cone": 10.0, "cube_cone": 10.0}
    runs = [_run("a", "behind_cone", 10.2), _run("a", "behind_cone", 10.4),  # +3 %: within, both reached
            _run("b", "behind_cone", 10.0), _run("b", "behind_cone", 99.0, success=False),  # one missed
            _run("a", "cube_cone", 10.5, dpsi=(0.1, -0.1, 0.1), travel=30.0)]  # +5 %
    rows = {(r[0], r[1]): r for r in table_smoothness.trajectory_rows(runs, rrt)}
    a, b, c = rows[("Behind Cone", "a")], rows[("Behind Cone", "b")], rows[("Cube Cone", "a")]
    assert a[2:6] == ["2/2", pytest.approx(10.3), 10.0, pytest.approx(3.0)] and a[8] == "yes"
    assert b[2] == "1/2" and b[3] == pytest.approx(10.0) and b[8] == "no"  # a missed run fails the target
    assert c[5] == pytest.approx(5.0) and c[6] == 30.0 and c[7] == 1.0 and c[8] == "no"
    assert ("Cone Cylinder", "a") not in rows  # no runs, no row


def test_tests_rows_sum_the_seen_areas():
    records = [{"goal_area": area, "success": i < 3} for area in SEEN + UNSEEN for i in range(4)]
    (row,) = table_smoothness.tests_rows({"p": records})
    assert row[0] == "p" and row[1].startswith("9/12") and all(c.startswith("3/4") for c in row[2:])


def test_seeds_rows_summarise_the_variants_seeds_against_issue_13s_targets():
    t = table_smoothness
    rrt = {"behind_cone": 10.0, "cube_cone": 20.0}
    runs = [_run(t.PAPER, "behind_cone", 10.5),
            _run(t.variant_label(0), "behind_cone", 10.1), _run(t.variant_label(0), "cube_cone", 20.2),
            _run(t.variant_label(2), "behind_cone", 10.2), _run(t.variant_label(2), "cube_cone", 20.0, success=False),
            _run(t.variant_label(2), "cube_cone", 21.0)]  # seed 2: +5 % to the cube-cone goal, and one missed
    seen = lambda k: [{"goal_area": a, "success": not (a == SEEN[0] and i < k)}  # noqa: E731 - k of 60 missed
                      for a in SEEN for i in range(20)]
    episodes = {t.PAPER: seen(0), t.variant_label(0): seen(0), t.variant_label(2): seen(2)}
    rows = {row[0]: row for row in t.seeds_rows(runs, episodes, rrt)}
    behind, cube = rows["Behind Cone"], rows["Cube Cone"]
    assert behind[2] == pytest.approx(5.0) and behind[4] == 2 and behind[5] == "1, 2" and behind[6] == pytest.approx(1.5)
    assert behind[9] == "2 of 2"
    assert cube[2] is None and cube[5] == "1, 5" and cube[9] == "1 of 2"  # the missed run fails seed 2
    assert "Cone Cylinder" not in rows  # no runs, no row
    seen_row = rows[f"seen ({len(SEEN)} areas)"]
    assert seen_row[2] == 100 and seen_row[5] == "100, 96.7" and seen_row[9] == "1 of 2"  # 58/60 misses 59/60
    every = rows[t.EVERY_TARGET]
    assert every[3] == "all 3" and every[5] == "100, 33.3" and every[9] == "1 of 2"


def test_the_seeds_table_needs_two_seeds_of_the_variant():
    from paper_repro import paths

    t = table_smoothness
    one = {"runs": [_run(t.variant_label(0), "behind_cone", 10.0)], "episodes": {}, "rrt_star_pd_mean_m": {}}
    assert t.write_seeds_table(one) is None
    two = {**one, "runs": one["runs"] + [_run(t.variant_label(1), "behind_cone", 10.0)],
           "rrt_star_pd_mean_m": {"behind_cone": 10.0}}
    written = t.write_seeds_table(two)
    assert written and all(path.exists() and path.parent == paths.figures_dir() for path in written.values())


def test_both_shipped_policies_fly_the_runs_and_the_tests_protocol(monkeypatch):
    from paper_repro.experiments import smooth_hl, table_trajectory

    one = table_trajectory.default_config()
    monkeypatch.setattr(table_trajectory, "default_config",
                        lambda: dataclasses.replace(one, goals=one.goals[:1], learned_runs_per_goal=1))
    every = table_smoothness.policies()
    assert list(every)[:2] == [table_smoothness.PAPER, table_smoothness.VARIANT]
    assert list(every)[2:] == [table_smoothness.variant_label(k) for k in smooth_hl.other_seeds()]
    chosen = {label: every[label] for label in list(every)[:2]}  # the variant's other seeds fly the same code
    measured = table_smoothness.measure(chosen, workers=1)
    assert [(r["policy"], r["goal"], r["execution"]) for r in measured["runs"]] == [(p, one.goals[0], 0) for p in chosen]
    for record in measured["runs"]:
        assert record["length"] > 0 and record["heading_travel_deg"] >= 0 and record["dpsi"]
        assert all(-3.2 < d < 3.2 for d in record["dpsi"])  # heading subgoals within [-pi, pi]
    assert set(measured["episodes"]) == set(chosen)
    assert all({r["goal_area"] for r in records} == set(SEEN + UNSEEN) for records in measured["episodes"].values())


def test_the_variant_is_train_hls_config_with_the_term_in_a_run_of_its_own():
    from paper_repro.config import HLTrainConfig
    from paper_repro.experiments import smooth_hl

    base, variant = HLTrainConfig.for_scale(), smooth_hl.config()
    assert variant.agent == dataclasses.replace(base.agent, smoothness=smooth_hl.SMOOTHNESS) and variant.seed == 0
    assert dataclasses.replace(variant, agent=base.agent, run_name=base.run_name) == base  # nothing else differs
    assert variant.run_name != base.run_name
    other = smooth_hl.config(seed=2)
    assert other.seed == 2 and other.run_name == f"{variant.run_name}_seed2"
    assert smooth_hl.shipped_name(2) == f"{smooth_hl.shipped_name()}_seed2"
    with pytest.raises(ValueError, match="seed = -1"):
        smooth_hl.config(seed=-1)
