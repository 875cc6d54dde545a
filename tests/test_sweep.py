"""The seed sweep (``experiments/sweep.py``) on a real local Ray instance, at smoke scale.

Covered here with Ray: LL trials (the smoke LL config trains 400 steps in seconds): two seeds run,
one of them killed mid-run (its Ray worker SIGKILLs itself after the checkpoint at 200 steps); a
second sweep skips the finished seed and resumes the killed one from its checkpoint; a third reruns
nothing. The HL trial (demos, RLPD, three success conditions, trajectory runs) takes minutes even at
smoke scale, so its tables and claims are tested here from synthetic result files
(``sweep_report``), and the HL trial itself is run by ``python -m paper_repro sweep --kinds hl``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from paper_repro import manifest, paths
from paper_repro.control import learned
from paper_repro.config import ConfigError
from paper_repro.experiments import results, sweep, sweep_report, sweep_ship, sweep_trials, table_trajectory
from paper_repro.scenario import TRAJECTORY_GOALS


@pytest.fixture
def root(tmp_path, monkeypatch):
    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))
    return tmp_path


def _events(since: int) -> list[tuple[str, str]]:
    return [(e["event"], e["trial"]) for e in sweep.read_log()[since:]]


def test_ll_sweep_on_ray_skips_finished_trials_and_resumes_a_killed_one(root):
    pytest.importorskip("ray")
    trials = [("ll", 1), ("ll", 2)]
    first = sweep.run_trials(trials, cpus=2, kill_at_step={"ll_seed2": 300})
    assert first["ll_seed1"] == "finished"
    assert first["ll_seed2"].startswith("failed"), first  # its worker died mid-run
    seed1 = paths.results_dir() / sweep.result_name("ll", 1)
    seed2_run = paths.runs_dir() / "sweep" / "ll_seed2"
    assert sweep.finished("ll", 1) and not sweep.finished("ll", 2)
    checkpoint = json.loads((seed2_run / "checkpoints" / "state.json").read_text())
    assert checkpoint["num_timesteps"] == 200  # the checkpoint before the kill at 300
    stamp = seed1.stat().st_mtime_ns

    mark = len(sweep.read_log())
    second = sweep.run_trials(trials, cpus=2)
    assert second == {"ll_seed1": "skipped", "ll_seed2": "finished"}
    assert ("start", "ll_seed1") not in _events(mark)
    assert seed1.stat().st_mtime_ns == stamp
    resumed = results.check(sweep.result_name("ll", 2),
                            json.loads((paths.results_dir() / sweep.result_name("ll", 2)).read_text()))
    assert resumed["training"]["resumed_from_step"] == 200
    assert resumed["training"]["env_steps"] == 400
    assert resumed["ll"]["episodes"] == 20  # the paper's 20-goal test
    rows = (seed2_run / "progress.csv").read_text().splitlines()[1:]
    assert [int(float(r.split(",")[0])) for r in rows] == [200, 400]  # one run, continued

    mark = len(sweep.read_log())
    stamps = {k: (paths.results_dir() / sweep.result_name("ll", k)).stat().st_mtime_ns for k in (1, 2)}
    third = sweep.run_trials(trials, cpus=2)
    assert third == {"ll_seed1": "skipped", "ll_seed2": "skipped"}
    assert {event for event, _ in _events(mark)} == {"skip"}
    assert stamps == {k: (paths.results_dir() / sweep.result_name("ll", k)).stat().st_mtime_ns for k in (1, 2)}

    # Each finished trial's evaluated policy ships to checkpoints/sweep/, once, and loads as a controller.
    sweep.ship_finished(trials)
    for seed in (1, 2):
        shipped = sweep_ship.shipped_dir("ll", seed)
        assert manifest.verify(shipped, "")["trial"] == f"ll_seed{seed}"
        assert (shipped / learned.POLICY_FILE).read_bytes() == (
            paths.runs_dir() / "sweep" / f"ll_seed{seed}" / "best" / learned.POLICY_FILE).read_bytes()
        assert learned.load_controller(shipped).act(_observation()).shape == (4,)
    shipped_stamp = (sweep_ship.shipped_dir("ll", 1) / "manifest.json").stat().st_mtime_ns
    sweep.ship_finished(trials)
    assert (sweep_ship.shipped_dir("ll", 1) / "manifest.json").stat().st_mtime_ns == shipped_stamp


def _observation() -> dict:
    return {"observation": np.zeros(15, np.float32), "achieved_goal": np.zeros(12, np.float32),
            "desired_goal": np.full(12, 0.5, np.float32)}


def test_the_plan_runs_the_long_hl_trials_first_and_takes_its_own_hl_count():
    assert sweep.plan(2, (), hl_n=1) == [("hl", 1), ("ll", 1), ("ll", 2)]
    assert sweep.plan(2, ("ll", "hl")) == [("hl", 1), ("hl", 2), ("ll", 1), ("ll", 2)]
    with pytest.raises(ConfigError, match="n = 0"):
        sweep.plan(2, (), hl_n=0)


@pytest.mark.parametrize("n, kinds, text", [(0, (), "n = 0"), (2, ("ll", "rl"), "'rl'"), (-1, ("hl",), "n = -1")])
def test_bad_requests_fail_naming_the_value_before_any_work(root, n, kinds, text):
    with pytest.raises(ConfigError, match=text):
        sweep.main(n=n, kinds=kinds)
    assert not (root / "build" / "smoke" / "data" / "runs" / "sweep").exists()


def test_a_damaged_result_file_is_not_finished(root):
    path = paths.results_dir() / sweep.result_name("ll", 1)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text('{"trial": "ll_seed1"')
    assert not sweep.finished("ll", 1)


# ---------------------------------------------------------------------- report, from synthetic results


def _ll(seed: int, successes: int, first: int | None) -> dict:
    return {"trial": f"ll_seed{seed}", "kind": "ll", "seed": seed,
            "training": {"env_steps": 150_000, "first_perfect_step": first},
            "ll": {"successes": successes, "episodes": 20, "mean_final_position_error_m": 0.05,
                   "mean_final_yaw_error_deg": 2.0}}


def _hl(seed: int, rrt: dict[str, float], noise_success: int) -> dict:
    counts = {"near_cube": [20, 20], "behind_cone": [20, 20], "near_cylinder": [20, 20],
              "behind_cube": [10, 20], "far_behind_cone": [20, 20], "behind_cylinder": [20, 20]}
    noise = {a: [noise_success, 20] for a in counts}
    trajectory = {goal: [{"success": True, "collided": False, "seed": 0, "length": 1.05 * rrt[goal]}]
                  for goal in TRAJECTORY_GOALS}
    return {"trial": f"hl_seed{seed}", "kind": "hl", "seed": seed, "training": {"env_steps": 16},
            "hl": {"conditions": {"tests": {"counts": counts}, "noise": {"counts": noise},
                                  "fog": {"counts": counts}}, "trajectory": trajectory,
                   "trajectory_end": sweep_trials.trajectory_end()}}


def _verdicts() -> dict[str, str]:
    text = (paths.tables_dir() / "table_claims.csv").read_text().splitlines()
    import csv

    return {row["Claim"]: row["Verdict"] for row in csv.DictReader(text)}


def test_claims_are_not_measured_without_sweep_results(root):
    sweep_report.main()
    assert set(_verdicts().values()) == {"not measured"}


def test_tables_over_seeds_and_claim_verdicts_come_from_the_results_files(root):
    records = results.read("trajectory_runs.json")  # the shipped RRT* + PD runs are the baseline
    summary = table_trajectory.summarize(records)
    rrt = {goal: summary[("rrt_star", goal)]["avg"] for goal in records["goals"]}
    for seed in range(1, 6):
        results.write(f"sweep/ll_seed{seed}.json", _ll(seed, 20, 50_000 + 10_000 * seed))
        results.write(f"sweep/hl_seed{seed}.json", _hl(seed, rrt, noise_success=5))
    sweep_report.main()
    verdicts = _verdicts()
    assert verdicts["LL policy reaches 20/20 random goals"] == "reproduced"
    assert verdicts["LL trained in 150k env steps"] == "reproduced"
    assert verdicts["HL reaches the seen goal areas"] == "reproduced"
    assert verdicts["HL fails to the unseen area behind the cylinder"] == "exceeded"  # ours reaches it
    assert verdicts["Learned paths within 4-6 % of RRT*"] == "reproduced"  # 5 % over RRT* on every goal
    assert verdicts["No drop with sensor noise (all six areas)"] == "not reproduced"  # 25 % with noise
    assert verdicts["No drop on the seen areas in fog 0.1"] == "reproduced"
    ll_table = (paths.tables_dir() / "table_seeds_ll.md").read_text()
    assert "20, 20, 20, 20, 20" in ll_table
    tests_table = (paths.tables_dir() / "table_seeds_tests.csv").read_text()
    assert "behind_cylinder" in tests_table and "[100, 100]" in tests_table
    for stem in ("table_seeds_trajectory", "table_claims"):
        assert (paths.tables_dir() / f"{stem}.md").exists()
    assert (paths.figures_dir() / "seeds_spread.png").exists()  # the spread over seeds, drawn with OpenCV


def test_trajectory_runs_that_ended_by_another_rule_are_left_out_and_named(root):
    records = results.read("trajectory_runs.json")
    summary = table_trajectory.summarize(records)
    rrt = {goal: summary[("rrt_star", goal)]["avg"] for goal in records["goals"]}
    results.write("sweep/hl_seed1.json", _hl(1, rrt, noise_success=20))
    old = _hl(2, {goal: 2 * v for goal, v in rrt.items()}, noise_success=20)  # runs twice as long, by an old rule
    old["hl"].pop("trajectory_end")
    results.write("sweep/hl_seed2.json", old)
    trials = sweep_report.read_trials()
    assert sweep_report.stale_trajectories(trials["hl"]) == ["hl_seed2"]
    excess = [row for row in sweep_report.trajectory_rows(trials["hl"], rrt) if row[1] == "vs RRT* + PD (%)"]
    assert len(excess) == len(TRAJECTORY_GOALS)
    for row in excess:
        assert row[5] == 2 and row[7] == pytest.approx(5.0)  # two seeds; the mean is seed 1's +5 %, not (5 + 100) / 2
    sweep_report.main()
    text = (paths.tables_dir() / "table_seeds_trajectory.md").read_text()
    assert "Left out" in text and "hl_seed2" in text


def test_refresh_measures_only_finished_hl_trials_whose_runs_ended_by_another_rule(root):
    current = _hl(1, {goal: 10.0 for goal in TRAJECTORY_GOALS}, noise_success=20)
    results.write("sweep/hl_seed1.json", current)  # measured by today's rule: nothing to do
    old = _hl(2, {goal: 10.0 for goal in TRAJECTORY_GOALS}, noise_success=20)
    old["hl"].pop("trajectory_end")
    results.write("sweep/hl_seed2.json", old)  # an older rule, but no shipped policy to measure again
    outcome = sweep.refresh_trajectories([1, 2, 3])
    assert outcome["hl_seed1"] == "skipped"
    assert outcome["hl_seed2"].startswith("failed: no shipped policy")
    assert outcome["hl_seed3"].startswith("not finished")
    assert json.loads((paths.results_dir() / sweep.result_name("hl", 2)).read_text()) == old  # left as it was


def test_a_refreshed_result_keeps_training_and_success_results_and_names_its_rule(monkeypatch):
    old = _hl(2, {goal: 10.0 for goal in TRAJECTORY_GOALS}, noise_success=7)
    old["hl"].pop("trajectory_end")
    fresh = {goal: [{"success": True, "collided": False, "seed": 1, "length": 9.0}] for goal in TRAJECTORY_GOALS}
    from paper_repro.agents.high_level import policy as policy_lib

    monkeypatch.setattr(policy_lib, "load_policy", lambda folder: f"policy in {folder}")
    flown = []
    monkeypatch.setattr(sweep_trials, "trajectory_runs",
                        lambda policy, controller: flown.append(controller) or (fresh if policy == "policy in here" else None))
    refreshed = sweep_trials.refresh_trajectory(old, "here")
    assert refreshed["hl"]["trajectory"] == fresh and refreshed["hl"]["trajectory_end"] == sweep_trials.trajectory_end()
    assert flown == ["learned_as_trained"]  # a result that names no LL predates the symmetrisation: the actor as trained
    assert refreshed["hl"]["ll_controller"] == "learned_as_trained"
    sweep_trials.refresh_trajectory({**old, "hl": {**old["hl"], "ll_controller": "learned"}}, "here")
    assert flown[-1] == "learned"  # a result that names its LL is flown with it
    assert refreshed["training"] == old["training"] and refreshed["hl"]["conditions"] == old["hl"]["conditions"]
    assert "trajectory_end" not in old["hl"]  # the input is not changed in place
