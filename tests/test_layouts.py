"""Honest unseen areas and randomised layouts (issue 16): occlusion, rules, determinism, solvability."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from paper_repro import scenario as sc
from paper_repro.sim import vehicle


def _depths(layout: sc.Scenario, area: sc.GoalArea, per_axis: int = 11) -> np.ndarray:
    """For a dense grid of an area's goals: how deep the straight line from the start runs into an
    obstacle's cut at the start's and the goal's heights (the shallower of the two)."""
    start = np.asarray(layout.start_position)
    goals = sc.area_points(area, per_axis)
    return np.array([min(sc.line_depth(layout.obstacles, start, goal, z) for z in (start[2], goal[2]))
                     for goal in goals])


def test_occlusion_margin_covers_the_hull():
    half_diagonal = float(np.linalg.norm(vehicle.HULL_SIZE[:2] / 2))
    assert sc.OCCLUSION_MARGIN >= half_diagonal


@pytest.mark.parametrize("area", sc.OCCLUDED_AREAS, ids=lambda a: a.name)
def test_occluded_areas_block_every_straight_line(area):
    depths = _depths(sc.TRAINING, area)
    assert np.min(depths) >= sc.OCCLUSION_MARGIN, f"{area.name}: a straight line only {np.min(depths):.2f} m deep"
    corners = np.asarray(area.center)[:2] + np.array([[sx, sy] for sx in (-1, 1) for sy in (-1, 1)]) * area.half_extents[:2]
    assert np.min(sc.TRAINING.clearance(corners)) >= 1.0  # the expert's 1 m clearance reaches them
    assert not area.seen


def test_the_papers_behind_cube_is_not_occluded_and_its_scene_is_unchanged():
    # Why the variants exist: the straight line to the paper's area's centre misses the cube, and to
    # none of its goals does it run deep enough to block the vehicle.
    assert sc.line_depth(sc.TRAINING.obstacles, sc.TRAINING.start_position, sc.BEHIND_CUBE.center, 2.0) < 0
    assert np.max(_depths(sc.TRAINING, sc.BEHIND_CUBE)) < sc.OCCLUSION_MARGIN
    assert not sc.area_occluded(sc.TRAINING, sc.BEHIND_CUBE)
    assert [a.name for a in sc.TRAINING.goal_areas] == ["near_cube", "behind_cone", "near_cylinder", "behind_cube",
                                                        "far_behind_cone", "behind_cylinder"]
    occluded = sc.get_scenario("training_occluded")
    assert occluded.obstacles == sc.TRAINING.obstacles and occluded.start_position == sc.TRAINING.start_position
    assert occluded.goal_areas[:6] == sc.TRAINING.goal_areas
    assert [a.name for a in occluded.unseen_areas][-2:] == ["behind_cube_occluded", "behind_cylinder_occluded"]


def test_cross_sections_follow_the_shapes():
    assert sc.cross_section(sc.CONE, 2.5)[0].radius == pytest.approx(1.0)  # radius 2 m halves at half height
    assert sc.cross_section(sc.CUBE, 3.1) == ()  # above the 3 m cube
    rect = sc.cross_section(sc.CYLINDER, 1.25)[0]  # the capsule's axis height: its full width
    assert rect.half_extents == pytest.approx((3.0, 1.25))
    assert sc.cross_section(sc.CYLINDER, 2.6) == ()


@pytest.mark.parametrize("capsule", [False, True])
def test_layouts_follow_their_rules(capsule):
    for seed in list(range(12)) + [sc.HELD_OUT_LAYOUT_SEED + k for k in range(4)]:
        layout = sc.random_layout(seed, capsule=capsule)
        kinds = [o.kind for o in layout.obstacles]
        assert sc.LAYOUT_OBSTACLES[0] <= len(kinds) <= sc.LAYOUT_OBSTACLES[1]
        assert set(kinds) <= ({"cube", "cone", "cylinder"} if capsule else {"cube", "cone"})
        assert kinds.count("cylinder") == int(capsule)
        assert tuple(a.name for a in layout.goal_areas) == sc.LAYOUT_GOAL_AREAS
        for area in layout.goal_areas:
            assert area.seen == (seed < sc.HELD_OUT_LAYOUT_SEED)
            assert np.min(_depths(layout, area, 7)) >= sc.OCCLUSION_MARGIN
            assert np.min(layout.clearance(sc.area_points(area)[:, :2])) >= sc.LAYOUT_GOAL_CLEARANCE
        # the footprints inflated by the expert's clearance are disjoint: no corridor is closed
        grid = np.stack(np.meshgrid(np.linspace(-30, 30, 241), np.linspace(-30, 30, 241)), -1).reshape(-1, 2)
        inside = np.stack([np.min([s.signed_distance(grid) for s in sc.obstacle_footprint(o)], axis=0) < 1.0
                           for o in layout.obstacles])
        assert np.max(inside.sum(axis=0)) <= 1
        assert np.min(layout.clearance(np.asarray(layout.start_position[:2])[None])) >= sc.LAYOUT_GAP
    if capsule:  # the capsule hides a goal
        behind = sc.random_layout(5, capsule=True)
        cylinder = [o for o in behind.obstacles if o.kind == "cylinder"]
        assert sc.line_depth(tuple(cylinder), behind.start_position, behind.goal_areas[0].center, 2.0) > 0


def test_dense_layouts_follow_the_same_rules_with_more_obstacles():
    for seed in (0, 1, sc.HELD_OUT_LAYOUT_SEED, sc.HELD_OUT_LAYOUT_SEED + 1):
        layout = sc.random_layout(seed, dense=True)
        assert sc.LAYOUT_OBSTACLES_DENSE[0] <= len(layout.obstacles) <= sc.LAYOUT_OBSTACLES_DENSE[1]
        assert {o.kind for o in layout.obstacles} <= {"cube", "cone"}
        assert layout.name == f"randomised_dense_{seed}" and layout == sc.random_layout(seed, dense=True)
        for area in layout.goal_areas:
            assert np.min(_depths(layout, area, 7)) >= sc.OCCLUSION_MARGIN
            assert np.min(layout.clearance(sc.area_points(area)[:, :2])) >= sc.LAYOUT_GOAL_CLEARANCE
        for i, a in enumerate(layout.obstacles):  # bounding circles kept LAYOUT_GAP apart, as in every layout
            for b in layout.obstacles[i + 1:]:
                gap = (np.linalg.norm(np.subtract(a.position, b.position)) - sc._bounding_radius(a.kind, a.size)
                       - sc._bounding_radius(b.kind, b.size))
                assert gap >= sc.LAYOUT_GAP
        assert layout.obstacles != sc.random_layout(seed).obstacles
    assert sc.randomised_scenes("randomised_dense") == sc.RandomisedScenes(dense=True)
    assert sc.get_scenario("randomised_dense") == sc.random_layout(0, dense=True)


def test_box_layouts_stretch_the_cubes_and_follow_the_same_rules():
    """``randomised_boxes``: the cubes become boxes up to the lying cylinder's length, low enough that
    the vehicle passes beside them; goals still lie behind obstacles, clear, in disjoint corridors."""
    lengths, behind_boxes = [], 0
    for seed in list(range(16)) + [sc.HELD_OUT_LAYOUT_SEED]:
        layout = sc.random_layout(seed, boxes=True)
        assert layout == sc.random_layout(seed, boxes=True) and layout.name == f"randomised_boxes_{seed}"
        assert {o.kind for o in layout.obstacles} <= {"box", "cone"}
        assert sc.LAYOUT_OBSTACLES[0] <= len(layout.obstacles) <= sc.LAYOUT_OBSTACLES[1]
        for box in (o for o in layout.obstacles if o.kind == "box"):
            length, width, height = box.size
            assert sc.BOX_LENGTH[0] <= length <= sc.BOX_LENGTH[1] and sc.BOX_WIDTH[0] <= width <= sc.BOX_WIDTH[1]
            assert sc.TRAVEL_ALTITUDE < sc.BOX_HEIGHT[0] <= height == box.height <= sc.BOX_HEIGHT[1]
            (rect,) = sc.obstacle_footprint(box)
            assert rect.half_extents == pytest.approx((length / 2, width / 2)) and rect.yaw == box.yaw
            assert sc.cross_section(box, sc.TRAVEL_ALTITUDE) == (rect,) and sc.cross_section(box, height + 0.1) == ()
            lengths.append(length)
        for area in layout.goal_areas:
            assert np.min(_depths(layout, area, 7)) >= sc.OCCLUSION_MARGIN
            assert np.min(layout.clearance(sc.area_points(area)[:, :2])) >= sc.LAYOUT_GOAL_CLEARANCE
            behind_boxes += area.label.startswith("Behind box")
        for i, a in enumerate(layout.obstacles):
            for b in layout.obstacles[i + 1:]:
                gap = (np.linalg.norm(np.subtract(a.position, b.position)) - sc._bounding_radius(a.kind, a.size)
                       - sc._bounding_radius(b.kind, b.size))
                assert gap >= sc.LAYOUT_GAP
    assert max(lengths) > 6.0 > min(lengths)  # long ones, as the cylinder, and short ones
    assert behind_boxes >= 8  # of 34 goal areas: many hide behind a box
    # their own stream: the cube-and-cone layouts are the ones they were
    assert sc.random_layout(3).name == "randomised_3" and "cube" in {o.kind for s in range(6)
                                                                     for o in sc.random_layout(s).obstacles}
    assert sc.randomised_scenes("randomised_boxes") == sc.RandomisedScenes(boxes=True)
    assert sc.get_scenario("randomised_boxes") == sc.random_layout(0, boxes=True)


def test_colour_layouts_keep_the_geometry_and_draw_their_own_colours():
    """``randomised_colours``: layout k of the plain family, seed for seed, with each obstacle in a colour
    of its own stream (any hue, greys and blues included), so only the appearance changes."""
    fixed = {sc.CUBE.rgba, sc.CONE.rgba}
    values, saturations = [], []
    for seed in list(range(12)) + [sc.HELD_OUT_LAYOUT_SEED]:
        plain, coloured = sc.random_layout(seed), sc.random_layout(seed, colours=True)
        assert coloured == sc.random_layout(seed, colours=True) and coloured.name == f"randomised_colours_{seed}"
        assert coloured.goal_areas == plain.goal_areas and coloured.start_position == plain.start_position
        assert [dataclasses.replace(o, rgba=p.rgba) for o, p in zip(coloured.obstacles, plain.obstacles)] \
            == list(plain.obstacles)
        for obstacle in coloured.obstacles:
            assert obstacle.rgba not in fixed and obstacle.rgba[3] == 1.0
            rgb = np.asarray(obstacle.rgba[:3])
            assert np.all((0.0 <= rgb) & (rgb <= 1.0))
            values.append(rgb.max())
            saturations.append(0.0 if rgb.max() == 0 else 1.0 - rgb.min() / rgb.max())
    assert sc.OBSTACLE_VALUE[0] <= min(values) and max(values) <= sc.OBSTACLE_VALUE[1]
    assert min(saturations) < 0.2 < 0.8 < max(saturations)  # near-greys and vivid colours both drawn
    assert sc.randomised_scenes("randomised_colours") == sc.RandomisedScenes(colours=True)
    assert sc.get_scenario("randomised_colours") == sc.random_layout(0, colours=True)
    # the plain, box and capsule families are the layouts they were
    assert sc.random_layout(3).obstacles[0].rgba in fixed


def _footprint_distance(obstacle: sc.Obstacle, point) -> float:
    return min(float(s.signed_distance(np.asarray(point, float)[None])[0]) for s in sc.obstacle_footprint(obstacle))


def test_gap_layouts_add_a_goal_area_between_two_obstacles():
    """``randomised_colours_gaps``: the colour layouts' rules and behind-goals, plus a third area in the gap
    between two obstacles, as near to both as the paper's near areas are to theirs and nearer than any
    behind-goal may be; a draw without such a gap is redrawn, so some seeds keep the colour layout."""
    kept, nearest = 0, []
    for seed in list(range(10)) + [sc.HELD_OUT_LAYOUT_SEED, sc.HELD_OUT_LAYOUT_SEED + 1]:
        layout = sc.random_layout(seed, colours=True, gaps=True)
        assert layout == sc.random_layout(seed, colours=True, gaps=True)
        assert layout.name == f"randomised_colours_gaps_{seed}"
        assert tuple(a.name for a in layout.goal_areas) == sc.LAYOUT_GOAL_AREAS + (sc.GAP_GOAL_AREA,)
        for area in layout.goal_areas[:2]:  # the behind-goals keep their rules
            assert np.min(_depths(layout, area, 7)) >= sc.OCCLUSION_MARGIN
            assert np.min(layout.clearance(sc.area_points(area)[:, :2])) >= sc.LAYOUT_GOAL_CLEARANCE
        gap = layout.goal_area(sc.GAP_GOAL_AREA)
        assert gap.seen == (seed < sc.HELD_OUT_LAYOUT_SEED) and gap.half_extents == sc.GAP_AREA_HALF_EXTENTS
        distances = sorted(_footprint_distance(o, gap.center[:2]) for o in layout.obstacles)
        assert sc.GAP_CLEARANCE[0] <= distances[0] <= distances[1] <= distances[0] + 0.1 <= sc.GAP_CLEARANCE[1] + 0.1
        assert np.min(layout.clearance(sc.area_points(gap)[:, :2])) >= sc.GAP_POINT_CLEARANCE
        nearest.append(float(np.min(layout.clearance(sc.area_points(gap)[:, :2]))))
        assert {o.rgba for o in layout.obstacles}.isdisjoint({sc.CUBE.rgba, sc.CONE.rgba})
        colours = sc.random_layout(seed, colours=True)
        if layout.obstacles == colours.obstacles:  # the colour layout had a gap: the same world, one area more
            kept += 1
            assert layout.goal_areas[:2] == colours.goal_areas and layout.start_position == colours.start_position
    assert min(nearest) < sc.LAYOUT_GOAL_CLEARANCE  # nearer an obstacle than any behind-goal
    assert 0 < kept < 12  # some seeds' colour layouts have a gap, others are redrawn
    no_gap = next(s for s in range(50) if sc._area_between(sc.random_layout(s), True) is None)
    assert sc.random_layout(no_gap, colours=True, gaps=True).obstacles != sc.random_layout(no_gap, colours=True).obstacles
    assert sc.randomised_scenes("randomised_colours_gaps") == sc.RandomisedScenes(colours=True, gaps=True)
    assert sc.RandomisedScenes(colours=True, gaps=True).goal_areas == ("behind_first", "behind_second", "between")
    assert sc.RandomisedScenes(colours=True).goal_areas == sc.LAYOUT_GOAL_AREAS
    assert sc.get_scenario("randomised_colours_gaps") == sc.random_layout(0, colours=True, gaps=True)


def test_the_gap_is_found_between_the_two_obstacles_it_names():
    """Two cubes 3.5 m apart face to face: the gap area sits midway, 1.75 m from each; 6 m apart there is none."""
    for spacing, found in ((6.5, True), (9.0, False)):
        cubes = (sc.Obstacle("cube_0", "cube", (10.0, 0.0), (3.0,)), sc.Obstacle("cube_1", "cube", (10.0, spacing), (3.0,)))
        layout = sc.Scenario("two_cubes", cubes, (0.0, 0.0, sc.TRAVEL_ALTITUDE), 0.0)
        area = sc._area_between(layout, True)
        if not found:
            assert area is None
            continue
        assert area.name == sc.GAP_GOAL_AREA and area.center == pytest.approx((10.0, spacing / 2, sc.TRAVEL_ALTITUDE),
                                                                              abs=1e-4)
        assert area.label == "Between cube and cube"


@pytest.mark.parametrize("flag", ["capsule", "dense", "boxes", "colours", "gaps"])
def test_layout_flags_must_be_bools(flag):
    with pytest.raises(ValueError, match=rf"{flag} = 'False' is not allowed: use True or False"):
        sc.random_layout(3, **{flag: "False"})


def test_same_seed_same_layout_and_seeds_differ():
    assert sc.random_layout(7) == sc.random_layout(7)
    assert sc.random_layout(7, capsule=True) == sc.random_layout(7, capsule=True)
    assert sc.random_layout(7) != sc.random_layout(8)
    assert sc.random_layout(7, skip=1) != sc.random_layout(7)
    assert len({sc.random_layout(s).obstacles for s in range(10)}) == 10


def test_layout_seed_checks():
    with pytest.raises(ValueError, match=r"layout_seed = -1 is not allowed"):
        sc.random_layout(-1)
    with pytest.raises(ValueError, match=r"layout_seed = True is not allowed"):
        sc.random_layout(True)
    with pytest.raises(ValueError, match=r"layout_seed = 1000000 is a held-out benchmark layout; training uses "
                                         r"layout seeds 0..999999 only"):
        sc.check_training_layout_seed(1_000_000)
    assert sc.check_training_layout_seed(999_999) == 999_999


def test_randomised_scene_names():
    assert sc.randomised_scenes("training") is None
    assert sc.randomised_scenes("randomised") == sc.RandomisedScenes()
    assert sc.randomised_scenes("randomised_16") == sc.RandomisedScenes(layouts=16)
    assert sc.randomised_scenes("randomised_capsule") == sc.RandomisedScenes(capsule=True)
    for bad in ("randomised_0", "randomised_x", "randomised_016", "randomised_2000000", "randomised_\u00b2"):
        with pytest.raises(ValueError, match=rf"scenario '{bad}' is not allowed"):
            sc.randomised_scenes(bad)
    assert sc.get_scenario("randomised") == sc.random_layout(0)


def test_layouts_are_solvable_by_rrt_star():
    from paper_repro.planning import layouts

    for seed, capsule, dense, boxes in ((0, False, False, False), (1, False, False, False),
                                        (sc.HELD_OUT_LAYOUT_SEED, True, False, False),
                                        (sc.HELD_OUT_LAYOUT_SEED, False, True, False), (2, False, False, True)):
        checked = layouts.solvable_layout(seed, capsule=capsule, dense=dense, boxes=boxes)
        assert checked.skipped == 0
        assert checked.scenario == sc.random_layout(seed, capsule=capsule, dense=dense, boxes=boxes)
        assert set(checked.rrt_lengths) == set(sc.LAYOUT_GOAL_AREAS)
        for name, length in checked.rrt_lengths.items():
            straight = np.linalg.norm(np.subtract(checked.scenario.goal_area(name).center[:2],
                                                  checked.scenario.start_position[:2]))
            assert length > straight  # the obstacle in the way makes RRT* go around
    for seed in (0, 1, sc.HELD_OUT_LAYOUT_SEED):  # the gap areas too, at the expert's clearance
        checked = layouts.solvable_layout(seed, colours=True, gaps=True)
        assert checked.scenario == sc.random_layout(seed, colours=True, gaps=True, skip=checked.skipped)
        assert set(checked.rrt_lengths) == set(sc.LAYOUT_GOAL_AREAS) | {sc.GAP_GOAL_AREA}
        for name, length in checked.rrt_lengths.items():
            if name == sc.GAP_GOAL_AREA:
                continue
            straight = np.linalg.norm(np.subtract(checked.scenario.goal_area(name).center[:2],
                                                  checked.scenario.start_position[:2]))
            assert length > straight  # the obstacle in the way makes RRT* go around


def test_an_unsolvable_draw_is_redrawn(monkeypatch):
    from paper_repro.planning import layouts
    from paper_repro.planning.map2d import PlanningError

    first = sc.random_layout(3)
    real = layouts.rrt_lengths

    def refuse_first(layout, config=None, seed=1):
        if layout == first:
            raise PlanningError("pretend no path")
        return real(layout, config, seed)

    monkeypatch.setattr(layouts, "rrt_lengths", refuse_first)
    checked = layouts.solvable_layout(3)
    assert checked.skipped == 1 and checked.scenario == sc.random_layout(3, skip=1)
    assert dataclasses.replace(checked.scenario) == layouts.solvable_layout(3).scenario
