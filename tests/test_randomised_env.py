"""The HL env on randomised scenes (issue 16): layouts per reset, the world rebuilt, sensors see it."""

from __future__ import annotations

import dataclasses
import math

import gymnasium
import numpy as np
import pytest

import paper_repro  # noqa: F401 - registers the envs
from paper_repro import scenario as sc


@pytest.fixture(scope="module")
def env():
    env = gymnasium.make("paper_repro/HighLevel-v0", scenario="randomised", controller="pd")
    yield env
    env.close()


def _facing(obstacle: sc.Obstacle, distance: float) -> list[float]:
    """A start pose [x, y, z, yaw] at travel depth ``distance`` m from the obstacle's side, facing it."""
    x, y = obstacle.position
    reach = sc.cross_section(obstacle, sc.TRAVEL_ALTITUDE)[0]
    radius = reach.radius if isinstance(reach, sc.Circle) else reach.half_extents[0]
    # approach along the cube's own axis (yaw), so the face is square to the line of sight
    angle = obstacle.yaw + math.pi
    return [x + (radius + distance) * math.cos(angle), y + (radius + distance) * math.sin(angle),
            sc.TRAVEL_ALTITUDE, angle + math.pi]


def test_layout_seed_picks_the_layout_and_the_world_changes(env):
    obs, info = env.reset(seed=1, options={"layout_seed": 5})
    base = env.unwrapped
    assert info["layout_seed"] == 5 and base.scenario == sc.random_layout(5)
    assert info["goal_area"] in sc.LAYOUT_GOAL_AREAS
    assert np.allclose(info["pose"][:2], base.scenario.start_position[:2], atol=0.05)
    names = {base.physics.model.id2name(i, "geom") for i in range(base.physics.model.ngeom)}
    assert {f"{o.name}/shape" for o in base.scenario.obstacles} <= names
    goal = base.scenario.goal_area(info["goal_area"])
    assert np.all(np.abs(info["goal"][:3] - np.asarray(goal.center)) <= np.asarray(goal.half_extents) + 1e-9)
    env.reset(seed=1, options={"layout_seed": 6})
    assert base.scenario == sc.random_layout(6)
    assert {f"{o.name}/shape" for o in base.scenario.obstacles} <= {
        base.physics.model.id2name(i, "geom") for i in range(base.physics.model.ngeom)}


def test_same_seed_same_episode_whatever_came_before(env):
    def run(first_layout):
        env.reset(seed=0, options={"layout_seed": first_layout})
        obs, info = env.reset(seed=9, options={"layout_seed": 11})
        frames = [obs]
        for _ in range(2):
            obs, *_ = env.step(np.array([1.0, 0.0, 0.0, 0.1], np.float32))
            frames.append(obs)
        return frames

    a, b = run(11), run(12)  # no rebuild before the second reset vs a rebuild
    for x, y in zip(a, b):
        for key in x:
            np.testing.assert_array_equal(x[key], y[key])


def test_without_layout_seed_a_seeded_training_layout(env):
    seeds = set()
    for seed in range(4):
        _, info = env.reset(seed=seed)
        assert 0 <= info["layout_seed"] < sc.HELD_OUT_LAYOUT_SEED
        seeds.add(info["layout_seed"])
        _, again = env.reset(seed=seed)
        assert again["layout_seed"] == info["layout_seed"]
    assert len(seeds) == 4
    few = gymnasium.make("paper_repro/HighLevel-v0", scenario="randomised_2", controller="pd")
    try:
        assert {few.reset(seed=s)[1]["layout_seed"] for s in range(12)} == {0, 1}
    finally:
        few.close()


def test_camera_and_sonar_see_the_layouts_obstacle(env):
    seed = 5
    layout = sc.random_layout(seed)
    obstacle = layout.obstacles[0]
    pose = _facing(obstacle, 4.0)
    # another layout with nothing near that obstacle's place
    other = next(s for s in range(20, 200) if np.min(sc.random_layout(s).clearance(
        np.array([obstacle.position, pose[:2]]))) > 8.0)
    seen = {}
    for layout_seed in (seed, other):
        obs, _ = env.reset(seed=0, options={"layout_seed": layout_seed, "start_pose": pose})
        base = env.unwrapped
        _, distance = base._task.clear_image(base.physics)
        h, w = distance.shape
        seen[layout_seed] = (float(distance[h // 2, w // 2]), obs["sonar"][..., -1])
    centre, _ = seen[seed]
    assert 3.5 < centre < 4.6, f"the camera's centre ray meets {centre:.2f} m, expected the obstacle at ~4 m"
    assert not 3.5 < seen[other][0] < 4.6
    sonar_cfg = env.unwrapped.config.sim.sonar
    rows = slice(int((3.0 - sonar_cfg.min_range) / sonar_cfg.range_resolution),
                 int((5.0 - sonar_cfg.min_range) / sonar_cfg.range_resolution))
    middle = slice(sonar_cfg.n_azimuth_bins // 2 - 10, sonar_cfg.n_azimuth_bins // 2 + 10)
    echo, empty = seen[seed][1][rows, middle].sum(), seen[other][1][rows, middle].sum()
    assert echo > 3 * empty + 1.0, f"sonar energy at 3-5 m ahead: {echo:.2f} with the obstacle, {empty:.2f} without"


def test_option_errors():
    with pytest.raises(ValueError, match=r"options\['layout_seed'\] = -3 is not allowed"):
        gymnasium.make("paper_repro/HighLevel-v0", scenario="randomised", controller="pd").reset(
            options={"layout_seed": -3})
    fixed = gymnasium.make("paper_repro/HighLevel-v0", controller="pd")
    try:
        with pytest.raises(ValueError, match=r"options\['layout_seed'\] is only for randomised scenes"):
            fixed.reset(options={"layout_seed": 1})
        with pytest.raises(ValueError, match=r"unknown option\(s\) 'layout'; allowed: 'goal', 'goal_area', "
                                             r"'start_pose', 'layout_seed'"):
            fixed.reset(options={"layout": 1})
    finally:
        fixed.close()
    with pytest.raises(ValueError, match=r"scenario 'randomised_0' is not allowed"):
        gymnasium.make("paper_repro/HighLevel-v0", scenario="randomised_0", controller="pd")


def test_the_capsule_family_and_held_out_layouts():
    env = gymnasium.make("paper_repro/HighLevel-v0", scenario="randomised_capsule", controller="pd")
    try:
        _, info = env.reset(seed=0, options={"layout_seed": sc.HELD_OUT_LAYOUT_SEED + 3, "goal_area": "behind_first"})
        layout = env.unwrapped.scenario
        assert layout == sc.random_layout(sc.HELD_OUT_LAYOUT_SEED + 3, capsule=True)
        assert "cylinder" in [o.kind for o in layout.obstacles] and not layout.goal_areas[0].seen
        _, info = env.reset(seed=5)  # no layout_seed: a training layout of the family, as `--capsule` trains on
        assert info["layout_seed"] < sc.HELD_OUT_LAYOUT_SEED and env.unwrapped.scenario.goal_areas[0].seen
        assert env.unwrapped.scenario == sc.random_layout(info["layout_seed"], capsule=True)
    finally:
        env.close()


def test_the_dense_family_flies_in_dense_layouts():
    env = gymnasium.make("paper_repro/HighLevel-v0", scenario="randomised_dense", controller="pd")
    try:
        _, info = env.reset(seed=0, options={"layout_seed": sc.HELD_OUT_LAYOUT_SEED + 2})
        layout = env.unwrapped.scenario
        assert layout == sc.random_layout(sc.HELD_OUT_LAYOUT_SEED + 2, dense=True)
        assert info["layout_seed"] == sc.HELD_OUT_LAYOUT_SEED + 2
        assert len(layout.obstacles) >= sc.LAYOUT_OBSTACLES_DENSE[0] > sc.LAYOUT_OBSTACLES[1]
    finally:
        env.close()


def test_the_boxes_family_builds_its_boxes_in_the_world():
    env = gymnasium.make("paper_repro/HighLevel-v0", scenario="randomised_boxes", controller="pd")
    try:
        seed = next(k for k in range(20) if "box" in {o.kind for o in sc.random_layout(k, boxes=True).obstacles})
        _, info = env.reset(seed=0, options={"layout_seed": seed})
        layout = env.unwrapped.scenario
        assert layout == sc.random_layout(seed, boxes=True) and info["layout_seed"] == seed
        physics = env.unwrapped._env.physics
        box = next(o for o in layout.obstacles if o.kind == "box")
        geom = physics.model.geom(f"{box.name}/shape")
        assert np.allclose(geom.size, np.asarray(box.size) / 2)  # MuJoCo's half sizes
        assert np.allclose(physics.data.geom(f"{box.name}/shape").xpos, [*box.position, box.height / 2])
    finally:
        env.close()


def test_a_start_is_checked_against_the_layout_asked_for_and_a_failed_reset_leaves_no_episode(env):
    """With ``layout_seed``, the start pose is judged in that layout (its workspace is around its own
    start), not the previous one; a reset that fails later leaves an env that needs a reset."""
    first, second = sorted(range(8), key=lambda k: sc.random_layout(k).start_position[0])[::7]
    x_first, x_second = sc.random_layout(first).start_position[0], sc.random_layout(second).start_position[0]
    x = (x_first + x_second) / 2 - 60.0  # within 60 m of the first layout's start, not the second's
    env.reset(seed=0, options={"layout_seed": second})
    _, info = env.reset(seed=0, options={"layout_seed": first, "start_pose": [x, 0.0, 2.0, 0.0]})
    assert info["layout_seed"] == first
    with pytest.raises(ValueError, match=r"options\['start_pose'\] = .* is outside the workspace"):
        env.reset(seed=0, options={"layout_seed": second, "start_pose": [x, 0.0, 2.0, 0.0]})
    assert env.unwrapped.scenario == sc.random_layout(first)  # refused before the world was rebuilt
    # a start that only the drawn layout could refuse: refused after the rebuild, and the env says so
    base = env.unwrapped
    original = base._use_scene
    base._use_scene = lambda layout_seed, goal_area, layout=None: original(second, goal_area)
    try:
        with pytest.raises(ValueError, match="outside the workspace"):
            env.reset(seed=0, options={"start_pose": [x, 0.0, 2.0, 0.0]})
    finally:
        base._use_scene = original
    with pytest.raises(RuntimeError, match=r"the last reset failed .*call reset\(\) again"):
        env.step(np.zeros(4, np.float32))
    env.reset(seed=0, options={"layout_seed": first})
    env.step(np.zeros(4, np.float32))


def test_the_colours_family_paints_the_layouts_obstacles():
    env = gymnasium.make("paper_repro/HighLevel-v0", scenario="randomised_colours", controller="pd")
    try:
        _, info = env.reset(seed=0, options={"layout_seed": 4})
        layout = env.unwrapped.scenario
        assert layout == sc.random_layout(4, colours=True) and info["layout_seed"] == 4
        physics = env.unwrapped._env.physics
        for obstacle in layout.obstacles:
            assert np.allclose(physics.model.geom(f"{obstacle.name}/shape").rgba, obstacle.rgba, atol=1e-6)
    finally:
        env.close()


def test_colours_plus_training_mixes_the_papers_scene_into_the_colour_layouts():
    """``randomised_colours_plus_training``: the paper's scene as it is on some seeded resets, the
    colour layouts on the others."""
    assert sc.randomised_scenes("randomised_colours_plus_training") == sc.RandomisedScenes(
        colours=True, training_share=sc.TRAINING_SCENE_SHARE)
    env = gymnasium.make("paper_repro/HighLevel-v0", scenario="randomised_colours_plus_training", controller="pd")
    try:
        base = env.unwrapped
        scenes = set()
        for seed in range(12):
            _, info = env.reset(seed=seed)
            if info["layout_seed"] is None:
                assert base.scenario is sc.TRAINING and info["goal_area"] in sc.SEEN_AREAS
            else:
                assert base.scenario == sc.random_layout(info["layout_seed"], colours=True)
            scenes.add(info["layout_seed"] is None)
        assert scenes == {True, False}
    finally:
        env.close()


def test_colours_plus_recoloured_training_repaints_the_papers_scene_it_mixes_in():
    """``randomised_colours_plus_recoloured_training``: the colours' mixture, the paper's scene in new
    random colours on each of its resets (its geometry and seen areas as they are)."""
    assert sc.randomised_scenes("randomised_colours_plus_recoloured_training").training_scene is \
        sc.TRAINING_RANDOM_COLOURS
    painted = sc.TRAINING_RANDOM_COLOURS
    assert dataclasses.replace(painted, name=sc.TRAINING.name, random_colours=False) == sc.TRAINING
    env = gymnasium.make("paper_repro/HighLevel-v0", scenario="randomised_colours_plus_recoloured_training",
                         controller="pd")
    try:
        base = env.unwrapped
        colours, layouts = [], 0
        for seed in range(16):
            _, info = env.reset(seed=seed)
            if info["layout_seed"] is None:
                assert base.scenario is painted and info["scene"] == painted.name
                assert info["goal_area"] in sc.SEEN_AREAS
                model = base._env.physics.model
                colours.append(np.array([model.geom(f"{o.name}/shape").rgba for o in painted.obstacles]))
            else:
                assert base.scenario == sc.random_layout(info["layout_seed"], colours=True)
                layouts += 1
        assert len(colours) >= 2 and layouts >= 1
        assert not np.allclose(colours[0], colours[1])  # each of its episodes repaints the scene
        assert not np.allclose(colours[0], [o.rgba for o in sc.TRAINING.obstacles])
        _, info = env.reset(seed=0, options={"goal_area": "near_cube"})  # a paper scene's area: that scene
        assert base.scenario is painted and info["goal_area"] == "near_cube"
    finally:
        env.close()


def test_plus_training_mixes_the_papers_scene_in():
    """``randomised_plus_training``: about a quarter of the seeded resets fly in the paper's scene, to its
    seen areas from its start; the rest in training layouts; a paper-scene ``goal_area`` picks the scene."""
    env = gymnasium.make("paper_repro/HighLevel-v0", scenario="randomised_plus_training", controller="pd")
    try:
        base = env.unwrapped
        scenes = []
        for seed in range(40):
            _, info = env.reset(seed=seed)
            if info["layout_seed"] is None:
                assert base.scenario is sc.TRAINING and info["scene"] == "training"
                assert info["goal_area"] in sc.SEEN_AREAS
                assert np.allclose(info["pose"][:3], sc.TRAINING.start_position, atol=0.05)
            else:
                assert 0 <= info["layout_seed"] < sc.HELD_OUT_LAYOUT_SEED
                assert info["goal_area"] in sc.LAYOUT_GOAL_AREAS and info["scene"] == base.scenario.name
            scenes.append(info["scene"])
            assert env.reset(seed=seed)[1]["scene"] == info["scene"]  # seeded: the same draw again
        share = scenes.count("training") / len(scenes)
        assert 0.1 <= share <= 0.45, f"{share:.2f} of the resets in the paper's scene, expected about 0.25"
        env.reset(seed=3, options={"layout_seed": 7})
        _, info = env.reset(seed=3, options={"goal_area": "behind_cylinder"})  # an unseen area, asked for
        assert info["scene"] == "training" and info["goal_area"] == "behind_cylinder"
        names = {base.physics.model.id2name(i, "geom") for i in range(base.physics.model.ngeom)}
        assert {f"{o.name}/shape" for o in sc.TRAINING.obstacles} <= names  # the world was rebuilt for it
        _, info = env.reset(seed=3, options={"goal_area": "behind_second"})
        assert info["layout_seed"] is not None and info["goal_area"] == "behind_second"
        _, info = env.reset(seed=3, options={"layout_seed": 7})
        assert base.scenario == sc.random_layout(7)
        with pytest.raises(ValueError, match=r"options\['goal_area'\] = 'near_cube' is in the paper's scene, "
                                             r"options\['layout_seed'\] picks a layout"):
            env.reset(options={"goal_area": "near_cube", "layout_seed": 7})
        with pytest.raises(ValueError, match=r"goal area 'nowhere' is not in scenario 'training'"):
            env.reset(options={"goal_area": "nowhere"})
    finally:
        env.close()


def test_gap_layouts_draw_the_gap_area_too_and_fly_to_it():
    """``randomised_colours_gaps``: a reset without a goal draws among the layout's three areas, the gap
    area among them; ``goal_area="between"`` puts the goal there, in training and held-out layouts."""
    env = gymnasium.make("paper_repro/HighLevel-v0", scenario="randomised_colours_gaps", controller="pd")
    try:
        drawn = set()
        for seed in range(12):
            _, info = env.reset(seed=seed)
            drawn.add(info["goal_area"])
            assert env.unwrapped.scenario == sc.random_layout(info["layout_seed"], colours=True, gaps=True)
        assert drawn == set(sc.LAYOUT_GOAL_AREAS) | {sc.GAP_GOAL_AREA}
        for layout_seed in (4, sc.HELD_OUT_LAYOUT_SEED + 3):
            _, info = env.reset(seed=1, options={"layout_seed": layout_seed, "goal_area": sc.GAP_GOAL_AREA})
            gap = env.unwrapped.scenario.goal_area(sc.GAP_GOAL_AREA)
            assert info["goal_area"] == sc.GAP_GOAL_AREA and info["layout_seed"] == layout_seed
            assert np.all(np.abs(info["goal"][:3] - np.asarray(gap.center)) <= np.asarray(gap.half_extents) + 1e-9)
            assert gap.seen == (layout_seed < sc.HELD_OUT_LAYOUT_SEED)
    finally:
        env.close()
