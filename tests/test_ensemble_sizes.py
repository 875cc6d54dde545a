"""``table-ensemble-sizes``: one committee of every trained seed per intervention pipeline (only where there
are more than three), targets counted per seeds-per-policy from the three results files under one protocol,
a real smoke run with its resume, and the tables redrawn from the records alone."""

from __future__ import annotations

import pytest

from paper_repro import paths
from paper_repro.experiments import interventions_hl, interventions_in_demos_hl, wide_interventions_hl
from paper_repro.experiments import table_ensemble_sizes as tes
from paper_repro.experiments import table_intervention_ensembles as tie
from paper_repro.experiments import table_interventions as ti
from paper_repro.experiments import table_seed_ensembles as tse
from paper_repro.experiments.seed_ensemble_episodes import Ensemble


def test_each_pipeline_with_more_than_three_seeds_is_one_committee_of_all_of_them(intervention_seeds, tmp_path):
    plain = {k: tmp_path / f"plain{k}" for k in (0, 1, 2, 4, 5, 7)}
    wide = {k: tmp_path / f"wide{k}" for k in (0, 1, 2)}  # three seeds: table-intervention-ensembles' size
    demos = {k: tmp_path / f"demos{k}" for k in (3, 4, 5, 6)}
    intervention_seeds({interventions_hl: plain, wide_interventions_hl: wide, interventions_in_demos_hl: demos})
    found = tes.committees()
    assert [(e.variant, e.seeds) for e in found] == [(ti.LABEL, (0, 1, 2, 4, 5, 7)), (ti.IN_DEMOS, (3, 4, 5, 6))]
    assert found[0].folders == tuple(plain.values())
    assert found[1].member_names() == [ti.row_name(k, ti.IN_DEMOS) for k in (3, 4, 5, 6)]


def test_too_few_seeds_is_an_error_that_names_the_command(intervention_seeds):
    intervention_seeds({interventions_hl: {k: paths.root() for k in range(3)}})
    with pytest.raises(SystemExit, match="train-hl-interventions"):
        tes.run(workers=1, episodes_per_area=1, layouts=1)


def test_bad_protocols_are_refused_before_any_work(monkeypatch):
    monkeypatch.setattr(tes, "committees", lambda: pytest.fail("nothing may be looked up first"))
    with pytest.raises(ValueError, match="layouts = -1 is not allowed"):
        tes.run(layouts=-1)
    with pytest.raises(ValueError, match=r"workers = 0 is not allowed"):
        tes.run(workers=0)


def _records(miss=(), policy=None):
    """One record per area of the paper's scene and per layout set, failing the keys in ``miss``."""
    layout = ti.seeds_layout()
    keys = [*layout.seen, *layout.unseen, *layout.layout_sets]
    out = [{"set": key if key in layout.layout_sets else "paper_scene",
            "goal_area": "behind_first" if key in layout.layout_sets else key, "index": 0,
            "success": key not in miss, "collision": key in miss, "length_over_rrt": 1.05, "course_error_deg": 7.0,
            "flown": [1, 0, 0, 0]} for key in keys]
    return [{**r, "policy": policy} for r in out] if policy else out


def _ensembles_file(protocol, committees):
    """A results file of ensembles {name: (variant, seeds, records)}."""
    return {"protocol": protocol,
            "ensembles": {name: {"variant": v, "seeds": list(s), "members": [f"m{k}" for k in s],
                                 "member_keys": [str(k) for k in s]} for name, (v, s, _) in committees.items()},
            "policy_keys": {}, "records": [r for name, (_, _, recs) in committees.items()
                                           for r in (dict(x, policy=name) for x in recs)]}


def test_targets_are_counted_per_seeds_per_policy_and_other_protocols_left_out():
    protocol = {"episodes_per_area": 1, "layouts": 1, "rule": "medoid", "size": 3}
    behind_cube = ti.seeds_layout().unseen[0]
    singles = {"protocol": protocol, "policies": {}, "policy_keys": {},
               "records": _records(policy=ti.LABEL) + _records((behind_cube,), ti.row_name(1))
               + _records((behind_cube, "held_out"), ti.row_name(2))}
    threes = _ensembles_file(protocol, {"t": (ti.LABEL, (0, 1, 2), _records((behind_cube,)))})
    everything = Ensemble(ti.LABEL, (0, 1, 2, 3), ()).name
    raw = _ensembles_file(protocol, {everything: (ti.LABEL, (0, 1, 2, 3), _records())})
    by_size = tes.targets_by_size(raw, singles, threes)
    assert by_size == {ti.LABEL: {1: [(8, 8), (7, 8), (6, 8)], 3: [(7, 8)], 4: [(8, 8)]}}
    rows = tes.size_rows(by_size)
    assert [row[1:5] for row in rows] == [[1, 3, "1 of 3", "8, 7, 6"], [3, 1, "0 of 1", "7"], [4, 1, "1 of 1", "8"]]
    other = {**protocol, "episodes_per_area": 20}
    assert tes.targets_by_size(raw, {**singles, "protocol": other}, {**threes, "protocol": other}) == \
        {ti.LABEL: {4: [(8, 8)]}}


def test_a_smoke_run_writes_both_tables_and_a_rerun_reuses_its_episodes(monkeypatch, intervention_seeds):
    """Four copies of a shipped intervention-trained seed as one pipeline's seeds 0-3, one episode per area and
    set; copies tie, so member 0 flies every step; the second run flies nothing."""
    shipped = next(iter(interventions_hl.VARIANT.seed_folders().values()))
    intervention_seeds({interventions_in_demos_hl: {k: shipped for k in range(4)}})
    monkeypatch.setattr(ti, "read_results", lambda: None)  # the shipped records are not of these copies
    monkeypatch.setattr(tie, "read_results", lambda: None)
    result = tes.run(workers=1, episodes_per_area=1, layouts=1)
    assert result["records"] is None  # smoke scale: no results file
    name = Ensemble(ti.IN_DEMOS, (0, 1, 2, 3), ()).name
    records = result["raw"]["records"]
    assert len(records) == 8 + 1 + 1 and {r["policy"] for r in records} == {name}
    assert all(r["flown"][1:] == [0, 0, 0] and r["flown"][0] >= 1 for r in records)
    sizes = (paths.figures_dir() / f"{tes.STEM}.md").read_text()
    assert ti.IN_DEMOS in sizes and "| 4 | 1 |" in sizes
    assert "every target" in (paths.figures_dir() / f"{tes.DETAIL}.md").read_text()

    def no_episode(*_, **__):
        raise AssertionError("a rerun must reuse the checkpoint's episodes")

    monkeypatch.setattr(tse.tc.parallel, "run_episodes", no_episode)
    assert tes.run(workers=1, episodes_per_area=1, layouts=1)["raw"]["records"] == records


def test_the_tables_are_redrawn_from_the_records_alone(monkeypatch):
    protocol = {"episodes_per_area": 1, "layouts": 1, "rule": "medoid", "size": 3}
    name = Ensemble(ti.WIDE, (0, 1, 2, 3), ()).name
    raw = _ensembles_file(protocol, {name: (ti.WIDE, (0, 1, 2, 3), _records(("held_out_capsule",)))})
    monkeypatch.setattr(tes, "read_results", lambda: raw)
    monkeypatch.setattr(ti, "read_results", lambda: None)  # no member records: their cells are dashes
    monkeypatch.setattr(tie, "read_results", lambda: None)
    written = tes.from_results()
    sizes, detail = written["md"].read_text(), written["detail_md"].read_text()
    assert f"| {ti.WIDE} | 4 | 1 | 0 of 1 | 7 |" in sizes
    assert "7 of 8 (87.5 %)" in detail and detail.count("—") >= 3
