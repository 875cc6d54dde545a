"""The generalisation benchmark (issue 16): its protocol, rows, curve and a real smoke run."""

from __future__ import annotations

import numpy as np
import pytest

from paper_repro import scenario as sc
from paper_repro.experiments import table_generalisation as tg


def test_protocol_uses_held_out_layouts_and_every_area():
    specs = tg.episodes(2, 3)
    assert [e.goal_area for e in specs["paper_scene"]][::2] == list(tg.PAPER_SCENE_AREAS)
    assert {"behind_cube_occluded", "behind_cylinder_occluded"} <= set(tg.PAPER_SCENE_AREAS)
    for name in ("held_out", "held_out_capsule"):
        assert [e.layout_seed for e in specs[name]] == [sc.HELD_OUT_LAYOUT_SEED + k for k in range(3)]
        assert [e.goal_area for e in specs[name]] == ["behind_first", "behind_second", "behind_first"]
    seeds = [e.seed for group in specs.values() for e in group]
    assert len(set(seeds)) == len(seeds)  # no two episodes share a reset seed


def _record(set_, area, success, collision=False, ratio=None):
    return {"set": set_, "goal_area": area, "success": success, "collision": collision, "length_over_rrt": ratio}


def test_rows_and_not_trained():
    records = [_record("paper_scene", "behind_cube_occluded", True, ratio=1.2),
               _record("paper_scene", "behind_cube_occluded", False, True),
               _record("held_out", "behind_first", True, ratio=1.1), _record("held_out", "behind_second", True, ratio=1.3)]
    rows = tg.rows({"paper": records, "randomised": None})
    occluded = [r for r in rows if r[0] == "(a) behind_cube_occluded (occluded)"]
    assert occluded[0][1:] == ["paper", "1/2 (9-91 %)", 1, 1.2]
    assert occluded[1][1:] == ["randomised", tg.NOT_TRAINED, None, None]
    held = [r for r in rows if r[0] == "(b) held-out layouts"]
    assert held[0][2].startswith("2/2") and held[0][4] == pytest.approx(1.2)
    assert not [r for r in rows if r[0].startswith("(a) near_cube") and r[1] == "paper"]  # no records, no row


def test_curve_points_and_image():
    curve = {16: [_record("held_out", "behind_first", True), _record("held_out", "behind_first", False)],
             1: [_record("held_out", "behind_first", False)], 0: [_record("held_out", "behind_first", True)]}
    points = tg.curve_points(curve)
    assert [p["layouts"] for p in points] == [1, 16, 0]
    assert [p["rate"] for p in points] == [0.0, 0.5, 1.0]
    assert points[-1]["x"] == tg.UNLIMITED_X and points[0]["low"] == 0.0
    image = tg.curve_image(points)
    assert image.ndim == 3 and image.std() > 0
    assert tg.curve_image([]).shape == image.shape


def test_smoke_run_writes_the_table_and_the_curve(monkeypatch):
    monkeypatch.setattr(tg, "PAPER_SCENE_AREAS", ("behind_cylinder_occluded",))
    out = tg.run(workers=1, episodes_per_area=1, layouts=1)
    text = out["table"]["md"].read_text()
    assert "(a) behind_cylinder_occluded (occluded)" in text and "(c) held-out layouts + capsule" in text
    records = out["raw"]["records"]
    assert out["records"] is None  # smoke scale: no results file
    if out["raw"]["policies"]["paper"] is not None:
        paper = [r for r in records if r["policy"] == "paper"]
        assert [r["set"] for r in paper] == ["paper_scene", "held_out", "held_out_capsule"]
        capsule = [r for r in paper if r["set"] == "held_out_capsule"][0]
        assert capsule["scene"] == sc.random_layout(sc.HELD_OUT_LAYOUT_SEED, capsule=True).name
        for r in paper:
            assert r["rrt_length"] is None or r["rrt_length"] > 0
            if r["success"] and r["rrt_length"]:
                assert r["length_over_rrt"] == pytest.approx(r["path_length"] / r["rrt_length"])
    assert out["figure"].exists()
    with pytest.raises(ValueError, match=r"layouts = 0 is not allowed: use a positive integer"):
        tg.run(workers=1, episodes_per_area=1, layouts=0)


def test_bad_workers():
    with pytest.raises(ValueError, match=r"workers = 0 is not allowed"):
        tg.run(workers=0)
