"""Clearance shaping and expert interventions together (``train-hl-clearance-interventions``): the pipeline
is the colour twin's but for its names, and its training loop takes the interventions' steps in the
shaped env, storing the shaped rewards, with both settings kept in its run folder."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from paper_repro import paths
from paper_repro.agents.high_level import buffers, interventions_train
from paper_repro.agents.high_level.clearance import ClearancePenalty, ClearanceShaping
from paper_repro.agents.high_level.interventions import Intervener
from paper_repro.config import ConfigError
from paper_repro.experiments import clearance_hl, interventions_hl, randomised_hl
from paper_repro.experiments import clearance_interventions_hl as both
from paper_repro.experiments import table_generalisation as tg
from paper_repro.experiments import table_interventions as tiv


def test_the_pipeline_is_the_colour_twins_but_for_its_run_and_shipped_names():
    for seed in (0, 3):
        ours, twin = both.train_config(seed), randomised_hl.train_config(0, seed=seed, colours=True)
        assert dataclasses.replace(ours, run_name=twin.run_name) == twin  # the same env, agent, budget and seed
        others = {clearance_hl.train_config(seed).run_name, interventions_hl.train_config(seed).run_name}
        assert ours.run_name != twin.run_name and ours.run_name not in others
    assert both.shipped_name(0) == "hl_rlpd_randomised_colours_clearance_interventions"
    assert both.shipped_name(2) == "hl_rlpd_randomised_colours_clearance_interventions_seed2"
    assert (both.SHAPING, both.RULE) == (clearance_hl.SHAPING, interventions_hl.RULE)  # each alone's numbers
    with pytest.raises(ConfigError, match=r"seed = -1 is not allowed"):
        both.run(seed=-1)


def test_training_steps_the_shaped_env_stores_its_rewards_and_keeps_both_settings(monkeypatch):
    """A margin of 5 m makes the shaping charge nearly every step; the expert never takes over (the refused
    rows are test_interventions'), so the online buffer holds one row per training step, its shaped reward."""
    from paper_repro.demos import recorder
    from paper_repro.envs.high_level import HighLevelEnv

    shaping = ClearanceShaping(margin=5.0)
    monkeypatch.setattr(both, "SHAPING", shaping)
    monkeypatch.setattr(Intervener, "closest", lambda self, proposed, info: float("inf"))
    training_step, plain, shaped = [False], [], []
    real_act, real_plain_step, real_shaped_step = Intervener.act, HighLevelEnv.step, ClearancePenalty.step

    def act(self, proposed, info):  # called before each training step only (evaluations fly the policy alone)
        training_step[0] = True
        return real_act(self, proposed, info)

    def plain_step(self, action):
        out = real_plain_step(self, action)
        if training_step[0]:
            plain.append(out[1])
        return out

    def shaped_step(self, action):
        out = real_shaped_step(self, action)
        if training_step[0]:
            shaped.append(out[1])
            training_step[0] = False
        return out

    monkeypatch.setattr(Intervener, "act", act)
    monkeypatch.setattr(HighLevelEnv, "step", plain_step)
    monkeypatch.setattr(ClearancePenalty, "step", shaped_step)
    hl = both.train_config(0)
    demo_cfg = randomised_hl.demo_config(0, colours=True)
    demo_env = recorder.make_env("pd", demo_cfg.fog_density, demo_cfg.noise, recorder.demo_env_config(demo_cfg))
    env = HighLevelEnv(hl.env, controller="pd")
    try:
        summary = both.run(0, fresh=True, demo_env=demo_env, env=env, allow_random_trunk=True, progress=False)
        monkeypatch.setattr(both, "SHAPING", ClearanceShaping())
        with pytest.raises(ConfigError, match=r"trained with clearance shaping \{'margin': 5.0, 'weight': 20.0\}"):
            both.run(0, demo_env=demo_env, env=env, allow_random_trunk=True, progress=False)  # a resume
    finally:
        demo_env.close()
        env.close()
    run_folder = paths.run_dir(hl.run_name)
    online = buffers.FeatureBuffer.load(run_folder / "checkpoint" / "online_buffer", "online buffer")
    assert len(online) == len(shaped) == len(plain) == summary["env_steps"] and summary["interventions"] == 0
    np.testing.assert_allclose(online.arrays["rewards"][:len(online)], shaped, rtol=1e-6, atol=1e-6)
    assert all(s <= p + 1e-9 for s, p in zip(shaped, plain)) and any(s < p - 1e-6 for s, p in zip(shaped, plain))
    assert json.loads((run_folder / clearance_hl.SHAPING_FILE).read_text()) == summary["shaping"] \
        == {"margin": 5.0, "weight": 20.0}
    assert json.loads((run_folder / interventions_train.RULE_FILE).read_text()) == both.RULE.settings()
    shipped = both.shipped_dir(0)
    assert (shipped / "policy.npz").exists() and shipped.name == "hl_rlpd_randomised_colours_clearance_interventions"


def test_the_table_flies_both_intervention_pipelines_and_names_the_shaping_only_with_its_seeds(intervention_seeds,
                                                                                              tmp_path):
    intervention_seeds({interventions_hl: {0: tmp_path / "a", 2: tmp_path / "b"}, both: {1: tmp_path / "c"}})
    assert tiv.policy_dirs() == {tiv.LABEL: tmp_path / "a", tg.seed_label(tiv.LABEL, 2): tmp_path / "b",
                                 tg.seed_label(tiv.BOTH, 1): tmp_path / "c"}
    assert tiv.seeds_layout().variants[-4:] == (tiv.LABEL, tiv.BOTH, tiv.WIDE, tiv.IN_DEMOS)
    raw = {"policies": {tiv.LABEL: "a"}, "shaping": {"margin": 1.0, "weight": 20.0}}
    assert tiv.both(raw) == "" and tiv.both({**raw, "policies": {tiv.LABEL: "a", tiv.BOTH: "b"}}).startswith(
        f" {tiv.BOTH}: the same, trained with the clearance-shaped twin's reward as well")
    assert tiv.both({"policies": {tiv.BOTH: "b"}}) == ""  # records made before the shaping was recorded
