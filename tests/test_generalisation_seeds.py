"""Table-generalisation over RLPD seeds (``experiments.generalisation_seeds``), from stand-in records."""

import pytest

from paper_repro.experiments import generalisation_seeds as gs
from paper_repro.experiments import table_generalisation as tg


def _records(successes: dict[str, tuple[int, int]]) -> list[dict]:
    """Stand-in records: per paper-scene area or layout set, (successes, episodes)."""
    out = []
    for key, (s, n) in successes.items():
        at_layouts = key in tg.LAYOUT_SETS
        out += [{"set": key if at_layouts else "paper_scene", "goal_area": "behind_first" if at_layouts else key,
                 "index": i, "success": i < s} for i in range(n)]
    return out


EVERY_KEY = {**{area: (20, 20) for area in tg.PAPER_SCENE_AREAS}, **{name: (100, 100) for name in tg.LAYOUT_SETS}}


LAYOUT = tg.seeds_layout()


def test_only_variants_with_two_seeds_get_rows_and_seeds_are_read_from_row_names():
    mark = tg.SEED_MARK
    assert gs.seed_of(tg.CAPSULES, tg.CAPSULES, mark) == 0
    assert gs.seed_of(tg.seed_label(tg.CAPSULES, 3), tg.CAPSULES, mark) == 3
    assert gs.seed_of(tg.seed_label(tg.BOXES, 3), tg.CAPSULES, mark) is None
    assert gs.seed_of("randomised", tg.CAPSULES, mark) is None
    one_seed = {"paper": _records(EVERY_KEY), tg.CAPSULES: _records(EVERY_KEY)}
    assert gs.by_variant(one_seed, LAYOUT) == {} and gs.write(one_seed, LAYOUT) is None
    two = {**one_seed, tg.seed_label(tg.CAPSULES, 2): _records(EVERY_KEY), tg.BOXES: None}
    assert [seed for seed, _ in gs.by_variant(two, LAYOUT)[tg.CAPSULES]] == [0, 2]
    assert list(gs.by_variant(two, LAYOUT)) == [tg.CAPSULES]
    assert list(LAYOUT.seen) == ["near_cube", "behind_cone", "near_cylinder"]
    assert list(LAYOUT.unseen) == [a for a in tg.PAPER_SCENE_AREAS if a not in LAYOUT.seen]


def test_rows_give_each_seeds_rate_the_targets_and_the_seeds_that_meet_them():
    weak = {**EVERY_KEY, "behind_cylinder": (0, 20), "near_cube": (19, 20), "held_out_capsule": (74, 100)}
    by_policy = {tg.CAPSULES: _records(EVERY_KEY), tg.seed_label(tg.CAPSULES, 1): _records(weak)}
    rows = {(row[0], row[1]): row for row in gs.rows(by_policy, LAYOUT)}
    # Set / area, Policy, Target, Seeds, Per seed, Mean, IQM, interval, Seeds at target
    cylinder = rows[("(a) behind_cylinder (unseen)", tg.CAPSULES)]
    assert cylinder[2:5] == [">= 90 %", 2, "100, 0"] and cylinder[5] == pytest.approx(50.0)
    assert cylinder[8] == "1 of 2"
    seen = rows[("(a) seen (3 areas)", tg.CAPSULES)]
    assert seen[2] == ">= 98.3 %" and seen[4] == "100, 98.3" and seen[8] == "2 of 2"  # 59/60 meets it
    assert rows[("(a) near_cube (seen)", tg.CAPSULES)][8] is None  # no target of its own
    assert rows[("(c) held-out layouts + capsule", tg.CAPSULES)][8] == "1 of 2"
    assert rows[("(d) held-out dense layouts", tg.CAPSULES)][2] is None
    every = rows[(gs.EVERY_TARGET, tg.CAPSULES)]
    assert every[2] == "all 8" and every[4] == "100, 75" and every[8] == "1 of 2"
    order = [row[0] for row in gs.rows(by_policy, LAYOUT)]
    assert order.index("(a) seen (3 areas)") == order.index("(a) near_cylinder (seen)") + 1


def test_the_table_is_written_from_the_results_file(tmp_path, monkeypatch):
    from paper_repro import paths

    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))
    monkeypatch.setattr(gs.results, "read", lambda name: None)
    assert gs.from_results(LAYOUT).startswith("skipped: no data/results/table_generalisation.json")
    records = [{**r, "policy": name} for name in (tg.BOXES, tg.seed_label(tg.BOXES, 1))
               for r in _records(EVERY_KEY)]
    monkeypatch.setattr(gs.results, "read", lambda name: {"records": records})
    written = gs.from_results(LAYOUT)
    text = written["md"].read_text()
    assert f"| (b) held-out layouts | {tg.BOXES} | >= 85 % | 2 | 100, 100 |" in text
    assert "seeds 0, 1" in text
