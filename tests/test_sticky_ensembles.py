"""The sticky medoid: it starts on the medoid, keeps its member while that member stays central, leaves an
outlier for the medoid, forgets at reset; and ``table-sticky-ensembles``' ensembles, medoid records matched
by members and protocol, a real smoke run with its resume, and the table redrawn from records alone."""

from __future__ import annotations

import numpy as np
import pytest

from paper_repro import paths
from paper_repro.agents.high_level import policy as policy_lib, seed_ensemble as se
from paper_repro.agents.high_level import sticky_ensemble as sticky
from paper_repro.experiments import generalisation_seeds as gs, interventions_hl, interventions_in_demos_hl
from paper_repro.experiments import table_ensemble_sizes as tes
from paper_repro.experiments import table_intervention_ensembles as tie
from paper_repro.experiments import table_interventions as ti
from paper_repro.experiments import table_seed_ensembles as tse
from paper_repro.experiments import table_sticky_ensembles as tst
from paper_repro.experiments.seed_ensemble_episodes import Ensemble

# Five members: 0-2 agree closely, 3 a little off, 4 far out; member 1 is the medoid.
PROPOSALS = np.array([[0.50, 0.20, 0.0, 0.1], [0.52, 0.21, 0.0, 0.1], [0.54, 0.22, 0.0, 0.1],
                      [0.70, 0.35, 0.1, 0.2], [-0.6, -0.5, 0.3, -0.8]])


def test_the_first_step_flies_the_medoid_and_a_central_member_keeps_flying():
    assert sticky.sticky_index(PROPOSALS, None) == se.medoid_index(PROPOSALS) == 1
    for member in (0, 2):  # central, not the medoid: still followed
        assert sticky.sticky_index(PROPOSALS, member) == member
    for member in (3, 4):  # outside the central half: the medoid takes over
        assert sticky.sticky_index(PROPOSALS, member) == 1
    assert sticky.sticky_index(PROPOSALS[:1], 0) == 0  # a committee of one flies its member


def test_a_last_member_outside_the_committee_is_refused():
    with pytest.raises(ValueError, match=r"last member = 5 is not allowed; the committee has members 0..4"):
        sticky.sticky_index(PROPOSALS, 5)


def test_the_ensemble_follows_its_member_counts_switches_and_forgets_at_reset(monkeypatch):
    folder = paths.shipped("checkpoints/hl_rlpd_randomised")
    ensemble = sticky.load_sticky([folder] * 5)
    assert isinstance(ensemble, se.SeedEnsemble) and len(ensemble.members) == 5
    drifted = PROPOSALS.copy()
    drifted[1] = [0.9, 0.9, 0.5, 0.9]  # the first medoid wanders off; 2 is now the medoid
    steps = iter([PROPOSALS, PROPOSALS, drifted, PROPOSALS])
    monkeypatch.setattr(ensemble, "proposals", lambda observation: next(steps).astype(np.float32))
    flown = [ensemble.act_normalised({}) for _ in range(4)]
    np.testing.assert_allclose(flown[:2], PROPOSALS[[1, 1]], atol=1e-6)
    assert se.medoid_index(drifted) == 2 and np.allclose(flown[2], drifted[2], atol=1e-6)
    np.testing.assert_allclose(flown[3], PROPOSALS[2], atol=1e-6)  # 2 is still central: it stays, not back to 1
    assert ensemble.flown.tolist() == [0, 2, 2, 0, 0] and ensemble.switches == 1
    ensemble.reset()
    assert ensemble.last is None and ensemble.switches == 0 and ensemble.flown.tolist() == [0] * 5


def test_an_ensemble_of_copies_flies_exactly_its_member():
    from paper_repro.agents.high_level import evaluate
    from paper_repro.config import HighLevelEnvConfig

    folder = paths.shipped("checkpoints/hl_rlpd_randomised")
    member = policy_lib.load_policy(folder)
    env = evaluate.make_env(env_config=member.env_config(HighLevelEnvConfig(scenario="training_occluded")))
    try:
        obs, _ = env.reset(seed=5, options={"goal_area": "behind_cylinder"})
    finally:
        env.close()
    ensemble = sticky.load_sticky([folder, folder, folder])
    np.testing.assert_array_equal(ensemble.act(obs), member.act(obs))
    np.testing.assert_array_equal(ensemble.act(obs), member.act(obs))
    assert ensemble.flown.tolist() == [2, 0, 0] and ensemble.switches == 0


def test_the_ensembles_are_the_committees_then_the_threes(intervention_seeds, tmp_path):
    plain = {k: tmp_path / f"plain{k}" for k in range(4)}
    intervention_seeds({interventions_hl: plain})
    assert [(e.variant, e.seeds) for e in tst.ensembles()] == [(ti.LABEL, (0, 1, 2, 3)), (ti.LABEL, (0, 1, 2))]


def _records(miss=()):
    layout = ti.seeds_layout()
    keys = [*layout.seen, *layout.unseen, *layout.layout_sets]
    return [{"set": key if key in layout.layout_sets else "paper_scene",
             "goal_area": "behind_first" if key in layout.layout_sets else key, "index": 0,
             "success": key not in miss, "collision": key in miss, "length_over_rrt": 1.05, "course_error_deg": 7.0,
             "flown": [3, 0, 0], "switches": 1} for key in keys]


def _file(name, records, member_keys, per_area=1):
    return {"protocol": {"episodes_per_area": per_area, "layouts": 1, "rule": "r", "size": 3},
            "ensembles": {name: {"variant": ti.LABEL, "seeds": [0, 1, 2], "members": ["a", "b", "c"],
                                 "member_keys": member_keys}},
            "policy_keys": {}, "records": [{**r, "policy": name} for r in records]}


def test_the_table_sets_the_sticky_rule_beside_the_medoid_for_the_same_members(monkeypatch):
    name = Ensemble(ti.LABEL, (0, 1, 2), ()).name
    behind_cylinder = ti.seeds_layout().unseen[2]
    raw = _file(name, _records(), ["1", "2", "3"])
    monkeypatch.setattr(tst, "read_results", lambda: raw)
    monkeypatch.setattr(tie, "read_results", lambda: _file(name, _records((behind_cylinder,)), ["1", "2", "3"]))
    monkeypatch.setattr(tes, "read_results", lambda: None)
    text = tst.from_results()["md"].read_text()
    assert f"| {gs.EVERY_TARGET} | {name} | all 8 | 7 of 8 (87.5 %) | no | 8 of 8 (100 %) | yes |" in text
    assert "0/1 (0-79 %) | no | 1/1 (21-100 %) | yes" in text  # behind the cylinder
    assert "1" in text.split("Changes of the member followed")[1]
    for other in (_file(name, _records(), ["1", "2", "9"]), _file(name, _records(), ["1", "2", "3"], per_area=20)):
        monkeypatch.setattr(tie, "read_results", lambda other=other: other)  # other weights, or another protocol
        assert tst.medoid_records(raw, (tie.read_results(),)) == {}
        text = tst.from_results()["md"].read_text()
        assert f"| {gs.EVERY_TARGET} | {name} | all 8 | — | — | 8 of 8 (100 %) | yes |" in text


def test_bad_protocols_are_refused_before_any_work(monkeypatch):
    monkeypatch.setattr(tst, "ensembles", lambda: pytest.fail("nothing may be looked up first"))
    with pytest.raises(ValueError, match="episodes_per_area = 0 is not allowed"):
        tst.run(episodes_per_area=0)


def test_a_smoke_run_writes_the_table_and_a_rerun_reuses_its_episodes(monkeypatch, intervention_seeds):
    """Three copies of a shipped intervention-trained seed as one pipeline's seeds 0-2: one ensemble of three,
    no committee; copies tie, so member 0 flies every step and the followed member never changes."""
    shipped = next(iter(interventions_hl.VARIANT.seed_folders().values()))
    intervention_seeds({interventions_in_demos_hl: {k: shipped for k in range(3)}})
    result = tst.run(workers=1, episodes_per_area=1, layouts=1)
    assert result["records"] is None  # smoke scale: no results file
    records = result["raw"]["records"]
    assert len(records) == 8 + 1 + 1 and result["raw"]["protocol"]["rule"] == sticky.RULE
    assert all(r["switches"] == 0 and r["flown"][1:] == [0, 0] and r["flown"][0] >= 1 for r in records)
    assert "every target" in (paths.figures_dir() / f"{tst.STEM}.md").read_text()

    def no_episode(*_, **__):
        raise AssertionError("a rerun must reuse the checkpoint's episodes")

    monkeypatch.setattr(tse.tc.parallel, "run_episodes", no_episode)
    assert tst.run(workers=1, episodes_per_area=1, layouts=1)["raw"]["records"] == records
