"""Reproduction plumbing (issue 8): noise configuration table, README section, figure step,
the learned-policy trajectory source, and deterministic tables."""

from pathlib import Path

import numpy as np
import pytest

import paper_repro  # noqa: F401
from paper_repro import paths
from paper_repro.config import NoiseConfig
from paper_repro.experiments import figures, learned_trajectories, paper_numbers, results, success_tables, table_noise
from paper_repro.report import readme


@pytest.fixture
def root(tmp_path, monkeypatch):
    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))
    return tmp_path


def test_noise_configuration_comes_from_the_preset():
    rows = table_noise.noise_configuration_rows()
    assert [r[2] for r in rows] == [p[2] for p in paper_numbers.SENSOR_NOISE]  # paper column
    ours = {(r[0], r[1]): r[3] for r in rows}
    assert ours[("Pose", "Position noise (sigma_pos)")] == 0.1
    assert ours[("Sonar", "Range sigma (sigma_range)")] == 0.025
    louder = table_noise.noise_configuration_rows(NoiseConfig.preset("paper", velocity=0.2))
    assert [r[3] for r in louder if r[0] == "DVL"] == [0.2]  # the kit's column follows the preset


def _records(successes_per_area):
    out = []
    for area, (k, n) in successes_per_area.items():
        for i in range(n):
            out.append({"goal_area": area, "success": i < k, "goal": [0, 0, 2], "path": [[0, 0, 2], [1, 0, 2]]})
    return out


def test_success_tables_are_deterministic_and_show_the_paper_beside_ours(root):
    records = _records({a: (3, 4) for a in success_tables.SEEN + success_tables.UNSEEN})
    first = success_tables.write_success_table("t_unit", records, paper_numbers.TESTS_NOISE, "unit")
    text = first["md"].read_text()
    second = success_tables.write_success_table("t_unit", records, paper_numbers.TESTS_NOISE, "unit")
    assert second["md"].read_text() == text and first["csv"].read_text() == second["csv"].read_text()
    assert "18/20" in text  # the paper's behind-cone cell under noise
    assert "3/4" in text and text.count("3/4") == 6


def test_readme_section_is_generated_between_markers(root):
    folder = root / "figures"
    folder.mkdir()
    (folder / "table_ll.md").write_text("| a | b |\n|---|---|\n| 1 | 2 |\n")
    (folder / "ll_learning_curve.png").write_bytes(b"png")
    path = root / "README.md"
    path.write_text("# Title\n\nIntro.\n")
    readme.update(path, folder)
    text = path.read_text()
    assert text.startswith("# Title\n\nIntro.\n") and readme.BEGIN in text and readme.END in text
    assert "| 1 | 2 |" in text and "figures/ll_learning_curve.png" in text
    assert "`table_tests` not produced yet" in text  # missing tables are listed, never invented
    path.write_text(text.replace("Intro.", "Intro, edited.") + "\nTail.\n")
    (folder / "table_ll.md").write_text("| a | b |\n|---|---|\n| 3 | 4 |\n")
    readme.update(path, folder)
    text = path.read_text()
    assert "Intro, edited." in text and text.rstrip().endswith("Tail.")
    assert "| 3 | 4 |" in text and "| 1 | 2 |" not in text and text.count(readme.BEGIN) == 1


def test_readme_prints_a_note_shared_by_a_sections_tables_once(root):
    folder = root / "figures"
    folder.mkdir()
    shared, own = "Episodes: the same twenty per area.", "Closest pass: along a successful run's path."
    (folder / "table_interventions.md").write_text(f"| a |\n|---|\n| 1 |\n\n{shared}\n")
    (folder / "table_interventions_seeds.md").write_text(f"| b |\n|---|\n| 2 |\n\n{shared}\n")
    (folder / "table_interventions_passes.md").write_text(f"| c |\n|---|\n| 3 |\n\n{shared}\n{own}\n")
    (folder / "table_clearance.md").write_text(f"| d |\n|---|\n| 4 |\n\n{shared}\n")  # another section
    text = readme.results_markdown(folder)
    section = text.split("### Beyond the paper: expert interventions in HL training")[1].split("\n### ")[0]
    assert section.count(shared) == 1 and section.count(own) == 1
    assert section.count(readme.SHOWN_ABOVE) == 2  # under the seeds and the passes tables
    assert section.index(shared) < section.index("| 2 |") < section.index(own)
    assert all(row in section for row in ("| 1 |", "| 2 |", "| 3 |"))
    clearance = text.split("### Beyond the paper: clearance shaping in the HL reward")[1].split("\n### ")[0]
    assert clearance.count(shared) == 1 and readme.SHOWN_ABOVE not in clearance  # each section shows its own


def test_figure_step_draws_and_says_why_it_skips(root):
    functions = figures.figure_functions()
    written = functions["pipeline"]()
    assert written.exists() and written.is_relative_to(root)
    message = functions["trajectories_seen_fog"]()
    if not paths.shipped(f"results/{results.TABLE_TESTS_FOG}").exists():
        assert isinstance(message, str) and message.startswith("skipped")


def test_the_figure_step_lists_every_kind_of_result_a_figure_function_returns(root):
    """A path, a list of paths, a table's {format: path} (the colours' and the seed ensembles' tables)
    or why it skipped: each is printed as one line, relative to the root."""
    table = {"md": root / "figures" / "t.md", "csv": root / "figures" / "t.csv"}
    assert figures.shown(table) == "figures/t.md, figures/t.csv"
    assert figures.shown([root / "a.png", Path("/elsewhere/b.png")]) == "a.png, /elsewhere/b.png"
    assert figures.shown(root / "figures" / "c.png") == "figures/c.png"
    assert figures.shown("skipped: no records") == "skipped: no records"


def test_demo_trajectories_are_redrawn_from_path_records_without_the_dataset(root):
    import json

    import cv2

    from paper_repro.experiments import demos

    record = {"scenario": "training", "goal_area": "near_cube", "goal_kind": "area", "goal": [5.0, 2.0, 2.0],
              "source": "human", "ll_controller": "pd", "length": 2, "xy": [[0.0, 0.0], [2.0, 1.0], [4.0, 2.0]]}
    demos.demo_paths_path().write_text(json.dumps([record]))
    written = figures.figure_functions()["demo_tool"]()
    assert [p.name for p in written] == ["demo_tool_view.png", "demo_trajectories.png"]
    image = cv2.imread(str(written[1]))
    assert image is not None and image.shape[0] > 300
    demos.demo_paths_path().unlink()
    if not paths.shipped(f"results/{demos.demo_paths_path().name}").exists():  # no checkout copy either
        message = figures.figure_functions()["demo_tool"]()
        assert isinstance(message, str) and "make demos" in message  # nothing to draw from: said, not faked


class _StraightToGoal:
    """A stand-in HL policy: one subgoal straight at the goal."""

    def act(self, observation, info=None):
        return learned_trajectories.final_leg_action(info)


def test_learned_trajectory_runs_end_at_the_follower_tolerance():
    runs = learned_trajectories.learned_runs("unit", (4.0, 1.0, 2.0), 2, seed=5, policy=_StraightToGoal(),
                                             controller="pd")
    assert len(runs) == 2
    for run in runs:
        assert run["success"] and not run["collided"]
        to_goal = np.hypot(*(np.asarray(run["positions"])[:, :2] - [4.0, 1.0]).T)
        assert to_goal[-1] < 0.2  # the follower's goal tolerance, in the plane
        assert to_goal[:-1].min() >= 0.2  # and the run ends at the first 10 Hz pose within it, as the follower's
        assert run["end_depth_error"] == pytest.approx(abs(run["positions"][-1][2] - 2.0), abs=1e-4)
        steps = np.linalg.norm(np.diff(run["positions"], axis=0), axis=1)
        assert steps.max() < 0.15  # 10 Hz samples of a < 1 m/s vehicle
    starts = [np.asarray(r["positions"][0]) for r in runs]
    assert not np.allclose(starts[0], starts[1])  # seeded start offsets differ between runs


def test_a_trajectory_checkpoint_is_not_resumed_across_a_change_of_where_learned_runs_end(monkeypatch):
    from paper_repro.experiments import table_trajectory

    config = table_trajectory.default_config()
    before = table_trajectory.fingerprint(config)
    monkeypatch.setattr(learned_trajectories, "END_RULE", "when the HL env says so (2 Hz)")
    assert table_trajectory.fingerprint(config) != before


def test_trajectory_table_keeps_learned_rows_pending_without_a_policy(monkeypatch):
    from paper_repro.experiments import table_trajectory

    monkeypatch.setattr(learned_trajectories, "available", lambda: False)
    assert table_trajectory.resolve_learned_source() is None
    monkeypatch.setattr(learned_trajectories, "available", lambda: True)
    assert table_trajectory.resolve_learned_source() is learned_trajectories.learned_runs
