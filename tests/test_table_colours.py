"""``table-colours``: the colour diagnostic's scene and episodes, the table's rows, a smoke run that
writes the table and resumes from its checkpoint."""

from __future__ import annotations

import dataclasses
import json

import gymnasium
import numpy as np
import pytest

from paper_repro import paths, scenario as sc
from paper_repro.experiments import table_colours as tc, table_generalisation as tg


def test_the_orange_scene_differs_from_the_papers_only_in_the_capsules_colour():
    orange, paper = sc.TRAINING_OCCLUDED_ORANGE_CAPSULE, sc.TRAINING_OCCLUDED
    assert sc.get_scenario(orange.name) is orange and orange.goal_areas == paper.goal_areas
    for painted, original in zip(orange.obstacles, paper.obstacles):
        assert dataclasses.replace(painted, rgba=original.rgba) == original
        assert painted.rgba == (sc.CUBE.rgba if original.kind == "cylinder" else original.rgba)
    assert sc.CYLINDER.rgba != sc.CUBE.rgba


def _obstacle_rgba_and_view(env, scene, seed):
    obs, _ = env.reset(seed=seed, options={"start_pose": [3.0, -2.0, 2.0, -0.5]})
    model = env.unwrapped._env.physics.model
    return np.array([model.geom(f"{o.name}/shape").rgba for o in scene.obstacles]), obs["camera"]


def test_the_random_colours_scene_paints_every_obstacle_anew_each_episode_and_keeps_the_geometry():
    scene, paper = sc.TRAINING_OCCLUDED_RANDOM_COLOURS, sc.TRAINING_OCCLUDED
    assert sc.get_scenario(scene.name) is scene and scene.random_colours and not paper.random_colours
    assert dataclasses.replace(scene, name=paper.name, random_colours=False) == paper
    env = gymnasium.make("paper_repro/HighLevel-v0", scenario=scene.name, controller="pd")
    plain = gymnasium.make("paper_repro/HighLevel-v0", scenario=paper.name, controller="pd")
    try:
        first, first_view = _obstacle_rgba_and_view(env, scene, 0)
        second, second_view = _obstacle_rgba_and_view(env, scene, 1)
        again, again_view = _obstacle_rgba_and_view(env, scene, 0)
        np.testing.assert_array_equal(first, again)  # the reset seed decides the colours
        np.testing.assert_array_equal(first_view, again_view)
        assert np.all(np.abs(first - second)[:, :3].max(axis=1) > 1e-3)  # every obstacle repainted
        assert np.abs(first_view.astype(int) - second_view.astype(int)).max() > 20  # and the camera sees it
        for colours in (first, second):
            assert np.all(colours[:, 3] == 1.0)
            assert np.all((colours[:, :3].max(axis=1) >= sc.OBSTACLE_VALUE[0] - 1e-6)
                          & (colours[:, :3].max(axis=1) <= sc.OBSTACLE_VALUE[1] + 1e-6))  # HSV value
        assert not np.allclose(first, [o.rgba for o in paper.obstacles])
        unchanged, _ = _obstacle_rgba_and_view(plain, paper, 1)
        np.testing.assert_allclose(unchanged, [o.rgba for o in paper.obstacles], atol=1e-6)
        painted, kept = env.unwrapped._env.physics.model, plain.unwrapped._env.physics.model
        np.testing.assert_array_equal(painted.geom_size, kept.geom_size)
        np.testing.assert_array_equal(painted.geom_pos, kept.geom_pos)
    finally:
        env.close()
        plain.close()


def test_the_episodes_are_the_generalisation_tables_and_the_diagnostic_reuses_their_seeds():
    specs = tc.episodes(3, 2)
    full = tg.episodes(3, 2)
    assert list(specs) == [*tc.SETS, tc.ORANGE, tc.RANDOM_COLOURS]
    for name in tc.SETS:
        assert specs[name] == full[name]
    for diagnostic in (tc.ORANGE, tc.RANDOM_COLOURS):
        chosen = specs[diagnostic]
        assert [(e.goal_area, e.index, e.seed) for e in chosen] == [
            (e.goal_area, e.index, e.seed) for e in full["paper_scene"] if e.goal_area in tc.CYLINDER_AREAS]
        assert {e.set for e in chosen} == {diagnostic} and len(chosen) == 6
    assert tc.scenario_of(tc.ORANGE) == "training_occluded_orange_capsule"
    assert tc.scenario_of(tc.RANDOM_COLOURS) == "training_occluded_random_colours"
    assert tc.scenario_of("held_out_capsule") == "randomised_capsule"


def _record(set_name, area, success, policy_ratio=1.05):
    return {"set": set_name, "goal_area": area, "index": 0, "success": success, "collision": not success,
            "length_over_rrt": policy_ratio if success else None, "course_error_deg": 7.0}


def test_rows_put_the_diagnostic_first_and_mark_an_untrained_policy():
    records = [_record("paper_scene", "behind_cylinder_occluded", False),
               _record(tc.ORANGE, "behind_cylinder_occluded", True),
               _record(tc.RANDOM_COLOURS, "behind_cylinder_occluded", False),
               _record("paper_scene", "near_cube", True), _record("held_out", "behind_first", True)]
    rows = tc.rows({tc.PLAIN: records, tc.COLOURS: None})
    assert rows[0][:4] == ["(a) behind_cylinder_occluded (occluded), capsule grey-blue, as in the paper",
                           tc.PLAIN, rows[0][2], 1] and rows[0][2].startswith("0/1")
    assert rows[1][0].endswith("capsule painted orange") and rows[1][2].startswith("1/1") and rows[1][3] == 0
    assert rows[2][0].endswith("every obstacle a new random colour each episode") and rows[2][2].startswith("0/1")
    benchmark = [row for row in rows if row[:2] == ["(a) behind_cylinder_occluded (occluded)", tc.PLAIN]]
    assert len(benchmark) == 1 and benchmark[0][2].startswith("0/1")  # the diagnostics' records stay out
    labels = [row[0] for row in rows]
    assert tg.SETS["held_out_dense"][1] not in labels  # not one of this table's sets
    assert [tg.NOT_TRAINED] == sorted({row[2] for row in rows if row[1] == tc.COLOURS})
    assert ["(b) held-out layouts", tc.PLAIN] in [row[:2] for row in rows]


def test_bad_protocols_are_refused_before_any_work():
    with pytest.raises(ValueError, match="episodes_per_area = 0 is not allowed"):
        tc.run(episodes_per_area=0)
    with pytest.raises(ValueError, match=r"workers = 0 is not allowed"):
        tc.run(workers=0)


def test_a_smoke_run_writes_the_table_and_a_rerun_reuses_its_episodes(monkeypatch):
    """One episode per area and layout set: the table from the shipped randomised policy (the twin,
    if not trained here, is a 'not trained' row); a second run evaluates nothing again."""
    shipped = tc.policy_dirs()[tc.PLAIN]
    assert shipped is not None, "the randomised policy ships with the kit"
    monkeypatch.setattr(tc, "policy_dirs", lambda: {tc.PLAIN: shipped, tc.COLOURS: None})  # one policy flies
    result = tc.run(workers=1, episodes_per_area=1, layouts=1)
    assert result["records"] is None  # smoke scale: no results file
    table = (paths.figures_dir() / "table_colours.md").read_text()
    assert "capsule painted orange" in table and "(c) held-out layouts + capsule" in table
    assert "every obstacle a new random colour each episode" in table
    plain = [r for r in result["raw"]["records"] if r["policy"] == tc.PLAIN]
    assert len(plain) == 8 + 1 + 1 + 2 + 2  # the paper's scene's areas, (b), (c), the diagnostics' two each
    checkpoint = paths.build_dir() / "table_colours_checkpoint_smoke.jsonl"
    assert json.loads(checkpoint.read_text().splitlines()[0])["fingerprint"] == result["raw"]["fingerprint"]

    def no_episode(*_, **__):
        raise AssertionError("a rerun must reuse the checkpoint's episodes")

    monkeypatch.setattr(tc.parallel, "run_episodes", no_episode)
    again = tc.run(workers=1, episodes_per_area=1, layouts=1)
    assert again["raw"]["records"] == result["raw"]["records"]


def test_the_table_is_redrawn_from_its_records_alone():
    """``make figures`` draws the table from a results file, without an episode."""
    raw = {"protocol": {"episodes_per_area": 1, "layouts": 1},
           "policies": {tc.PLAIN: "data/checkpoints/hl_rlpd_randomised", tc.COLOURS: None},
           "records": [{**_record(tc.ORANGE, "behind_cylinder", True), "policy": tc.PLAIN},
                       {**_record("paper_scene", "behind_cylinder", False), "policy": tc.PLAIN}]}
    assert tc.rows_from(raw) == tc.rows({tc.PLAIN: [r for r in raw["records"]], tc.COLOURS: None})
    written = tc.write(raw)
    text = written["md"].read_text()
    assert "capsule painted orange" in text and "randomised colours" in text and tg.NOT_TRAINED in text


def test_the_policies_are_the_randomised_one_and_the_colour_twins(monkeypatch, tmp_path):
    """Each policy's folder is randomised_hl's shipped folder for its flags; one not trained reads None."""
    from paper_repro.experiments import randomised_hl

    monkeypatch.setattr(randomised_hl.paths, "shipped", lambda relative: tmp_path / relative)
    twin = tmp_path / "checkpoints" / "hl_rlpd_randomised_colours_plus_training"
    gaps = tmp_path / "checkpoints" / "hl_rlpd_randomised_colours_gaps_seed1"  # only another seed trained
    for folder in (twin, twin.with_name(twin.name + "_seed2"), gaps):
        folder.mkdir(parents=True)
        (folder / "policy.npz").write_bytes(b"")
    dirs = tc.policy_dirs()
    assert list(dirs) == [tc.PLAIN, tc.COLOURS, tc.COLOURS_PLUS, tg.seed_label(tc.COLOURS_PLUS, 2),
                          tc.COLOURS_PLUS_RECOLOURED, tc.COLOURS_GAPS, tg.seed_label(tc.COLOURS_GAPS, 1)]
    assert dirs[tc.PLAIN] is None and dirs[tc.COLOURS] is None and dirs[tc.COLOURS_PLUS_RECOLOURED] is None
    assert dirs[tc.COLOURS_PLUS] == twin and dirs[tg.seed_label(tc.COLOURS_PLUS, 2)].name.endswith("_seed2")
    assert dirs[tc.COLOURS_GAPS] is None and dirs[tg.seed_label(tc.COLOURS_GAPS, 1)] == gaps
