"""Expert interventions with a wider take-over margin (``train-hl-wide-interventions``): the pipeline is
the intervention-trained colour twin's but for its names and its trigger, the trigger decides which
subgoals the expert refuses, and the run keeps its rule."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from paper_repro import paths
from paper_repro.agents.high_level import interventions_train
from paper_repro.agents.high_level.interventions import Intervener
from paper_repro.config import ConfigError
from paper_repro.experiments import clearance_interventions_hl, interventions_hl, randomised_hl
from paper_repro.experiments import table_generalisation as tg
from paper_repro.experiments import table_interventions as tiv
from paper_repro.experiments import wide_interventions_hl as wide
from paper_repro.scenario import get_scenario


def test_the_pipeline_is_the_intervention_twins_but_for_its_names_and_trigger():
    for seed in (0, 3):
        ours, twin = wide.train_config(seed), randomised_hl.train_config(0, seed=seed, colours=True)
        assert dataclasses.replace(ours, run_name=twin.run_name) == twin  # the same env, agent, budget and seed
        others = {twin.run_name, interventions_hl.train_config(seed).run_name,
                  clearance_interventions_hl.train_config(seed).run_name}
        assert ours.run_name not in others
    assert wide.shipped_name(0) == "hl_rlpd_randomised_colours_wide_interventions"
    assert wide.shipped_name(2) == "hl_rlpd_randomised_colours_wide_interventions_seed2"
    assert wide.RULE.trigger == wide.TRIGGER > interventions_hl.RULE.trigger
    assert dataclasses.replace(wide.RULE, trigger=interventions_hl.RULE.trigger) == interventions_hl.RULE  # one change
    with pytest.raises(ConfigError, match=r"seed = -1 is not allowed"):
        wide.run(seed=-1)


def test_a_subgoal_passing_between_the_two_triggers_is_refused_by_the_wide_rule_only():
    """The paper's cube spans x in [8.5, 11.5], y in [5.5, 8.5]: from (7, 4.8) facing +x, a subgoal 1.9 m ahead
    ends 0.7 m below the cube's face."""
    pose = np.array([7.0, 4.8, 2.0, 0.0, 0.0, 0.0])
    info = {"pose": pose, "subgoal_frame": pose.copy(), "goal": np.array([14.0, 4.8, 2.0, 0.0, 0.0, 0.0])}
    along = np.array([1.9, 0.0, 0.0, 0.0], np.float32)
    narrow, wider = Intervener(interventions_hl.RULE), Intervener(wide.RULE)
    for intervener in (narrow, wider):
        intervener.reset(get_scenario("training"))
    assert narrow.closest(along, info) == pytest.approx(0.7, abs=1e-9)
    flown, by_expert, _ = narrow.act(along, info)
    assert not by_expert and np.array_equal(flown, along)
    flown, by_expert, started = wider.act(along, info)
    assert by_expert and started and wider.interventions == 1
    assert wider.closest(flown, info) >= wide.TRIGGER  # the expert's subgoal keeps the wider margin


def test_training_keeps_the_wide_rule_and_refuses_a_resume_with_the_narrow_one(monkeypatch):
    from paper_repro.demos import recorder
    from paper_repro.envs.high_level import HighLevelEnv

    hl = wide.train_config(0)
    demo_cfg = randomised_hl.demo_config(0, colours=True)
    demo_env = recorder.make_env("pd", demo_cfg.fog_density, demo_cfg.noise, recorder.demo_env_config(demo_cfg))
    env = HighLevelEnv(hl.env, controller="pd")
    try:
        summary = wide.run(0, fresh=True, demo_env=demo_env, env=env, allow_random_trunk=True, progress=False)
        monkeypatch.setattr(wide, "RULE", interventions_hl.RULE)
        with pytest.raises(ConfigError, match=r"trained with the intervention rule \{'trigger': 0.8, "):
            wide.run(0, demo_env=demo_env, env=env, allow_random_trunk=True, progress=False)  # a resume
    finally:
        demo_env.close()
        env.close()
    run_folder = paths.run_dir(hl.run_name)
    kept = json.loads((run_folder / interventions_train.RULE_FILE).read_text())
    assert kept == summary["intervention_rule"] == {"trigger": 0.8, "hold": 2, "penalty": True}
    assert json.loads((run_folder / "config.json").read_text())["interventions"]["trigger"] == 0.8
    shipped = wide.shipped_dir(0)
    assert (shipped / "policy.npz").exists() and shipped.name == "hl_rlpd_randomised_colours_wide_interventions"


def test_the_table_flies_the_wide_pipeline_and_names_its_trigger_only_with_its_seeds(intervention_seeds, tmp_path):
    intervention_seeds({interventions_hl: {0: tmp_path / "a"}, wide: {0: tmp_path / "w", 1: tmp_path / "x"}})
    assert tiv.policy_dirs() == {tiv.LABEL: tmp_path / "a", tiv.WIDE: tmp_path / "w",
                                 tg.seed_label(tiv.WIDE, 1): tmp_path / "x"}
    assert tiv.WIDE == "randomised colours + expert interventions (0.8 m trigger)"
    assert tiv.seeds_layout().variants[-4:] == (tiv.LABEL, tiv.BOTH, tiv.WIDE, tiv.IN_DEMOS)
    rules = {tiv.WIDE: dataclasses.asdict(wide.RULE)}
    assert tiv.wide({"policies": {tiv.LABEL: "a"}, "rules": rules}) == ""
    assert tiv.wide({"policies": {tiv.WIDE: "w"}, "rules": rules}).startswith(
        f" {tiv.WIDE}: the same rule with the expert taking over from 0.8 m")
    assert tiv.wide({"policies": {tiv.WIDE: "w"}}) == ""  # records made before the rules were recorded
