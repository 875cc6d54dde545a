"""``table-intervention-ensembles``: the intervention pipelines' seeds in disjoint groups of three, their
members' records taken from table-interventions' only for the same weights and protocol, a real smoke
run with its resume, and the table redrawn from its records alone."""

from __future__ import annotations

import json

import pytest

from paper_repro import paths
from paper_repro.experiments import interventions_hl, interventions_in_demos_hl, wide_interventions_hl
from paper_repro.experiments import table_generalisation as tg
from paper_repro.experiments import table_intervention_ensembles as tie
from paper_repro.experiments import table_interventions as ti
from paper_repro.experiments import table_seed_ensembles as tse
from paper_repro.experiments.seed_ensemble_episodes import Ensemble


def test_each_pipelines_seeds_form_disjoint_groups_of_three_in_seed_order(intervention_seeds, tmp_path):
    plain = {k: tmp_path / f"plain{k}" for k in (0, 1, 2, 4, 5, 6, 7)}
    wide = {k: tmp_path / f"wide{k}" for k in (1, 2)}  # two seeds: no ensemble
    demos = {k: tmp_path / f"demos{k}" for k in (3, 4, 5)}
    intervention_seeds({interventions_hl: plain, wide_interventions_hl: wide, interventions_in_demos_hl: demos})
    found = tie.ensembles()
    assert [(e.variant, e.seeds) for e in found] == [(ti.LABEL, (0, 1, 2)), (ti.LABEL, (4, 5, 6)),
                                                     (ti.IN_DEMOS, (3, 4, 5))]  # plain seed 7: left out
    assert found[1].folders == (plain[4], plain[5], plain[6])
    assert found[2].member_names() == [ti.row_name(k, ti.IN_DEMOS) for k in (3, 4, 5)]  # their rows there
    assert found[0].member_names()[0] == ti.LABEL


def _record(set_name, area, success):
    return {"set": set_name, "goal_area": area, "index": 0, "success": success, "collision": not success,
            "length_over_rrt": 1.05 if success else None, "course_error_deg": 7.0, "flown": [1, 1, 0]}


def test_members_records_come_from_table_interventions_for_the_same_weights_and_protocol(monkeypatch):
    member = ti.row_name(1, ti.IN_DEMOS)
    measured = {"protocol": {"episodes_per_area": 20, "layouts": 100}, "policies": {member: "x"},
                "policy_keys": {member: "aaaa"},
                "records": [{**_record("paper_scene", "near_cube", True), "policy": member}]}
    monkeypatch.setattr(ti, "read_results", lambda: measured)
    monkeypatch.setattr(tse.results, "read", lambda name: pytest.fail("members are not table-colours' seeds"))
    raw = {"protocol": {"episodes_per_area": 20, "layouts": 100},
           "ensembles": {"e": {"variant": ti.IN_DEMOS, "seeds": [1], "members": ["x"], "member_keys": ["aaaa"]}}}
    assert [r["goal_area"] for r in tie.members_of(raw)[member]] == ["near_cube"]
    raw["ensembles"]["e"]["member_keys"] = ["bbbb"]  # retrained since table-interventions flew it
    assert tie.members_of(raw)[member] is None
    raw["ensembles"]["e"]["member_keys"], raw["protocol"]["episodes_per_area"] = ["aaaa"], 1
    assert tie.members_of(raw)[member] is None


def test_bad_protocols_are_refused_before_any_work(monkeypatch):
    monkeypatch.setattr(tie, "ensembles", lambda: pytest.fail("nothing may be looked up first"))
    with pytest.raises(ValueError, match="layouts = -1 is not allowed"):
        tie.run(layouts=-1)
    with pytest.raises(ValueError, match=r"workers = 0 is not allowed"):
        tie.run(workers=0)


def test_no_trained_ensemble_is_an_error_that_names_the_command(intervention_seeds):
    intervention_seeds({interventions_hl: {0: paths.root(), 1: paths.root()}})  # two seeds only
    with pytest.raises(SystemExit, match="train-hl-interventions"):
        tie.run(workers=1, episodes_per_area=1, layouts=1)


def test_a_smoke_run_writes_the_table_and_a_rerun_reuses_its_episodes(monkeypatch, intervention_seeds):
    """Three copies of a shipped intervention-trained seed as one pipeline's seeds 0-2, one episode per area
    and set; copies tie, so member 0 flies every step; the second run flies nothing."""
    shipped = next(iter(interventions_hl.VARIANT.seed_folders().values()))
    intervention_seeds({interventions_in_demos_hl: {0: shipped, 1: shipped, 2: shipped}})
    result = tie.run(workers=1, episodes_per_area=1, layouts=1)
    assert result["records"] is None  # smoke scale: no results file
    name = Ensemble(ti.IN_DEMOS, (0, 1, 2), ()).name
    records = result["raw"]["records"]
    assert len(records) == 8 + 1 + 1 and {r["policy"] for r in records} == {name}
    assert all(r["flown"][1:] == [0, 0] and r["flown"][0] >= 1 for r in records)
    assert result["raw"]["ensembles"][name]["member_keys"] == [tg.policy_key(shipped)] * 3
    table = (paths.figures_dir() / f"{tie.STEM}.md").read_text()
    assert "every target" in table and name in table and "data/results/table_interventions.json" in table
    checkpoint = paths.build_dir() / f"{tie.STEM}_checkpoint_smoke.jsonl"
    assert json.loads(checkpoint.read_text().splitlines()[0])["fingerprint"] == result["raw"]["fingerprint"]

    def no_episode(*_, **__):
        raise AssertionError("a rerun must reuse the checkpoint's episodes")

    monkeypatch.setattr(tse.tc.parallel, "run_episodes", no_episode)
    assert tie.run(workers=1, episodes_per_area=1, layouts=1)["raw"]["records"] == records


def test_the_table_is_redrawn_from_its_records_alone(monkeypatch):
    layout = tse.tc.seeds_layout()
    name = Ensemble(ti.LABEL, (0, 1, 2), ()).name
    own = [_record("paper_scene", a, True) for a in (*layout.seen, *layout.unseen)] + \
        [_record(s, "behind_first", s != "held_out_capsule") for s in layout.layout_sets]
    raw = {"protocol": {"episodes_per_area": 1, "layouts": 1, "size": 3, "rule": "medoid"},
           "ensembles": {name: {"variant": ti.LABEL, "seeds": [0, 1, 2], "members": ["a", "b", "c"],
                                "member_keys": ["1", "2", "3"]}},
           "policy_keys": {}, "records": [{**r, "policy": name} for r in own]}
    monkeypatch.setattr(tie, "read_results", lambda: raw)
    monkeypatch.setattr(ti, "read_results", lambda: None)  # no member records: their cells are dashes
    text = tie.from_results()["md"].read_text()
    assert "7 of 8 (87.5 %)" in text and "50 %, 50 %, 0 %" in text  # (c) missed; the HL steps each member flew
    assert text.count("—") >= 3
