"""The expert's steps in the demos' half of every batch (``train-hl-interventions-in-demos``, HIL-SERL): the
batch draws its demo half from the demos and the expert's online rows only, the run lists those rows and finds
them again on resume, and the pipeline is the intervention-trained twin's but for that one change."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from paper_repro import paths
from paper_repro.agents.high_level import buffers, interventions_train
from paper_repro.agents.high_level import policy as policy_lib
from paper_repro.agents.high_level.interventions import Intervener, InterventionRule
from paper_repro.config import ConfigError
from paper_repro.experiments import interventions_hl, randomised_hl
from paper_repro.experiments import interventions_in_demos_hl as in_demos
from paper_repro.experiments import table_generalisation as tg
from paper_repro.experiments import table_interventions as tiv
from paper_repro.experiments.twin_variant import demo_config

SHAPES = {"camera": (1, 1, 2), "sonar": (1, 1, 2)}


def _buffer(rows: int, first_reward: float, name: str) -> buffers.FeatureBuffer:
    """``rows`` transitions whose reward, action and state all carry the row's number (plus ``first_reward``)."""
    buffer = buffers.FeatureBuffer(rows, SHAPES, views=1, name=name)
    ids = first_reward + np.arange(rows, dtype=np.float32)
    obs = {"camera": np.zeros((rows, 1, 1, 1, 2), np.float16), "sonar": np.zeros((rows, 1, 1, 1, 2), np.float16),
           "state": np.repeat(ids[:, None], 21, axis=1)}
    buffer.add_batch(obs, np.repeat(ids[:, None], 4, axis=1), ids, np.zeros(rows, bool), obs)
    return buffer


def test_the_demo_half_draws_from_the_demos_and_the_expert_rows_only():
    demos, online = _buffer(30, -1000.0, "demos"), _buffer(100, 1.0, "online")  # demo rewards < 0, online row + 1
    expert = np.array([5, 17, 42])
    batch = interventions_train.mixed_batch(demos, online, expert, np.random.default_rng(0), 4000)
    demo_half, online_half = batch["rewards"][0::2], batch["rewards"][1::2]
    from_expert = demo_half > 0
    assert set(demo_half[from_expert]) == {6.0, 18.0, 43.0}  # the expert's rows, never another online row
    assert set(demo_half[~from_expert]) <= set(-1000.0 + np.arange(30))
    assert from_expert.mean() == pytest.approx(3 / 33, abs=0.03)  # uniform over demos and expert rows together
    assert len(set(online_half)) > 90 and online_half.min() >= 1.0  # the other half: the whole online buffer
    for key in ("actions", "observations", "next_observations"):  # each row whole, from one buffer
        rows = batch[key]["state"] if key != "actions" else batch[key]
        np.testing.assert_array_equal(rows[:, 0], batch["rewards"])
    with pytest.raises(buffers.BufferError, match=r"rows = 7 must be even"):
        interventions_train.mixed_batch(demos, online, expert, np.random.default_rng(0), 7)


def test_without_expert_rows_the_batch_is_rlpds_symmetric_one_draw_for_draw():
    demos, online = _buffer(30, -1000.0, "demos"), _buffer(100, 1.0, "online")
    mixed = interventions_train.mixed_batch(demos, online, np.array([], np.int64), np.random.default_rng(3), 64)
    plain = buffers.symmetric_batch(demos, online, np.random.default_rng(3), 64)
    np.testing.assert_array_equal(mixed["rewards"], plain["rewards"])
    np.testing.assert_array_equal(mixed["observations"]["state"], plain["observations"]["state"])


def test_the_rule_keeps_its_old_form_unless_the_expert_rows_join_the_demos():
    assert InterventionRule().settings() == {"trigger": 0.6, "hold": 2, "penalty": True}  # as older runs kept it
    assert in_demos.RULE.settings() == {"trigger": 0.6, "hold": 2, "penalty": True, "into_demos": True}
    assert dataclasses.replace(in_demos.RULE, into_demos=False) == interventions_hl.RULE  # the one change
    with pytest.raises(TypeError, match=r"InterventionRule.into_demos = 'yes' is not allowed: True or False"):
        InterventionRule(into_demos="yes")


def test_the_pipeline_is_the_intervention_twins_but_for_its_names():
    for seed in (0, 2):
        ours, twin = in_demos.train_config(seed), interventions_hl.train_config(seed)
        assert dataclasses.replace(ours, run_name=twin.run_name) == twin
        assert ours.run_name != twin.run_name
    assert in_demos.shipped_name(1) == "hl_rlpd_randomised_colours_interventions_in_demos_seed1"
    with pytest.raises(ConfigError, match=r"seed = -1 is not allowed"):
        in_demos.run(seed=-1)


def test_a_buffer_that_could_overwrite_an_expert_row_is_refused_before_any_write():
    hl = dataclasses.replace(in_demos.train_config(0), run_name="too_small_for_expert_rows")
    small = dataclasses.replace(hl, buffer_capacity=2 * hl.total_env_steps - 1)
    with pytest.raises(ConfigError, match=rf"buffer_capacity = {small.buffer_capacity}: .*at least 2 x "
                                          rf"total_env_steps = {2 * hl.total_env_steps}"):
        interventions_train.train(small, in_demos.RULE, progress=False)
    assert not paths.run_dir(hl.run_name, make=False).exists()
    interventions_train.check_capacity(small, interventions_hl.RULE)  # without into_demos: any capacity


def test_training_lists_the_expert_rows_feeds_them_to_the_demo_half_and_finds_them_on_resume(monkeypatch):
    """Every other proposal is refused (the expert flies it and the next step): the listed rows are exactly
    the expert's flown rows in the online buffer, the batches draw on them, and a resume with a bigger budget
    keeps them, drops a row written after the checkpoint (the moment a kill could leave one), and adds more."""
    from paper_repro.demos import recorder
    from paper_repro.envs.high_level import HighLevelEnv

    calls = []

    def closest(self, proposed, info):  # every other proposal that is asked about runs into an obstacle
        calls.append(proposed)
        return 0.0 if len(calls) % 2 else 10.0

    monkeypatch.setattr(Intervener, "closest", closest)
    flown = []  # (action, by the expert) of each training step
    real_act = Intervener.act

    def act(self, proposed, info):
        out = real_act(self, proposed, info)
        flown.append((np.asarray(out[0], np.float32), out[1]))
        return out

    monkeypatch.setattr(Intervener, "act", act)
    drawn = []  # the number of expert rows each batch could draw on
    real_batch = interventions_train.mixed_batch

    def mixed_batch(demos, online, expert_rows, rng, rows):
        drawn.append(len(expert_rows))
        return real_batch(demos, online, expert_rows, rng, rows)

    monkeypatch.setattr(interventions_train, "mixed_batch", mixed_batch)
    hl = in_demos.train_config(0)
    demo_cfg = randomised_hl.demo_config(0, colours=True)
    demo_env = recorder.make_env("pd", demo_cfg.fog_density, demo_cfg.noise, recorder.demo_env_config(demo_cfg))
    env = HighLevelEnv(hl.env, controller="pd")
    run_folder = paths.run_dir(hl.run_name)
    try:
        summary = in_demos.run(0, fresh=True, demo_env=demo_env, env=env, allow_random_trunk=True, progress=False)
        listed = interventions_train.read_log(run_folder / interventions_train.EXPERT_ROWS_FILE)
        online = buffers.FeatureBuffer.load(run_folder / "checkpoint" / "online_buffer", "online buffer")
        low, high = env.action_space.low, env.action_space.high
        expert_actions = [policy_lib.to_normalised(a, low, high) for a, by_expert in flown if by_expert]
        assert len(listed) == summary["expert_steps"] == summary["expert_rows_in_demo_half"] == len(expert_actions) > 0
        rows = [r["row"] for r in listed]
        np.testing.assert_allclose(online.arrays["actions"][rows], expert_actions, atol=1e-6)
        assert max(drawn) == len(listed) and drawn == sorted(drawn)
        assert json.loads((run_folder / interventions_train.RULE_FILE).read_text())["into_demos"] is True

        stale = {"env_steps": 10 ** 9, "row": 0}  # written after the last checkpoint, then killed
        interventions_train._write_log(run_folder / interventions_train.EXPERT_ROWS_FILE, [*listed, stale],
                                       interventions_train.EXPERT_ROW_FIELDS)
        longer = dataclasses.replace(hl, total_env_steps=hl.total_env_steps + 8)
        interventions_train.train(longer, in_demos.RULE, demo_config().expert, demo_path=summary["demos_path"],
                                  env=env, allow_random_trunk=True, progress=False)
        resumed = interventions_train.read_log(run_folder / interventions_train.EXPERT_ROWS_FILE)
        assert resumed[:len(listed)] == listed and stale not in resumed and len(resumed) > len(listed)
        with pytest.raises(ConfigError, match=r"trained with the intervention rule .*'into_demos': True"):
            interventions_train.train(longer, interventions_hl.RULE, demo_config().expert,
                                      demo_path=summary["demos_path"], env=env, allow_random_trunk=True,
                                      progress=False)
    finally:
        demo_env.close()
        env.close()
    shipped = in_demos.shipped_dir(0)
    assert (shipped / "policy.npz").exists() and shipped.name == "hl_rlpd_randomised_colours_interventions_in_demos"
    kept = interventions_train.read_log(shipped / interventions_train.LOG_FILE)  # the first run's, beside its policy
    assert sum(r["expert_steps"] for r in kept) == summary["expert_steps"]
    assert kept[-1]["env_steps"] == summary["env_steps"]


def test_the_table_flies_the_pipeline_and_names_it_only_with_its_seeds(intervention_seeds, tmp_path):
    intervention_seeds({in_demos: {0: tmp_path / "d", 3: tmp_path / "e"}})
    assert tiv.policy_dirs() == {tiv.IN_DEMOS: tmp_path / "d", tg.seed_label(tiv.IN_DEMOS, 3): tmp_path / "e"}
    assert tiv.IN_DEMOS == "randomised colours + expert interventions (expert steps in the demo half)"
    assert tiv.seeds_layout().variants == (tiv.BASELINE, tiv.CLEARANCE, tiv.LABEL, tiv.BOTH, tiv.WIDE, tiv.IN_DEMOS)
    rules = {tiv.IN_DEMOS: in_demos.RULE.settings()}
    assert tiv.in_demos({"policies": {tiv.LABEL: "a"}, "rules": rules}) == ""
    assert tiv.in_demos({"policies": {tiv.IN_DEMOS: "d"}, "rules": rules}).startswith(
        f" {tiv.IN_DEMOS}: the same rule, with every step the expert flew also drawn into the demos' half")


def test_a_seeds_training_row_comes_from_the_log_shipped_beside_it_when_its_run_is_gone(intervention_seeds, tmp_path):
    shipped, run_folder = tmp_path / "shipped", tmp_path / "run"
    shipped.mkdir()
    run_folder.mkdir()
    log = [{"episode": 1, "env_steps": 40, "steps": 40, "interventions": 2, "expert_steps": 4, "success": 1,
            "collision": 0}, {"episode": 2, "env_steps": 80, "steps": 40, "interventions": 0, "expert_steps": 0,
                              "success": 0, "collision": 1}]
    interventions_train._write_log(run_folder / interventions_train.LOG_FILE, log)
    interventions_hl.keep_log(run_folder, shipped)
    intervention_seeds({in_demos: {1: shipped}})
    seed1 = tg.seed_label(tiv.IN_DEMOS, 1)
    assert not paths.run_dir(in_demos.train_config(1).run_name, make=False).exists()  # no run here
    assert tiv._training(None, tiv._seeds()) == {seed1: tiv.training_summary(log)}
    (shipped / interventions_train.LOG_FILE).unlink()
    assert tiv._training(None, tiv._seeds()) == {}  # neither the run nor a kept log: no row
