"""Expert interventions (``train-hl-interventions``, ``table-interventions``): when the expert takes over
and what it flies, the training loop that stores what was flown and charges the refused subgoal, the
pipeline that differs from the colour twin's only by it, and the table's records and training rows."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from paper_repro import paths
from paper_repro.agents.high_level import interventions_train
from paper_repro.agents.high_level import policy as policy_lib
from paper_repro.agents.high_level.interventions import Intervener, InterventionRule, refused_reward, subgoal_xy
from paper_repro.config import ConfigError, HighLevelEnvConfig
from paper_repro.experiments import interventions_hl, randomised_hl
from paper_repro.experiments import table_generalisation as tg
from paper_repro.experiments import table_interventions as tiv
from paper_repro.scenario import get_scenario

# The paper's cube spans x in [8.5, 11.5], y in [5.5, 8.5]; a goal straight behind it.
GOAL = np.array([14.0, 7.0, 2.0, 0.0, 0.0, 0.0])


def _info(x: float, y: float, yaw: float = 0.0) -> dict:
    pose = np.array([x, y, 2.0, 0.0, 0.0, yaw])
    return {"pose": pose, "subgoal_frame": pose.copy(), "goal": GOAL}


@pytest.mark.parametrize("field, value, rule", [("trigger", 0.0, "> 0.0"), ("trigger", float("nan"), "a number"),
                                                ("hold", 0, ">= 1"), ("hold", 1.5, "an integer")])
def test_bad_rules_are_refused_naming_the_value(field, value, rule):
    with pytest.raises(ConfigError, match=rf"InterventionRule.{field} = {value!r} is not allowed: must be .*{rule}"):
        InterventionRule(**{field: value})
    with pytest.raises(TypeError, match=r"penalty = 1 is not allowed: True or False"):
        InterventionRule(penalty=1)
    with pytest.raises(TypeError, match=r"rule = 0.6 is not allowed: pass an InterventionRule"):
        Intervener(0.6)


def test_a_subgoal_is_placed_in_its_frames_heading():
    frame = np.array([1.0, 2.0, 2.0, 0.0, 0.0, np.pi / 2])  # facing +y
    np.testing.assert_allclose(subgoal_xy(np.array([1.5, 0.0, 0.0, 0.0]), frame), [1.0, 3.5], atol=1e-12)
    np.testing.assert_allclose(subgoal_xy(np.array([0.0, 1.0, 0.0, 0.0]), frame), [0.0, 2.0], atol=1e-12)  # left


def test_the_expert_takes_over_a_subgoal_into_the_cube_and_holds_then_hands_back():
    intervener = Intervener(InterventionRule(hold=2))
    with pytest.raises(RuntimeError, match=r"call reset\(scenario\) first"):
        intervener.act(np.zeros(4), _info(7.0, 7.0))
    intervener.reset(get_scenario("training"))
    info = _info(7.0, 7.0)  # 1.5 m before the cube's face, facing it
    into = np.array([1.9, 0.0, 0.0, 0.0], np.float32)  # to x = 8.9: inside the cube
    away = np.array([-1.5, 0.0, 0.0, 0.0], np.float32)
    assert intervener.closest(into, info) < 0.0 and intervener.closest(away, info) == pytest.approx(1.5)
    flown, by_expert, started = intervener.act(away, info)
    assert (by_expert, started) == (False, False) and np.array_equal(flown, away)
    flown, by_expert, started = intervener.act(into, info)
    assert by_expert and started and intervener.interventions == 1
    assert intervener.closest(flown, info) >= intervener.rule.trigger  # the expert's subgoal keeps clear
    assert flown[0] < into[0]  # it does not fly on into the cube
    flown2, by_expert, started = intervener.act(away, info)  # held: the expert flies the second step too
    assert by_expert and not started and np.array_equal(flown2, flown)
    flown3, by_expert, _ = intervener.act(away, info)  # handed back
    assert not by_expert and np.array_equal(flown3, away)
    assert (intervener.interventions, intervener.expert_steps) == (1, 2)
    intervener.reset(get_scenario("training"))
    assert (intervener.interventions, intervener.expert_steps) == (0, 0)


def test_no_route_from_a_pose_touching_the_cube_leaves_the_proposal_flying():
    intervener = Intervener()
    intervener.reset(get_scenario("training"))
    info = _info(8.3, 7.0)  # 0.2 m from the cube's face: no route starts there at any clearance
    into = np.array([1.0, 0.0, 0.0, 0.0], np.float32)
    flown, by_expert, started = intervener.act(into, info)
    assert not by_expert and not started and np.array_equal(flown, into) and intervener.interventions == 0


def test_the_refused_subgoal_costs_what_a_collision_there_would():
    config = HighLevelEnvConfig()
    info = {"distance": 4.0, "heading_error": 0.5}
    step = -(config.distance_weight * 4.0 + config.heading_weight * 0.5)  # a step's reward without the penalty
    assert refused_reward(info, config) == pytest.approx(config.reward_scale * (step - config.collision_penalty))
    assert refused_reward(info, config) < config.reward_scale * step < 0.0


def test_the_pipeline_is_the_colour_twins_but_for_its_run_and_shipped_names():
    for seed in (0, 3):
        ours, twin = interventions_hl.train_config(seed), randomised_hl.train_config(0, seed=seed, colours=True)
        assert dataclasses.replace(ours, run_name=twin.run_name) == twin  # the same env, agent, budget and seed
        assert ours.run_name != twin.run_name
    assert interventions_hl.shipped_name(0) == "hl_rlpd_randomised_colours_interventions"
    assert interventions_hl.shipped_name(2) == "hl_rlpd_randomised_colours_interventions_seed2"
    with pytest.raises(ConfigError, match=r"seed = -1 is not allowed"):
        interventions_hl.run(seed=-1)


def test_a_run_keeps_its_rule_and_refuses_a_resume_with_another(tmp_path):
    folder = tmp_path / "run"
    interventions_train.check_rule(folder, InterventionRule(), fresh=False)
    assert json.loads((folder / interventions_train.RULE_FILE).read_text()) == {"trigger": 0.6, "hold": 2,
                                                                                 "penalty": True}
    interventions_train.check_rule(folder, InterventionRule(), fresh=False)  # the same rule: resumes
    with pytest.raises(ConfigError, match=r"trained with the intervention rule .*'hold': 2.*, not .*'hold': 3"):
        interventions_train.check_rule(folder, InterventionRule(hold=3), fresh=False)


def test_training_stores_what_was_flown_and_each_refused_subgoal_as_a_collision(monkeypatch):
    """The expert is made to take over at every chance (every ``hold`` steps): the online buffer holds one
    row per env step, the action flown, and one terminal row per take-over at the penalty."""
    from paper_repro.agents.high_level import buffers
    from paper_repro.demos import recorder
    from paper_repro.envs.high_level import HighLevelEnv

    monkeypatch.setattr(Intervener, "closest", lambda self, proposed, info: 0.0)
    hl = interventions_hl.train_config(0)
    demo_cfg = randomised_hl.demo_config(0, colours=True)
    demo_env = recorder.make_env("pd", demo_cfg.fog_density, demo_cfg.noise, recorder.demo_env_config(demo_cfg))
    env = HighLevelEnv(hl.env, controller="pd")
    flown = []  # what the intervener handed the env, training steps only (evaluations fly the policy alone)
    real_act = Intervener.act

    def act(self, proposed, info):
        out = real_act(self, proposed, info)
        flown.append(np.asarray(out[0], np.float32))
        return out

    monkeypatch.setattr(Intervener, "act", act)
    try:
        summary = interventions_hl.run(0, fresh=True, demo_env=demo_env, env=env, allow_random_trunk=True,
                                       progress=False)
    finally:
        demo_env.close()
        env.close()
    run_folder = paths.run_dir(hl.run_name)
    log = interventions_train.read_log(run_folder / interventions_train.LOG_FILE)
    assert sum(r["steps"] for r in log) == summary["env_steps"] == len(flown)
    assert all(r["expert_steps"] == r["steps"] and r["interventions"] == -(-r["steps"] // 2) for r in log)
    assert summary["interventions"] == sum(r["interventions"] for r in log)
    online = buffers.FeatureBuffer.load(run_folder / "checkpoint" / "online_buffer", "online buffer")
    assert len(online) == summary["env_steps"] + summary["interventions"]
    actions, rewards, ended = (online.arrays[k][:len(online)] for k in ("actions", "rewards", "terminated"))
    low, high = env.action_space.low, env.action_space.high
    refused = np.zeros(len(online), bool)
    row = 0
    for episode in log:
        for step_index in range(episode["steps"]):
            if step_index % 2 == 0:  # a take-over: the refused subgoal's row first
                refused[row] = True
                row += 1
            row += 1
    assert ended[refused].all() and (rewards[refused] < -hl.env.reward_scale * hl.env.collision_penalty + 1e-3).all()
    np.testing.assert_allclose(actions[~refused], [policy_lib.to_normalised(a, low, high) for a in flown], atol=1e-6)
    shipped = interventions_hl.shipped_dir(0)
    assert (shipped / "policy.npz").exists() and shipped.name == "hl_rlpd_randomised_colours_interventions"
    config = json.loads((run_folder / "config.json").read_text())
    assert config["config"]["env"]["scenario"] == "randomised_colours" and config["interventions"]["trigger"] == 0.6


def test_a_training_log_is_summarised_by_quarters_of_its_env_steps():
    log = [{"episode": i + 1, "env_steps": 10 * (i + 1), "steps": 10, "interventions": int(i < 2),
            "expert_steps": 4 if i < 2 else 0, "success": 1, "collision": 0} for i in range(8)]
    summary = tiv.training_summary(log)
    assert summary == {"env_steps": 80, "episodes": 8, "interventions": 2, "episodes_with": 2,
                       "expert_share_by_quarter": [40.0, 0.0, 0.0, 0.0]}
    with pytest.raises(ValueError, match=r"no episodes"):
        tiv.training_summary([])


def test_bad_protocols_and_no_trained_seed_are_refused_before_any_work(intervention_seeds):
    with pytest.raises(ValueError, match=r"episodes_per_area = 0"):
        tiv.run(episodes_per_area=0)
    intervention_seeds({})
    with pytest.raises(SystemExit, match=r"no seed of an intervention-trained pipeline is trained"):
        tiv.run(workers=1, episodes_per_area=1, layouts=1)


def test_the_tables_are_redrawn_from_their_records_alone(monkeypatch):
    record = {"set": "paper_scene", "goal_area": "near_cube", "index": 0, "seed": 1, "layout_seed": None,
              "success": True, "collision": False, "collision_with": None, "steps": 3, "path": [[7.8, 7.0, 2.0]],
              "length_over_rrt": 1.0, "course_error_deg": 1.0, "reason": "success"}
    training = {"env_steps": 80, "episodes": 8, "interventions": 2, "episodes_with": 2,
                "expert_share_by_quarter": [40.0, 0.0, 0.0, 0.0]}
    seed1 = tg.seed_label(tiv.LABEL, 1)
    raw = {"protocol": {"episodes_per_area": 1, "layouts": 1}, "fingerprint": "f",
           "rule": dataclasses.asdict(InterventionRule()), "policies": {tiv.LABEL: "a", seed1: "b"},
           "policy_keys": {tiv.LABEL: "k", seed1: "l"}, "training": {tiv.LABEL: training},
           "records": [{**record, "policy": tiv.LABEL}, {**record, "policy": seed1, "success": False}]}
    monkeypatch.setattr(tiv, "read_results", lambda: raw)
    monkeypatch.setattr(tiv.tcl.results, "read", lambda name: None)  # no table-colours records
    monkeypatch.setattr(tiv.tcl, "read_results", lambda: None)  # nor table-clearance's
    written = tiv.from_results()
    assert tiv.LABEL in written["seeds_md"].read_text()
    assert "| 0.7 | 0 |" in written["passes_md"].read_text() or "| 0.7 | 0.0 |" in written["passes_md"].read_text()
    training_table = written["training_md"].read_text()
    assert "| 80 | 8 | 2 | 25 | 40 | 0 | 0 | 0 |" in training_table.replace(".0 |", " |")
    monkeypatch.setattr(tiv, "read_results", lambda: None)
    assert tiv.from_results().startswith("skipped: no data/results/table_interventions.json")


def test_a_smoke_run_writes_the_tables_and_keeps_the_training_rows_without_the_run(monkeypatch, intervention_seeds):
    """The shipped randomised policy as seed 0, one episode per area and set, with a training log in its run
    folder; a rerun without the log (a clone has no data/runs) keeps the committed training rows and flies
    nothing."""
    folder = paths.shipped("checkpoints/hl_rlpd_randomised")
    intervention_seeds({interventions_hl: {0: folder}})
    run_folder = paths.run_dir(interventions_hl.train_config(0).run_name)
    log = [{"episode": i + 1, "env_steps": 5 * (i + 1), "steps": 5, "interventions": 1 - i % 2,
            "expert_steps": 2 * (1 - i % 2), "success": 0, "collision": 0} for i in range(4)]
    interventions_train._write_log(run_folder / interventions_train.LOG_FILE, log)
    result = tiv.run(workers=1, episodes_per_area=1, layouts=1)
    raw = result["raw"]
    assert result["records"] is None and len(raw["records"]) == 8 + 1 + 1
    assert raw["training"] == {tiv.LABEL: tiv.training_summary(log)} and raw["rule"]["trigger"] == 0.6
    assert raw["rules"][tiv.WIDE]["trigger"] == 0.8 and raw["rules"][tiv.LABEL] == raw["rule"]
    assert "| 20 | 4 | 2 | 50 |" in (paths.figures_dir() / "table_interventions_training.md").read_text() \
        .replace(".0 |", " |")
    (run_folder / interventions_train.LOG_FILE).unlink()

    def no_episode(*_, **__):
        raise AssertionError("a rerun must reuse the committed episodes")

    monkeypatch.setattr(tiv.tc.parallel, "run_episodes", no_episode)
    monkeypatch.setattr(tiv, "read_results", lambda: raw)
    build_checkpoint = paths.build_dir() / "table_interventions_checkpoint_smoke.jsonl"
    build_checkpoint.unlink()  # only the committed records are left
    again = tiv.run(workers=1, episodes_per_area=1, layouts=1)["raw"]
    assert again["training"] == raw["training"] and again["records"] == raw["records"]
    monkeypatch.setattr(tiv.tg, "policy_key", lambda folder: "another policy")
    assert tiv._training(raw, tiv._seeds()) == {}  # the committed rows belong to the policy that made them
