"""Clearance shaping (``train-hl-clearance``, ``table-clearance``): the charge, the wrapper that changes
only the reward, the pipeline that differs from the colour twin's only by it, and the table's records,
closest passes and resume."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from paper_repro import paths
from paper_repro.agents.high_level.clearance import ClearancePenalty, ClearanceShaping
from paper_repro.config import ConfigError, HighLevelEnvConfig
from paper_repro.experiments import clearance_hl, randomised_hl
from paper_repro.experiments import table_clearance as tcl
from paper_repro.experiments import table_colours as tc
from paper_repro.experiments import table_generalisation as tg


def test_the_charge_is_the_mean_clearance_missing_below_the_margin():
    shaping = ClearanceShaping(margin=1.0, weight=20.0)
    assert shaping.penalty([1.0, 2.5, 7.0]) == 0.0  # at or beyond the margin: nothing
    assert shaping.penalty([0.5, 1.5]) == pytest.approx(20.0 * (0.5 + 0.0) / 2)
    assert shaping.penalty([-0.2]) == pytest.approx(20.0 * 1.2)  # over a footprint: more than the margin
    assert shaping.penalty([]) == 0.0  # a step that ended before its first LL step
    assert ClearanceShaping().margin == randomised_hl.DemoConfig().expert.clearance  # the expert's route clearance


@pytest.mark.parametrize("field, value, rule", [("margin", 0.0, "> 0.0"), ("margin", float("nan"), "a number"),
                                                ("weight", -1.0, ">= 0.0"), ("margin", 6.0, "<= 5.0")])
def test_bad_shaping_numbers_are_refused_naming_the_value(field, value, rule):
    with pytest.raises(ConfigError, match=rf"ClearanceShaping.{field} = {value!r} is not allowed: must be .*{rule}"):
        ClearanceShaping(**{field: value})


def _fly(env, start_pose, steps=3):
    """Rewards, observations, termination flags and infos of ``steps`` zero subgoals from ``start_pose``."""
    obs, info = env.reset(seed=7, options={"start_pose": start_pose, "goal_area": "behind_cone"})
    out = [(None, obs, False, info)]
    for _ in range(steps):
        obs, reward, terminated, _, info = env.step(np.zeros(4, dtype=np.float32))
        out.append((reward, obs, terminated, info))
    return out


@pytest.mark.parametrize("start_pose, near", [((7.8, 7.0, 2.0, 1.5708), True), ((0.0, 0.0, 2.0, 0.0), False)])
def test_the_wrapper_changes_only_the_reward_by_the_steps_charge(start_pose, near):
    """Beside the paper's cube (0.7 m from its footprint) the shaped env pays less by exactly the charge
    of the step's LL poses; at the start, far from everything, it pays the same; nothing else differs."""
    from paper_repro.envs.high_level import HighLevelEnv
    from paper_repro.planning.map2d import ObstacleMap

    config = HighLevelEnvConfig(scenario="training")
    plain, shaped = HighLevelEnv(config, controller="pd"), ClearancePenalty(HighLevelEnv(config, controller="pd"))
    try:
        ours, theirs = _fly(shaped, start_pose), _fly(plain, start_pose)
        assert shaped.config == plain.config and shaped.scenario.name == plain.scenario.name
    finally:
        plain.close()
        shaped.close()
    footprints = ObstacleMap.from_scenario(shaped.scenario, inflate=0.0)
    for (r_shaped, obs_shaped, done_shaped, info), (r_plain, obs_plain, done_plain, _) in zip(ours[1:], theirs[1:]):
        for key in obs_plain:
            np.testing.assert_array_equal(obs_shaped[key], obs_plain[key])
        assert done_shaped == done_plain
        clearances = footprints.clearance(np.asarray(info["ll_poses"])[:, :2])
        charge = config.reward_scale * ClearanceShaping().penalty(clearances)
        assert r_shaped == pytest.approx(r_plain - charge, abs=1e-9)
        assert info["clearance"] == pytest.approx(clearances.min())
        if near:
            assert 0.5 < info["clearance"] < 0.9 and charge > 0.0
        else:
            assert info["clearance"] > 5.0 and r_shaped == r_plain


def test_a_step_before_reset_and_a_wrong_shaping_are_refused():
    with pytest.raises(TypeError, match=r"shaping = 20.0 is not allowed: pass a ClearanceShaping"):
        ClearancePenalty(object(), 20.0)

    import gymnasium

    class Env(gymnasium.Env):  # the smallest env gymnasium wraps
        pass

    with pytest.raises(RuntimeError, match=r"call reset\(\) first"):
        ClearancePenalty(Env()).step(np.zeros(4))


def test_the_pipeline_is_the_colour_twins_but_for_its_run_and_shipped_names():
    for seed in (0, 3):
        ours, twin = clearance_hl.train_config(seed), randomised_hl.train_config(0, seed=seed, colours=True)
        assert dataclasses.replace(ours, run_name=twin.run_name) == twin  # the same env, agent, budget and seed
        assert ours.run_name != twin.run_name and ours.run_name.startswith(twin.run_name.removesuffix(f"_seed{seed}"))
    assert clearance_hl.shipped_name(0) == "hl_rlpd_randomised_colours_clearance"
    assert clearance_hl.shipped_name(2) == "hl_rlpd_randomised_colours_clearance_seed2"
    with pytest.raises(ConfigError, match=r"seed = -1 is not allowed"):
        clearance_hl.run(seed=-1)


def test_a_run_keeps_its_shaping_and_refuses_a_resume_with_other_numbers(tmp_path):
    folder = tmp_path / "run"
    clearance_hl.check_shaping(folder, ClearanceShaping(), fresh=False)
    assert json.loads((folder / clearance_hl.SHAPING_FILE).read_text()) == {"margin": 1.0, "weight": 20.0}
    clearance_hl.check_shaping(folder, ClearanceShaping(), fresh=False)  # the same numbers: resumes
    with pytest.raises(ConfigError, match=r"trained with clearance shaping \{'margin': 1.0, 'weight': 20.0\}, not "
                                          r"\{'margin': 1.5, 'weight': 20.0\}"):
        clearance_hl.check_shaping(folder, ClearanceShaping(margin=1.5), fresh=False)
    clearance_hl.check_shaping(folder, ClearanceShaping(margin=1.5), fresh=True)  # a fresh run: new numbers
    assert json.loads((folder / clearance_hl.SHAPING_FILE).read_text())["margin"] == 1.5


def test_train_hl_clearance_smoke_trains_in_the_shaped_env_and_ships_beside_the_twin(monkeypatch):
    from paper_repro.agents.high_level import train as train_lib
    from paper_repro.demos import recorder
    from paper_repro.envs.high_level import HighLevelEnv

    trained_in = []
    real_train = train_lib.train
    monkeypatch.setattr(train_lib, "train", lambda hl, **kw: trained_in.append(kw["env"]) or real_train(hl, **kw))
    hl = clearance_hl.train_config(0)
    demo_cfg = randomised_hl.demo_config(0, colours=True)
    demo_env = recorder.make_env("pd", demo_cfg.fog_density, demo_cfg.noise, recorder.demo_env_config(demo_cfg))
    env = HighLevelEnv(hl.env, controller="pd")
    try:
        summary = clearance_hl.run(0, fresh=True, demo_env=demo_env, env=env, allow_random_trunk=True, progress=False)
    finally:
        demo_env.close()
        env.close()
    assert isinstance(trained_in[0], ClearancePenalty) and trained_in[0].env is env
    assert summary["env_steps"] >= hl.total_env_steps and summary["shaping"] == {"margin": 1.0, "weight": 20.0}
    shipped = clearance_hl.shipped_dir(0)
    assert (shipped / "policy.npz").exists() and shipped.name == "hl_rlpd_randomised_colours_clearance"
    run_folder = paths.run_dir(hl.run_name)
    assert json.loads((run_folder / clearance_hl.SHAPING_FILE).read_text()) == summary["shaping"]
    assert json.loads((run_folder / "config.json").read_text())["config"]["env"]["scenario"] == "randomised_colours"
    assert clearance_hl.seed_folders()[0] == shipped  # this scale's seed 0 (other seeds: the checkout's, if shipped)


def test_closest_pass_reads_a_path_against_its_scenes_footprints():
    """The paper's cube spans x in [8.5, 11.5], y in [5.5, 8.5]; its cone is 2 m round at (10, 0)."""
    record = {"set": "paper_scene", "layout_seed": None, "path": [[0.0, 0.0, 2.0], [7.8, 7.0, 2.0], [0.0, 3.0, 2.0]]}
    assert tcl.closest_pass(record) == pytest.approx(0.7)
    record["path"].append([10.0, 7.0, 2.0])  # over the cube's centre
    assert tcl.closest_pass(record) == pytest.approx(-1.5)
    layout = tg.SETS["held_out"][0]
    from paper_repro.scenario import randomised_scenes

    scene = randomised_scenes(layout).layout(1_000_003)
    x, y = scene.obstacles[0].position
    assert tcl.closest_pass({"set": "held_out", "layout_seed": 1_000_003, "path": [[x, y, 2.0]]}) < 0.0


def test_bad_protocols_and_no_trained_seed_are_refused_before_any_work(monkeypatch):
    with pytest.raises(ValueError, match=r"episodes_per_area = 0"):
        tcl.run(episodes_per_area=0)
    with pytest.raises(ValueError, match=r"workers = 0 is not allowed"):
        tcl.run(workers=0)
    monkeypatch.setattr(clearance_hl, "seed_folders", lambda: {})
    with pytest.raises(SystemExit, match=r"no seed of the clearance-shaped pipeline is trained: make train-hl-clearance"):
        tcl.run(workers=1, episodes_per_area=1, layouts=1)


def test_a_smoke_run_writes_the_tables_and_a_rerun_reuses_its_episodes(monkeypatch):
    """Two copies of the shipped randomised policy as two seeds, one episode per area and set; the
    second run flies nothing."""
    folder = paths.shipped("checkpoints/hl_rlpd_randomised")
    monkeypatch.setattr(clearance_hl, "seed_folders", lambda: {0: folder, 1: folder})
    result = tcl.run(workers=1, episodes_per_area=1, layouts=1)
    assert result["records"] is None  # smoke scale: no results file
    records = result["raw"]["records"]
    seed1 = tg.seed_label(tcl.LABEL, 1)
    assert len(records) == 2 * (8 + 1 + 1) and {r["policy"] for r in records} == {tcl.LABEL, seed1}
    assert result["raw"]["shaping"] == {"margin": 1.0, "weight": 20.0}
    same = {name: [(r["set"], r["goal_area"], r["success"], r["path"]) for r in records if r["policy"] == name]
            for name in (tcl.LABEL, seed1)}
    assert same[tcl.LABEL] == same[seed1]  # one policy, the same episodes: the same flights
    seeds_table = (paths.figures_dir() / "table_clearance_seeds.md").read_text()
    assert "every target" in seeds_table and tcl.LABEL in seeds_table
    passes = (paths.figures_dir() / "table_clearance_passes.md").read_text()
    assert "Median closest pass" in passes
    checkpoint = paths.build_dir() / "table_clearance_checkpoint_smoke.jsonl"
    assert json.loads(checkpoint.read_text().splitlines()[0])["fingerprint"] == result["raw"]["fingerprint"]

    def no_episode(*_, **__):
        raise AssertionError("a rerun must reuse the checkpoint's episodes")

    monkeypatch.setattr(tc.parallel, "run_episodes", no_episode)
    again = tcl.run(workers=1, episodes_per_area=1, layouts=1)
    assert again["raw"]["records"] == records


def test_the_twins_records_count_only_for_the_same_protocol(monkeypatch):
    colours = {"protocol": {"episodes_per_area": 1, "layouts": 1}, "policies": {tc.COLOURS: "a", tc.PLAIN: "b"},
               "records": [{"set": "paper_scene", "policy": tc.COLOURS}, {"set": tc.ORANGE, "policy": tc.COLOURS},
                           {"set": "held_out", "policy": tg.seed_label(tc.COLOURS, 2)},
                           {"set": "held_out", "policy": tc.PLAIN}]}
    monkeypatch.setattr(tcl.results, "read", lambda name: colours)
    found = tcl.baseline_of({"protocol": {"episodes_per_area": 1, "layouts": 1}})
    assert set(found) == {tc.COLOURS, tg.seed_label(tc.COLOURS, 2)}  # the twin's seeds, not the other policy
    assert [r["set"] for r in found[tc.COLOURS]] == ["paper_scene"]  # not the colour diagnostic's
    assert tcl.baseline_of({"protocol": {"episodes_per_area": 20, "layouts": 100}}) == {}


def test_the_tables_are_redrawn_from_their_records_alone(monkeypatch):
    record = {"set": "paper_scene", "goal_area": "near_cube", "index": 0, "seed": 1, "layout_seed": None,
              "success": True, "collision": False, "collision_with": None, "steps": 3, "path": [[7.8, 7.0, 2.0]],
              "length_over_rrt": 1.0, "course_error_deg": 1.0, "reason": "success"}
    raw = {"protocol": {"episodes_per_area": 1, "layouts": 1}, "fingerprint": "f", "shaping": {"margin": 1.0,
                                                                                                "weight": 20.0},
           "policies": {tcl.LABEL: "a"}, "policy_keys": {tcl.LABEL: "k"}, "records": [{**record, "policy": tcl.LABEL}]}
    monkeypatch.setattr(tcl, "read_results", lambda: raw)
    monkeypatch.setattr(tcl.results, "read", lambda name: None)  # no table-colours records
    written = tcl.from_results()
    assert "1/1" in written["md"].read_text() or "1 / 1" in written["md"].read_text()
    passes = written["passes_md"].read_text()
    assert "| 0.7 | 0 |" in passes or "| 0.7 | 0.0 |" in passes  # 0.7 m from the cube: not within 0.6 m
    monkeypatch.setattr(tcl, "read_results", lambda: None)
    assert tcl.from_results().startswith("skipped: no data/results/table_clearance.json")
