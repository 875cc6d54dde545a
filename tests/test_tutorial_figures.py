"""The notebooks' pictures and "try it" helpers, drawn by the kit (issue 19)."""

from __future__ import annotations

import numpy as np

from paper_repro.config import DemoConfig
from paper_repro.demos.expert import ScriptedExpert
from paper_repro.experiments import figure_rrt_star, figures_sim, hl_view, paper_vs_ours, table_trajectory
from paper_repro.geometry import compose_pose
from paper_repro.scenario import TRAINING


def _has_colour(image, bgr, tolerance=10):
    return bool(np.any(np.all(np.abs(image.astype(int) - np.array(bgr)) <= tolerance, axis=-1)))


def test_the_hl_view_shows_camera_three_sonar_frames_and_the_chosen_subgoal():
    expert = ScriptedExpert(TRAINING, DemoConfig().expert)
    step = hl_view.hl_step("near_cube", steps_before=2, policy=expert, who="expert", controller="pd")
    assert step.observation["sonar"].shape == (100, 100, 3) and len(step.path) > 1
    in_frame = step.pose.copy()  # the expert's depth and heading are the env's subgoal frame's
    in_frame[[2, 5]] = step.frame[[2, 5]]
    np.testing.assert_allclose(step.subgoal, expert.action(in_frame, step.goal), atol=1e-6)
    image = hl_view.draw(step, panel=120)
    assert image.shape[1] >= 4 * 120  # camera and three sonar panels side by side
    assert _has_colour(image, hl_view.SUBGOAL) and _has_colour(image, hl_view.VEHICLE)
    # The subgoal's end is drawn where the subgoal, applied to the env's subgoal frame, puts the vehicle.
    map_image = hl_view.topdown(step, width=500)
    target = compose_pose(step.frame, step.subgoal)
    u, v = hl_view.map_canvas(step, width=500).to_pixels(target[:2]).astype(int)
    assert _has_colour(map_image[v - 2:v + 3, u - 2:u + 3], hl_view.SUBGOAL)


def test_the_hl_learning_curve_draws_a_run_and_no_shipped_run_is_none_here():
    rows = [{"env_steps": s, "eval_success_rate": r, "train_success_rate": r / 2} for s, r in ((0, 0.0), (10, 0.5))]
    assert hl_view.learning_curve(rows).shape[2] == 3
    progress = hl_view.shipped_run_progress()  # run folders are not committed: None in a test root
    assert progress is None or progress[0]["env_steps"] > 0


def test_try_it_helpers_show_the_one_thing_they_change():
    clean, noisy = figures_sim.sonar_noise_image(("none", "none")), figures_sim.sonar_noise_image(("none", "paper"))
    assert clean.shape == noisy.shape and not np.array_equal(clean, noisy)
    fog = figures_sim.camera_fog_image((0.0, 0.3))
    left, right = fog[:, : fog.shape[1] // 2], fog[:, fog.shape[1] // 2:]
    assert left.std() > right.std()  # dense fog washes the view out toward the water colour
    rrt = table_trajectory.default_config().rrt
    image, lengths = figure_rrt_star.inflation_image("cube_cone", (1.0, 0.0), rrt)
    assert lengths[0.0] < lengths[1.0] and image.ndim == 3
    run = figures_sim.manoeuvre(goal=(1.0, 0.0, 0.0, 0.0), seconds=2.0, controller="pd")
    assert run["pose"][-1, 0] > run["pose"][0, 0]  # moved forward
    assert figures_sim.manoeuvre_plot(run).shape[2] == 3


def test_the_paper_figure_stands_beside_ours():
    ours = np.zeros((300, 200, 3), np.uint8)
    image = paper_vs_ours.beside_paper("fig:rrt", ours=ours, panel_width=340)
    assert image.shape[0] >= 300 and image.shape[1] >= 340 + 8 + 200
    assert np.array_equal(image[:300, 348:548], ours)  # caption panel, gap, then ours unchanged
