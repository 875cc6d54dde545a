"""Issue 16's targets met per RLPD seed (``experiments.figure_targets``), from stand-in records."""

import cv2
import pytest
from test_generalisation_seeds import EVERY_KEY, _records

from paper_repro.experiments import figure_targets as ft
from paper_repro.experiments import generalisation_seeds as gs
from paper_repro.experiments import table_generalisation as tg

LAYOUT = tg.seeds_layout()


def test_targets_are_counted_as_the_seeds_table_counts_them():
    assert ft.targets_met(_records(EVERY_KEY), LAYOUT) == (8, 8)
    # 59/60 seen meets its target, 58/60 does not; 18/20 behind an obstacle does, 17/20 does not; (d) has none.
    edge = {**EVERY_KEY, "near_cube": (19, 20), "behind_cube": (18, 20), "held_out_dense": (0, 100)}
    assert ft.targets_met(_records(edge), LAYOUT) == (8, 8)
    weak = {**edge, "behind_cone": (19, 20), "behind_cylinder": (17, 20), "held_out": (84, 100),
            "held_out_capsule": (75, 100)}
    assert ft.targets_met(_records(weak), LAYOUT) == (5, 8)
    missing = {key: value for key, value in EVERY_KEY.items() if key != "behind_cylinder_occluded"}
    assert ft.targets_met(_records(missing), LAYOUT) == (7, 8)  # an area never flown is not met
    by_policy = {tg.CAPSULES: _records(EVERY_KEY), tg.seed_label(tg.CAPSULES, 1): _records(weak)}
    every = next(row for row in gs.rows(by_policy, LAYOUT) if row[0] == gs.EVERY_TARGET)
    assert every[4] == "100, 62.5"  # the seeds table's shares: 8 and 5 of 8


def test_pipelines_need_two_seeds_and_the_first_results_file_wins():
    two = {tg.CAPSULES: _records(EVERY_KEY), tg.seed_label(tg.CAPSULES, 2): _records({**EVERY_KEY,
                                                                                       "held_out": (0, 100)}),
           tg.BOXES: _records(EVERY_KEY)}
    again = {tg.CAPSULES: _records({}), tg.seed_label(tg.CAPSULES, 1): _records({})}
    found = ft.pipelines([({"records": []}, lambda raw: two, LAYOUT), (None, lambda raw: {}, LAYOUT),
                          ({"records": []}, lambda raw: again, LAYOUT)])
    assert found == {tg.CAPSULES: [(8, 8), (7, 8)]}


def test_the_figure_is_drawn_and_refuses_seeds_counted_on_other_targets(tmp_path, monkeypatch):
    from paper_repro import paths

    monkeypatch.setattr(paths, "figures_dir", lambda: tmp_path)
    assert ft.figure({}) is None
    written = ft.figure({tg.CAPSULES: [(8, 8), (3, 8)], "randomised colours": [(5, 8), (6, 8), (7, 8)]})
    image = cv2.imread(str(written))
    assert written == tmp_path / ft.FIGURE and image is not None and image.shape[1] == 190 * 2 + 90
    with pytest.raises(ValueError, match=r"same targets; got totals \[7, 8\]"):
        ft.figure({tg.CAPSULES: [(8, 8), (3, 7)]})
