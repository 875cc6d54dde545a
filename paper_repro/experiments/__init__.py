"""experiments: one module per paper table or figure, indexed here.

``PAPER_ITEMS`` says, for every table and figure of the paper (by its LaTeX label), which
function of the kit makes our version, the make target that runs it, the file it writes and
the notebook that shows it. ``notebooks/README.md`` and the notebooks' "paper beside ours"
cells read it, so the map is written once. It is plain data: importing this package
imports nothing heavy.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PaperItem:
    """One table or figure of the paper and where the kit makes it."""

    label: str  # the paper's LaTeX label, e.g. "tab:tests"
    caption: str  # the paper's caption, shortened
    function: str  # "module:function" that makes our version
    target: str  # the make target that runs it
    outputs: tuple[str, ...]  # files it writes, relative to the checkout
    notebook: str  # stem of the notebook that shows it


PAPER_ITEMS: tuple[PaperItem, ...] = (
    PaperItem("fig:mdp_graph", "Hierarchical RL: the HL and LL MDPs of the pipeline",
              "paper_repro.experiments.figure_pipeline:figure_pipeline", "figures", ("figures/pipeline.png",),
              "00_quickstart"),
    PaperItem("fig:coords", "AUV coordinate frame", "paper_repro.experiments.figures_sim:figure_auv_frame",
              "figures", ("figures/auv_frame.png",), "01_simulator"),
    PaperItem("fig:scenario", "Training scenario: the start (green dot) and the goal areas (red)",
              "paper_repro.experiments.figures_sim:figure_scenario", "figures", ("figures/training_scenario.png",),
              "01_simulator"),
    PaperItem("tab:ll (text)", "Low-level policy: 20 random goals within 20 cm and 11 degrees",
              "paper_repro.experiments.table_ll:run", "table-ll",
              ("figures/table_ll.md", "figures/ll_learning_curve.png"), "02_low_level_sac_her"),
    PaperItem("fig:demo", "Human expert demonstration acquisition: camera, sonar, goal cue, control pad",
              "paper_repro.demos.figures:tool_view_figure", "demos", ("figures/demo_tool_view.png",),
              "03_demonstrations"),
    PaperItem("tab:tests", "Success rates to seen and unseen goal areas",
              "paper_repro.experiments.table_tests:run", "table-tests", ("figures/table_tests.md",),
              "04_high_level_rlpd"),
    PaperItem("fig:seen", "Test with goals in training (seen) areas: top-down view",
              "paper_repro.experiments.success_tables:trajectory_figure", "table-tests",
              ("figures/trajectories_seen.png",), "04_high_level_rlpd"),
    PaperItem("fig:unseen", "Test with previously unvisited (unseen) areas",
              "paper_repro.experiments.success_tables:trajectory_figure", "table-tests",
              ("figures/trajectories_unseen.png",), "04_high_level_rlpd"),
    PaperItem("tab:trajectory_length", "Trajectory lengths: RRT* + PD controller vs our method",
              "paper_repro.experiments.table_trajectory:run", "table-trajectory",
              ("figures/table_trajectory_length.md",), "05_rrt_star_baseline"),
    PaperItem("fig:rrt", "RRT* planner and PD waypoint follower", "paper_repro.experiments.figure_rrt_star:save",
              "table-trajectory", ("figures/rrt_star_planner.png",), "05_rrt_star_baseline"),
    PaperItem("tab:sensor_noise", "AUV sensor configuration and noise parameters",
              "paper_repro.experiments.table_noise:write_noise_configuration", "table-noise",
              ("figures/table_sensor_noise.md",), "06_noise_and_fog"),
    PaperItem("fig:sonar_comparison", "Forward-looking sonar without and with simulated noise",
              "paper_repro.experiments.figures_sim:figure_sonar_noise", "figures", ("figures/sonar_noise.png",),
              "06_noise_and_fog"),
    PaperItem("tab:tests_noise", "Success rates with sensor noise", "paper_repro.experiments.table_noise:run",
              "table-noise", ("figures/table_tests_noise.md",), "06_noise_and_fog"),
    PaperItem("fig:seen_noise", "Test with goals in seen areas and sensor noise",
              "paper_repro.experiments.table_noise:run", "table-noise",
              ("figures/trajectories_seen_noise.png",), "06_noise_and_fog"),
    PaperItem("fig:fog_comparison", "The AUV's camera at fog 0.03 and at fog 0.1",
              "paper_repro.experiments.figures_sim:figure_camera_fog", "figures", ("figures/camera_fog.png",),
              "06_noise_and_fog"),
    PaperItem("tab:tests_fog", "Success rates with sensor noise (excluding sonar noise) and fog",
              "paper_repro.experiments.table_fog:run", "table-fog", ("figures/table_tests_fog.md",),
              "06_noise_and_fog"),
)


def paper_item(label: str) -> PaperItem:
    """The entry for a paper label; an error listing the known labels otherwise."""
    for item in PAPER_ITEMS:
        if item.label == label:
            return item
    raise KeyError(f"no paper table or figure {label!r}; known: {', '.join(i.label for i in PAPER_ITEMS)}")
