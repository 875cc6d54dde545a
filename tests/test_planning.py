"""The baselines: the inflated map, OMPL RRT*, the potential field, the PD waypoint follower and
the trajectory-length table they fill."""

from __future__ import annotations

import csv
import dataclasses
import json

import numpy as np
import pytest

from paper_repro import paths, scenario
from paper_repro.config import (ConfigError, FollowerConfig, PotentialFieldConfig, RRTStarConfig,
                                TrajectoryTableConfig)
from paper_repro.planning import potential_field, rrt_star
from paper_repro.planning.follower import WaypointFollower
from paper_repro.planning.map2d import ObstacleMap, PlanningError, densify, polyline_length

START = scenario.TRAINING.start_position
GOALS = scenario.TRAJECTORY_GOALS
# Measured: 5000-iteration RRT* paths on this map are 0.00-0.6 % longer than the visibility-graph
# optimum (seeds 1-3, all four goals); 2 % leaves room for other seeds without hiding a broken planner.
RRT_LENGTH_TOLERANCE = 0.02


@pytest.fixture(scope="module")
def inflated_map() -> ObstacleMap:
    return ObstacleMap.from_scenario(scenario.TRAINING, inflate=1.0)


@pytest.fixture(scope="module")
def plans(inflated_map):
    """One 5000-iteration plan per trajectory goal (seed 1), shared by the tests below."""
    return {name: rrt_star.plan(inflated_map, START, goal, RRTStarConfig(), seed=1) for name, goal in GOALS.items()}


@pytest.fixture(scope="module")
def follower():
    with WaypointFollower(scenario.TRAINING, FollowerConfig()) as f:
        yield f


def _dense(points: np.ndarray, step: float = 0.005) -> np.ndarray:
    return densify(np.asarray(points)[:, :2], step)


# ---------------------------------------------------------------------------------- the map


def test_exact_segment_test_agrees_with_dense_sampling(inflated_map):
    rng = np.random.default_rng(0)
    x_min, x_max, y_min, y_max = inflated_map.bounds
    a = rng.uniform([x_min, y_min], [x_max, y_max], (400, 2))
    b = a + rng.normal(0.0, 4.0, (400, 2))
    exact = np.array([inflated_map.segment_free(*p, *q) for p, q in zip(a, b)])
    assert np.array_equal(exact, inflated_map.segments_free(a, b))
    t = np.linspace(0.0, 1.0, 4001)[:, None]
    sampled = np.array([np.all(scenario.TRAINING.clearance(p + t * (q - p), inflate=1.0) > 0) for p, q in zip(a, b)])
    assert np.array_equal(exact, sampled)
    assert 0.2 < exact.mean() < 0.95  # both kinds of segments were tested


def test_point_inside_an_inflated_obstacle_is_named(inflated_map):
    # The cube's face is at y = 5.5, its inflated face at 4.5: y = 5.0 is 0.5 m inside the margin.
    with pytest.raises(PlanningError, match=r"goal \(10\.00, 5\.00\) is inside obstacle 'cube' inflated by 1 m "
                                            r"\(0\.50 m deep\)"):
        inflated_map.require_free([10.0, 5.0, 2.0], "goal")
    with pytest.raises(PlanningError, match="outside the planning bounds"):
        inflated_map.require_free([500.0, 0.0], "start")


def test_shortest_path_is_free_and_straight_when_nothing_is_in_the_way(inflated_map):
    route, length = inflated_map.shortest_path(START, GOALS["cone_cylinder"])
    assert len(route) == 2 and length == pytest.approx(np.hypot(8.0, -2.7))
    route, length = inflated_map.shortest_path(START, GOALS["behind_cone"])
    assert inflated_map.path_free(route) and length > 15.5 + 0.5  # must bend around the cone
    assert polyline_length(route) == pytest.approx(length)


# ---------------------------------------------------------------------------------- RRT*


@pytest.mark.parametrize("name", list(GOALS))
def test_rrt_star_path_is_collision_free_and_near_optimal(inflated_map, plans, name):
    plan = plans[name]
    assert plan.iterations == 5000
    assert np.allclose(plan.waypoints[0], START[:2]) and np.allclose(plan.waypoints[-1], GOALS[name][:2])
    # Every segment, sampled every 5 mm, stays outside every footprint inflated by 1 m.
    assert np.all(scenario.TRAINING.clearance(_dense(plan.waypoints), inflate=1.0) > 0)
    assert inflated_map.path_free(plan.waypoints)
    optimum = inflated_map.shortest_path(START, GOALS[name])[1]
    assert plan.length >= optimum - 1e-3
    assert plan.length <= optimum * (1 + RRT_LENGTH_TOLERANCE), (plan.length, optimum)
    assert plan.tree_edges.shape[1:] == (2, 2) and len(plan.tree_edges) > 1000


def test_rrt_star_is_deterministic_for_a_seed(inflated_map, plans):
    again = rrt_star.plan(inflated_map, START, GOALS["behind_cone"], RRTStarConfig(), seed=1)
    assert np.array_equal(again.waypoints, plans["behind_cone"].waypoints)
    other = rrt_star.plan(inflated_map, START, GOALS["behind_cone"], RRTStarConfig(), seed=2)
    assert not np.array_equal(other.waypoints, again.waypoints)


@pytest.mark.parametrize(("start", "goal", "message"), [
    ((10.0, 0.5, 2.0), GOALS["behind_cone"], r"start \(10\.00, 0\.50\) is inside obstacle 'cone'"),
    (START, (10.0, -6.0, 2.0), r"goal \(10\.00, -6\.00\) is inside obstacle 'cylinder'"),
])
def test_rrt_star_rejects_start_or_goal_in_an_obstacle(inflated_map, start, goal, message):
    with pytest.raises(PlanningError, match=message):
        rrt_star.plan(inflated_map, start, goal, RRTStarConfig(iterations=10))


def test_rrt_star_refuses_a_map_with_another_inflation():
    with pytest.raises(ValueError, match="inflated by 0.5 m"):
        rrt_star.plan(ObstacleMap.from_scenario(scenario.TRAINING, inflate=0.5), START, GOALS["cube_cone"])


def test_bad_planner_settings_are_named():
    with pytest.raises(ConfigError, match="RRTStarConfig.iterations"):
        RRTStarConfig(iterations=0)
    with pytest.raises(ConfigError, match="FollowerConfig.noise"):
        FollowerConfig(noise="loud")


# ---------------------------------------------------------------------------------- potential field


def test_potential_field_reaches_an_easy_goal(inflated_map):
    plan = potential_field.plan(inflated_map, START, GOALS["cube_cone"], PotentialFieldConfig(), seed=0)
    assert plan.success and plan.escapes == 0, plan.reason
    assert np.allclose(plan.waypoints[-1], GOALS["cube_cone"][:2])
    assert np.all(scenario.TRAINING.clearance(_dense(plan.waypoints), inflate=1.0) > 0)


def test_potential_field_reports_the_local_minimum_in_front_of_the_cone(inflated_map):
    config = PotentialFieldConfig(escapes=0)
    plan = potential_field.plan(inflated_map, START, GOALS["behind_cone"], config, seed=0)
    assert not plan.success and "local minimum" in plan.reason
    stuck = plan.waypoints[-1]
    assert stuck[0] < 10.0 - 3.0 and abs(stuck[1]) < 0.1  # in front of the inflated cone, on the axis


# ---------------------------------------------------------------------------------- follower


def test_follower_reaches_the_goal_of_a_straight_path_at_10_hz(follower):
    goal = np.array(GOALS["cone_cylinder"][:2])
    run = follower.run(np.array([START[:2], goal]), seed=3)
    assert run.success and not run.collided and run.reason == "goal reached"
    assert np.hypot(*(run.positions[-1, :2] - goal)) < FollowerConfig().goal_tolerance
    assert run.control_rate == 10.0 and run.duration == pytest.approx((len(run.positions) - 1) / 10.0)
    steps = np.linalg.norm(np.diff(run.positions, axis=0), axis=1)
    assert steps.max() < 0.15  # 10 Hz samples of a vehicle below 1.5 m/s
    assert np.all(np.abs(run.positions[:, 2] - scenario.TRAVEL_ALTITUDE) < 0.15)  # fixed depth
    straight = np.hypot(*goal)
    assert straight - 0.5 < run.length < straight + 0.5
    assert np.all(scenario.TRAINING.clearance(run.positions[:, :2], inflate=0.0) > 0.5)


def test_follower_runs_differ_by_seed_and_repeat_exactly(follower, plans):
    path = plans["cube_cone"].waypoints
    first, again, other = follower.run(path, seed=1), follower.run(path, seed=1), follower.run(path, seed=2)
    assert np.array_equal(first.positions, again.positions)
    assert first.length != other.length and abs(first.length - other.length) < 0.5


def test_follower_records_a_collision(follower):
    run = follower.run(np.array([START[:2], GOALS["behind_cone"][:2]]), seed=0)  # straight into the cone
    assert run.collided and not run.success
    assert run.collision_with == "cone" and run.reason == "collision with cone"
    assert run.positions[-1, 0] < 10.0


# ---------------------------------------------------------------------------------- the table


def _tiny() -> TrajectoryTableConfig:
    return TrajectoryTableConfig(goals=("cube_cone",), paths_per_goal=1, executions_per_path=2,
                                 learned_runs_per_goal=1, rrt=RRTStarConfig(iterations=300))


def _straight_learned(goal_name, goal, n_runs, seed):
    """A stand-in learned policy: straight lines sampled at 10 Hz (the source interface)."""
    line = np.linspace(START, goal, 101)
    return [{"positions": line, "success": True, "collided": False} for _ in range(n_runs)]


@pytest.fixture()
def root(tmp_path, monkeypatch):
    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))
    return tmp_path


def test_table_round_trip_and_records(root, monkeypatch):
    from paper_repro.experiments import table_trajectory

    monkeypatch.setattr(table_trajectory, "LEARNED_SOURCE", None)  # no learned policy: its rows stay pending
    records = table_trajectory.measure(_tiny(), progress=False)
    written = table_trajectory.write(records)
    rows = table_trajectory.table_rows(records)
    with open(written["csv"], newline="") as handle:
        read = list(csv.reader(handle))
    assert read[0] == table_trajectory.HEADER
    assert read[1:] == [["" if cell is None else str(cell) for cell in row] for row in rows]
    by_method = {row[1]: row for row in rows}
    assert by_method["Ours (HL + LL policy)"][7] == table_trajectory.PENDING
    rrt = by_method["RRT* + PD"]
    assert rrt[3] == 10.16 and rrt[11] == "2/2" and rrt[12] == 0  # the paper's avg beside ours
    shipped = json.loads(written["results"].read_text())
    assert shipped["scale"] == records["scale"] and len(shipped["runs"]) == 4
    run = shipped["runs"][0]
    assert run["length"] == pytest.approx(polyline_length(np.asarray(run["positions"])[:, :2]), abs=0.05)
    assert written["figure"].stat().st_size > 10_000
    assert written["md"].read_text().count("\n|") >= 4


def test_a_learned_source_fills_the_pending_rows(root):
    from paper_repro.experiments import table_trajectory

    config = dataclasses.replace(_tiny(), executions_per_path=1)
    records = table_trajectory.measure(config, learned=_straight_learned, progress=False, checkpoint=False)
    stats = table_trajectory.summarize(records)[("learned", "cube_cone")]
    assert stats["reached"] == 1 and stats["avg"] == pytest.approx(np.hypot(9.5, 3.8), rel=1e-6)
    assert records["learned_source"].endswith("_straight_learned")


def test_an_interrupted_protocol_resumes_from_its_checkpoint(root, monkeypatch, capsys):
    from paper_repro.experiments import table_trajectory

    config = _tiny()
    uninterrupted = table_trajectory.measure(config, progress=False, checkpoint=False)
    original, calls = WaypointFollower.run, []

    def failing(self, *args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return original(self, *args, **kwargs)

    monkeypatch.setattr(WaypointFollower, "run", failing)
    with pytest.raises(KeyboardInterrupt):
        table_trajectory.measure(config, progress=False)
    monkeypatch.setattr(WaypointFollower, "run", original)
    resumed = table_trajectory.measure(config, progress=False)
    assert "resuming 2 plans and 2 runs" in capsys.readouterr().out
    assert [r["length"] for r in resumed["runs"]] == [r["length"] for r in uninterrupted["runs"]]
    assert not list((root / "build").glob("table_trajectory_checkpoint_*.json"))
