"""Seed ensembles: the medoid vote, the members' own actions kept exactly, bad ensembles refused, and
``table-seed-ensembles``' groups, rows, records and resume."""

from __future__ import annotations

import json

import numpy as np
import pytest

from paper_repro import paths
from paper_repro.agents.high_level import policy as policy_lib, seed_ensemble as se
from paper_repro.config import ConfigError, HighLevelEnvConfig
from paper_repro.experiments import table_colours as tc, table_generalisation as tg
from paper_repro.experiments import table_seed_ensembles as tse


def test_the_medoid_flies_a_subgoal_of_the_majority_never_an_average():
    agreeing = np.array([[0.5, 0.2, 0.0, 0.1], [0.55, 0.25, 0.0, 0.1], [0.48, 0.22, 0.05, 0.12]])
    outlier = np.array([[-0.6, -0.5, 0.3, -0.8]])
    for position in range(4):  # wherever the outlier stands among the members
        proposals = np.insert(agreeing, position, outlier, axis=0)
        chosen = se.medoid_index(proposals)
        assert chosen != position and np.any(np.all(proposals[chosen] == agreeing, axis=1))
    left, right = np.array([0.6, 0.7, 0.0, 0.0]), np.array([0.6, -0.7, 0.0, 0.0])
    chosen = se.medoid_index(np.stack([left, right]))
    assert chosen == 0  # a tie goes to the lower member: one member's subgoal, not the obstacle between them
    np.testing.assert_allclose(se.mean_proposal(np.stack([left, right]))[:2], [0.6, 0.0], atol=1e-6)


def test_the_yaw_wraps_in_the_vote_and_in_the_mean():
    near_pi = np.array([[0.0, 0.0, 0.0, 0.98], [0.0, 0.0, 0.0, -0.98], [0.0, 0.0, 0.0, 0.3]])
    # +0.98 and -0.98 (headings of about +-176 deg) are 7 deg apart: the member at 0.3 is the outlier
    assert se.medoid_index(near_pi) in (0, 1)
    assert abs(se.differences(near_pi)[0, 1, se.YAW]) == pytest.approx(0.04)
    mean = se.mean_proposal(near_pi[:2])
    assert abs(abs(mean[se.YAW]) - 1.0) < 1e-6  # their circular mean points backwards, not forwards (0)


def test_bad_rules_and_empty_ensembles_are_refused_before_any_load(tmp_path):
    with pytest.raises(ValueError, match=r"ensemble rule = 'vote' is not allowed; choose one of medoid, mean"):
        se.load_ensemble([tmp_path], rule="vote")
    with pytest.raises(ValueError, match="at least one policy folder"):
        se.load_ensemble([])
    with pytest.raises(FileNotFoundError, match=str(tmp_path)):
        se.load_ensemble([tmp_path])


@pytest.fixture(scope="module")
def shipped_and_observation():
    """The shipped randomised policy and one observation of its env (the paper's scene)."""
    from paper_repro.agents.high_level import evaluate

    folder = paths.shipped("checkpoints/hl_rlpd_randomised")
    member = policy_lib.load_policy(folder)
    env = evaluate.make_env(env_config=member.env_config(HighLevelEnvConfig(scenario="training_occluded")))
    try:
        obs, _ = env.reset(seed=3, options={"goal_area": "behind_cube"})
    finally:
        env.close()
    return folder, member, obs


def test_an_ensemble_of_copies_flies_exactly_its_member(shipped_and_observation):
    folder, member, obs = shipped_and_observation
    ensemble = se.load_ensemble([folder, folder, folder])
    assert len(ensemble.groups) == 1  # one trunk: one feature pass
    np.testing.assert_array_equal(ensemble.proposals(obs), np.stack([member.act_normalised(obs)] * 3))
    np.testing.assert_array_equal(ensemble.act(obs), member.act(obs))
    assert ensemble.flown.tolist() == [1, 0, 0]
    ensemble.reset()
    assert ensemble.flown.tolist() == [0, 0, 0]
    assert ensemble.env_config().subgoal_reference == member.subgoal_reference
    mean = se.SeedEnsemble(ensemble.members, rule="mean")
    np.testing.assert_allclose(mean.act(obs), member.act(obs), atol=1e-5)


def test_members_acting_in_different_subgoal_frames_are_refused(shipped_and_observation):
    folder, member, _ = shipped_and_observation
    other = policy_lib.load_policy(folder)
    other.metadata["subgoal_reference"] = "pose" if member.subgoal_reference != "pose" else "held"
    with pytest.raises(ConfigError, match="different subgoal frames"):
        se.SeedEnsemble([member, other])


def test_each_pipelines_seeds_form_disjoint_groups_of_three_in_seed_order(monkeypatch, tmp_path):
    from paper_repro.experiments import randomised_hl

    monkeypatch.setattr(randomised_hl.paths, "shipped", lambda relative: tmp_path / relative)
    colours = tmp_path / "checkpoints" / "hl_rlpd_randomised_colours"
    gaps = tmp_path / "checkpoints" / "hl_rlpd_randomised_colours_gaps"
    made = [colours, *(colours.with_name(f"{colours.name}_seed{k}") for k in (1, 2, 3, 5, 6, 7)),
            *(gaps.with_name(f"{gaps.name}_seed{k}") for k in (1, 2))]  # the gaps' seed 0 is not trained
    for folder in made:
        folder.mkdir(parents=True)
        (folder / "policy.npz").write_bytes(b"")
    found = tse.ensembles()
    assert [(e.variant, e.seeds) for e in found] == [(tc.COLOURS, (0, 1, 2)), (tc.COLOURS, (3, 5, 6))]
    assert found[1].member_names() == [tg.seed_label(tc.COLOURS, k) for k in (3, 5, 6)]
    assert found[0].folders[0] == colours and found[0].name == f"{tc.COLOURS}, seeds 0, 1, 2"


def _record(set_name, area, success, flown=(2, 1, 0)):
    return {"set": set_name, "goal_area": area, "index": 0, "success": success, "collision": not success,
            "length_over_rrt": 1.05 if success else None, "course_error_deg": 7.0, "flown": list(flown)}


def _benchmark_records(success_of):
    """One record per row key of the benchmark (each area of the paper's scene, (b), (c))."""
    layout = tc.seeds_layout()
    areas = [*layout.seen, *layout.unseen]
    return ([_record("paper_scene", a, success_of(a)) for a in areas]
            + [_record(s, "behind_first", success_of(s)) for s in layout.layout_sets])


def test_rows_set_the_ensemble_beside_its_members_on_every_target():
    ensemble = tse.Ensemble(tc.COLOURS, (0, 1, 2), ())
    mine = _benchmark_records(lambda key: key != "behind_cube")
    members = {tc.COLOURS: _benchmark_records(lambda key: key != "near_cube"),
               tg.seed_label(tc.COLOURS, 1): _benchmark_records(lambda key: True),
               tg.seed_label(tc.COLOURS, 2): None}  # not in table-colours' records
    rows = tse.rows({ensemble.name: mine}, [ensemble], members)
    by_label = {row[0]: row for row in rows}
    assert by_label["(a) seen (3 areas)"][3:] == ["66.7, 100, —", None, "3/3 (44-100 %)", "yes"]
    assert by_label["(a) behind_cube (unseen)"][5:] == [f"0/1 ({0}-79 %)", "no"]
    last = rows[-1]
    assert last[0] == "every target (% of targets met)" and last[2] == "all 8"
    assert last[3] == "87.5, 100, —" and last[4] is None  # a member without records is not counted
    assert last[5] == "7 of 8 (87.5 %)" and last[6] == "no"


def test_members_records_count_only_for_the_same_weights_and_protocol(monkeypatch):
    colours = {"protocol": {"episodes_per_area": 20, "layouts": 100}, "policies": {tc.COLOURS: "x"},
               "policy_keys": {tc.COLOURS: "aaaa"},
               "records": [{**_record("paper_scene", "near_cube", True), "policy": tc.COLOURS},
                           {**_record(tc.ORANGE, "behind_cylinder", True), "policy": tc.COLOURS}]}
    monkeypatch.setattr(tse.results, "read", lambda name: colours)
    raw = {"protocol": {"episodes_per_area": 20, "layouts": 100},
           "ensembles": {"e": {"variant": tc.COLOURS, "seeds": [0], "members": ["x"], "member_keys": ["aaaa"]}}}
    assert [r["set"] for r in tse.members_of(raw)[tc.COLOURS]] == ["paper_scene"]  # the diagnostic's left out
    raw["ensembles"]["e"]["member_keys"] = ["bbbb"]  # retrained since table-colours measured it
    assert tse.members_of(raw)[tc.COLOURS] is None
    raw["ensembles"]["e"]["member_keys"], raw["protocol"]["layouts"] = ["aaaa"], 1
    assert tse.members_of(raw)[tc.COLOURS] is None


def test_bad_protocols_are_refused_before_any_work(monkeypatch):
    monkeypatch.setattr(tse, "ensembles", lambda: pytest.fail("nothing may be looked up first"))
    with pytest.raises(ValueError, match="episodes_per_area = 0 is not allowed"):
        tse.run(episodes_per_area=0)
    with pytest.raises(ValueError, match=r"workers = 0 is not allowed"):
        tse.run(workers=0)


def test_a_smoke_run_writes_the_table_and_a_rerun_reuses_its_episodes(monkeypatch, shipped_and_observation):
    """An ensemble of three copies of the shipped randomised policy, one episode per area and set; the
    second run flies nothing."""
    folder = shipped_and_observation[0]
    copies = tse.Ensemble(tc.PLAIN, (0, 1, 2), (folder, folder, folder))
    monkeypatch.setattr(tse, "ensembles", lambda: [copies])
    result = tse.run(workers=1, episodes_per_area=1, layouts=1)
    assert result["records"] is None  # smoke scale: no results file
    records = result["raw"]["records"]
    assert len(records) == 8 + 1 + 1 and {r["policy"] for r in records} == {copies.name}
    assert all(r["flown"][1:] == [0, 0] and r["flown"][0] >= 1 for r in records)  # copies tie: member 0 flies
    table = (paths.figures_dir() / "table_seed_ensembles.md").read_text()
    assert "every target" in table and copies.name in table
    checkpoint = paths.build_dir() / "table_seed_ensembles_checkpoint_smoke.jsonl"
    assert json.loads(checkpoint.read_text().splitlines()[0])["fingerprint"] == result["raw"]["fingerprint"]

    def no_episode(*_, **__):
        raise AssertionError("a rerun must reuse the checkpoint's episodes")

    monkeypatch.setattr(tse.tc.parallel, "run_episodes", no_episode)
    again = tse.run(workers=1, episodes_per_area=1, layouts=1)
    assert again["raw"]["records"] == records


def test_the_table_is_redrawn_from_its_records_alone(monkeypatch):
    raw = {"protocol": {"episodes_per_area": 1, "layouts": 1, "size": 3, "rule": "medoid"},
           "ensembles": {f"{tc.COLOURS}, seeds 0, 1, 2": {"variant": tc.COLOURS, "seeds": [0, 1, 2],
                                                         "members": ["a", "b", "c"], "member_keys": ["1", "2", "3"]}},
           "policy_keys": {}, "records": [{**r, "policy": f"{tc.COLOURS}, seeds 0, 1, 2"}
                                          for r in _benchmark_records(lambda key: True)]}
    monkeypatch.setattr(tse, "read_results", lambda: raw)
    written = tse.from_results()
    text = written["md"].read_text()
    assert "8 of 8 (100 %)" in text and "67 %, 33 %, 0 %" in text  # the HL steps each member flew
