"""``table-ensemble-draws``: seeded draws of groups of three among the groups table-intervention-ensembles
does not fly, targets counted for the disjoint and the drawn groups under one protocol, a real smoke run
with its resume, and the tables redrawn from the records alone."""

from __future__ import annotations

import itertools

import pytest

from paper_repro import paths
from paper_repro.experiments import interventions_hl, interventions_in_demos_hl, wide_interventions_hl
from paper_repro.experiments import table_ensemble_draws as ted
from paper_repro.experiments import table_intervention_ensembles as tie
from paper_repro.experiments import table_interventions as ti
from paper_repro.experiments import table_seed_ensembles as tse
from paper_repro.experiments.seed_ensemble_episodes import Ensemble
from test_ensemble_sizes import _ensembles_file, _records


def test_draws_are_seeded_groups_of_three_that_the_disjoint_table_does_not_fly(intervention_seeds, tmp_path):
    plain = {k: tmp_path / f"plain{k}" for k in (0, 1, 2, 4, 5, 7)}
    wide = {k: tmp_path / f"wide{k}" for k in (0, 1, 2)}  # one group of three, and table-intervention-ensembles flies it
    demos = {k: tmp_path / f"demos{k}" for k in (3, 4, 5, 6)}
    intervention_seeds({interventions_hl: plain, wide_interventions_hl: wide, interventions_in_demos_hl: demos})
    found = ted.draws(per_pipeline=2, seed=5)
    assert found == ted.draws(per_pipeline=2, seed=5)  # same seeds trained, same draws
    assert [e.variant for e in found] == [ti.LABEL, ti.LABEL, ti.IN_DEMOS, ti.IN_DEMOS]
    disjoint = {(e.variant, e.seeds) for e in tie.ensembles()}
    assert (ti.LABEL, (0, 1, 2)) in disjoint and (ti.IN_DEMOS, (3, 4, 5)) in disjoint
    for ensemble in found:
        assert (ensemble.variant, ensemble.seeds) not in disjoint and list(ensemble.seeds) == sorted(ensemble.seeds)
        source = plain if ensemble.variant == ti.LABEL else demos
        assert ensemble.folders == tuple(source[s] for s in ensemble.seeds)
    assert len({e.name for e in found}) == 4  # without replacement
    # Four seeds give four groups, one of them disjoint: asking for more draws than the other three gives those three.
    everything = [e.seeds for e in ted.draws(per_pipeline=10) if e.variant == ti.IN_DEMOS]
    assert everything == [g for g in itertools.combinations((3, 4, 5, 6), 3) if g != (3, 4, 5)]


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_a_bad_number_of_draws_is_refused(bad):
    with pytest.raises(ValueError, match=rf"per_pipeline = {bad!r} is not allowed"):
        ted.draws(per_pipeline=bad)


def test_no_group_to_draw_is_an_error_that_names_the_command(intervention_seeds):
    intervention_seeds({interventions_hl: {k: paths.root() for k in range(3)}})  # its one group is the disjoint one
    with pytest.raises(SystemExit, match="train-hl-interventions"):
        ted.run(workers=1, episodes_per_area=1, layouts=1)


def test_bad_protocols_are_refused_before_any_work(monkeypatch):
    monkeypatch.setattr(ted, "draws", lambda: pytest.fail("nothing may be looked up first"))
    with pytest.raises(ValueError, match="layouts = -1 is not allowed"):
        ted.run(layouts=-1)
    with pytest.raises(ValueError, match=r"workers = 0 is not allowed"):
        ted.run(workers=0)


def test_targets_are_counted_for_disjoint_and_drawn_groups_and_other_protocols_left_out():
    protocol = {"episodes_per_area": 1, "layouts": 1, "rule": "medoid", "size": 3}
    behind_cube = ti.seeds_layout().unseen[0]
    threes = _ensembles_file(protocol, {Ensemble(ti.LABEL, (0, 1, 2), ()).name: (ti.LABEL, (0, 1, 2), _records()),
                                        Ensemble(ti.LABEL, (3, 4, 5), ()).name: (ti.LABEL, (3, 4, 5),
                                                                                _records((behind_cube,)))})
    drawn = {Ensemble(ti.LABEL, (1, 3, 5), ()).name: (ti.LABEL, (1, 3, 5), _records((behind_cube, "held_out"))),
             Ensemble(ti.WIDE, (0, 2, 3), ()).name: (ti.WIDE, (0, 2, 3), _records())}
    raw = _ensembles_file(protocol, drawn)
    by_kind = ted.targets_by_kind(raw, threes)
    assert by_kind == {ti.LABEL: {"disjoint": [(8, 8), (7, 8)], "drawn": [(6, 8)]}, ti.WIDE: {"drawn": [(8, 8)]}}
    rows = ted.kind_rows(by_kind)
    assert [row[:5] for row in rows] == [[ti.LABEL, "disjoint", 2, "1 of 2", "8, 7"],
                                         [ti.LABEL, "drawn", 1, "0 of 1", "6"],
                                         [ti.LABEL, "all", 3, "1 of 3", "8, 7, 6"],
                                         [ti.WIDE, "drawn", 1, "1 of 1", "8"]]  # no "all" row for one kind
    other = {**threes, "protocol": {**protocol, "episodes_per_area": 20}}
    assert ted.targets_by_kind(raw, other) == {ti.LABEL: {"drawn": [(6, 8)]}, ti.WIDE: {"drawn": [(8, 8)]}}


def test_a_smoke_run_writes_both_tables_and_a_rerun_reuses_its_episodes(monkeypatch, intervention_seeds):
    """Four copies of a shipped intervention-trained seed as one pipeline's seeds 0-3, one episode per area and
    set, one drawn group; copies tie, so member 0 flies every step; the second run flies nothing."""
    shipped = next(iter(interventions_hl.VARIANT.seed_folders().values()))
    intervention_seeds({interventions_in_demos_hl: {k: shipped for k in range(4)}})
    monkeypatch.setattr(ti, "read_results", lambda: None)  # the shipped records are not of these copies
    monkeypatch.setattr(tie, "read_results", lambda: None)
    monkeypatch.setattr(ted, "DRAWS_PER_PIPELINE", 1)
    monkeypatch.setattr(ted, "draws", lambda real=ted.draws: real(per_pipeline=1))
    result = ted.run(workers=1, episodes_per_area=1, layouts=1)
    assert result["records"] is None  # smoke scale: no results file
    (name,) = result["raw"]["ensembles"]
    assert name.startswith(f"{ti.IN_DEMOS}, seeds ") and name != Ensemble(ti.IN_DEMOS, (0, 1, 2), ()).name
    records = result["raw"]["records"]
    assert len(records) == 8 + 1 + 1 and {r["policy"] for r in records} == {name}
    assert all(r["flown"][1:] == [0, 0] and r["flown"][0] >= 1 for r in records)
    table = (paths.figures_dir() / f"{ted.STEM}.md").read_text()
    assert f"| {ti.IN_DEMOS} | drawn | 1 |" in table and "RNG seed" in table
    assert "every target" in (paths.figures_dir() / f"{ted.DETAIL}.md").read_text()

    def no_episode(*_, **__):
        raise AssertionError("a rerun must reuse the checkpoint's episodes")

    monkeypatch.setattr(tse.tc.parallel, "run_episodes", no_episode)
    assert ted.run(workers=1, episodes_per_area=1, layouts=1)["raw"]["records"] == records


def test_the_tables_are_redrawn_from_the_records_alone(monkeypatch):
    protocol = {"episodes_per_area": 1, "layouts": 1, "rule": "medoid", "size": 3}
    name = Ensemble(ti.WIDE, (0, 3, 4), ()).name
    raw = _ensembles_file(protocol, {name: (ti.WIDE, (0, 3, 4), _records(("held_out_capsule",)))})
    monkeypatch.setattr(ted, "read_results", lambda: raw)
    monkeypatch.setattr(ti, "read_results", lambda: None)  # no member records: their cells are dashes
    monkeypatch.setattr(tie, "read_results", lambda: None)
    written = ted.from_results()
    table, detail = written["md"].read_text(), written["detail_md"].read_text()
    assert f"| {ti.WIDE} | drawn | 1 | 0 of 1 | 7 |" in table
    assert "7 of 8 (87.5 %)" in detail and detail.count("—") >= 3
