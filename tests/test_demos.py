"""Expert demonstrations: dataset format and loader, scripted expert, recorder, teleop, figures."""

from __future__ import annotations

import json
import math

import cv2
import numpy as np
import pytest

import paper_repro  # noqa: F401 - sets MUJOCO_GL before anything renders
from paper_repro import cli, targets
from paper_repro.config import DemoConfig, ExpertEvalConfig
from paper_repro.demos import dataset as ds
from paper_repro.demos import figures, recorder, views
from paper_repro.demos.expert import ScriptedExpert
from paper_repro.demos.route import GridPlanner
from paper_repro.demos.teleop import TeleopApp, TeleopSession
from paper_repro.scenario import SEEN_AREAS, TRAINING

TRAINING_AREAS = SEEN_AREAS


@pytest.fixture(autouse=True)
def private_root(tmp_path, monkeypatch):
    """Every default output path (data/, figures/) goes to a temporary folder."""
    monkeypatch.setenv("PAPER_REPRO_ROOT", str(tmp_path / "root"))


@pytest.fixture(scope="module")
def env():
    environment = recorder.make_env(controller="pd")
    yield environment
    environment.close()


def synthetic_episode(steps: int = 3, seed: int = 0, source: str = "expert") -> ds.Episode:
    rng = np.random.default_rng(seed)
    return ds.Episode(
        observations={
            "camera": rng.integers(0, 256, (steps + 1, 84, 84, 3), dtype=np.uint8),
            "sonar": rng.random((steps + 1, 100, 100, 3), dtype=np.float32),
            "state": rng.standard_normal((steps + 1, 21)).astype(np.float32),
        },
        actions=rng.uniform(-1.9, 1.9, (steps, 4)).astype(np.float32),
        rewards=rng.standard_normal(steps).astype(np.float32),
        terminated=np.array([False] * (steps - 1) + [True]),
        truncated=np.zeros(steps, dtype=bool),
        metadata=ds.make_metadata(scenario="training", goal_area="near_cube", goal=[9.5, 3.8, 2.0, 0, 0, 0.4],
                                  seed=seed, source=source, fog_density=0.03, noise="none", success=True,
                                  ll_controller="pd", subgoal_reference="held"),
        poses=rng.standard_normal((steps + 1, 6)).astype(np.float32),
    )


def write_raw(path, **changes):
    """An episode file written by hand, with some arrays replaced or removed (value None)."""
    episode = synthetic_episode()
    ds.write_episode(path, episode)
    with np.load(path) as data:
        arrays = {key: data[key] for key in data.files}
    for key, value in changes.items():
        if value is None:
            arrays.pop(key)
        else:
            arrays[key] = value
    with open(path, "wb") as handle:
        np.savez_compressed(handle, **arrays)
    return path


# ---------------------------------------------------------------------- dataset format


def test_save_then_load_is_exact_and_sonar_is_float32_in_unit_range(tmp_path):
    episodes = [synthetic_episode(3, seed=1), synthetic_episode(5, seed=2, source="human")]
    folder = ds.save_dataset(tmp_path / "demos", episodes)
    loaded = ds.load_dataset(folder)
    assert len(loaded) == 2
    for original, back in zip(episodes, loaded):
        assert back.equals(original)
        assert back.observations["sonar"].dtype == np.float32
        assert 0.0 <= back.observations["sonar"].min() and back.observations["sonar"].max() <= 1.0
    # stored compactly: the sonar is uint8 on disk
    with np.load(ds.episode_files(folder)[0]) as data:
        assert data["sonar"].dtype == np.uint8 and data["camera"].dtype == np.uint8


def test_sonar_quantisation_error_is_at_most_half_a_step():
    raw = np.random.default_rng(0).random((4, 100, 100, 3), dtype=np.float32)
    episode = synthetic_episode(3)
    episode = ds.Episode({**episode.observations, "sonar": raw}, episode.actions, episode.rewards,
                         episode.terminated, episode.truncated, episode.metadata)
    assert np.max(np.abs(episode.observations["sonar"] - raw)) <= 0.5 / 255 + 1e-7


def test_save_refuses_to_mix_into_an_existing_dataset_unless_overwrite(tmp_path):
    folder = ds.save_dataset(tmp_path / "d", [synthetic_episode()])
    with pytest.raises(ds.DatasetError, match="already holds 1 episode"):
        ds.save_dataset(folder, [synthetic_episode()])
    ds.save_dataset(folder, [synthetic_episode(4), synthetic_episode(2)], overwrite=True)
    assert [e.length for e in ds.load_dataset(folder)] == [4, 2]
    ds.append_episode(folder, synthetic_episode(6))
    assert [e.length for e in ds.load_dataset(folder)] == [4, 2, 6]


def test_loader_rejects_a_truncated_file_naming_it(tmp_path):
    path = ds.write_episode(tmp_path / "d" / "episode_00000.npz", synthetic_episode())
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(ds.DatasetError, match="episode_00000.npz.*corrupt or truncated"):
        ds.load_dataset(tmp_path / "d")


def test_loader_rejects_a_corrupt_file(tmp_path):
    path = ds.write_episode(tmp_path / "episode_00000.npz", synthetic_episode())
    data = bytearray(path.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 64] = bytes(64)  # zero a block inside the compressed arrays
    path.write_bytes(bytes(data))
    with pytest.raises(ds.DatasetError, match="episode_00000.npz"):
        ds.load_dataset(path)
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "episode_00000.npz").write_text("not an archive")
    with pytest.raises(ds.DatasetError, match="cannot read"):
        ds.load_dataset(tmp_path / "junk")


def test_loader_rejects_a_wrong_shape_naming_array_expected_and_found(tmp_path):
    path = write_raw(tmp_path / "episode_00000.npz", camera=np.zeros((4, 64, 64, 3), np.uint8))
    with pytest.raises(ds.DatasetError) as error:
        ds.load_dataset(path)
    message = str(error.value)
    assert "episode_00000.npz" in message and "'camera'" in message
    assert "(4, 64, 64, 3)" in message and "(4, 84, 84, 3) uint8" in message


def test_loader_rejects_a_wrong_dtype(tmp_path):
    path = write_raw(tmp_path / "episode_00000.npz", sonar=np.zeros((4, 100, 100, 3), np.float32))
    with pytest.raises(ds.DatasetError, match=r"'sonar' has dtype float32; expected \(4, 100, 100, 3\) uint8"):
        ds.load_dataset(path)
    path = write_raw(tmp_path / "episode_00001.npz", terminated=np.zeros(3, np.int64))
    with pytest.raises(ds.DatasetError, match="'terminated' has dtype int64.*bool"):
        ds.load_episode(path)


def test_loader_rejects_truncated_arrays_and_missing_ones(tmp_path):
    path = write_raw(tmp_path / "a.npz", rewards=np.zeros(2, np.float32))
    with pytest.raises(ds.DatasetError, match=r"'rewards' has shape \(2,\); expected \(3,\) float32"):
        ds.load_episode(path)
    path = write_raw(tmp_path / "b.npz", state=np.zeros((3, 21), np.float32))  # T rows instead of T+1
    with pytest.raises(ds.DatasetError, match=r"'state' has shape \(3, 21\); expected \(4, 21\).*T = 3 actions"):
        ds.load_episode(path)
    path = write_raw(tmp_path / "c.npz", truncated=None)
    with pytest.raises(ds.DatasetError, match="missing array 'truncated'"):
        ds.load_episode(path)
    path = write_raw(tmp_path / "d.npz", metadata=np.array("{not json"))
    with pytest.raises(ds.DatasetError, match="'metadata' is not valid JSON"):
        ds.load_episode(path)


def test_loading_a_missing_dataset_says_how_to_make_one(tmp_path):
    with pytest.raises(FileNotFoundError, match="make demos"):
        ds.load_dataset(tmp_path / "nowhere")


def test_episode_checks_its_lengths_and_dtypes():
    good = synthetic_episode(3)
    with pytest.raises(ds.DatasetError, match="T\\+1 = 4 rows"):
        ds.Episode({**good.observations, "state": good.observations["state"][:3]}, good.actions, good.rewards,
                   good.terminated, good.truncated)
    with pytest.raises(ds.DatasetError, match="camera'\\] must be uint8"):
        ds.Episode({**good.observations, "camera": good.observations["camera"].astype(np.float32)},
                   good.actions, good.rewards, good.terminated, good.truncated)
    with pytest.raises(ds.DatasetError, match="terminated must be bool"):
        ds.Episode(good.observations, good.actions, good.rewards, good.terminated.astype(int), good.truncated)


def test_transitions_pair_each_observation_with_the_next():
    episodes = [synthetic_episode(3, seed=1), synthetic_episode(5, seed=2)]
    batch = ds.transitions(episodes)
    assert batch["actions"].shape == (8, 4) and batch["actions"].dtype == np.float32
    for key in ("rewards", "terminated", "truncated"):
        assert batch[key].shape == (8,)
    shapes = {"camera": (84, 84, 3), "sonar": (100, 100, 3), "state": (21,)}
    for group in ("observations", "next_observations"):
        for key, shape in shapes.items():
            assert batch[group][key].shape == (8, *shape)
    assert batch["observations"]["sonar"].dtype == np.float32
    np.testing.assert_array_equal(batch["next_observations"]["state"][:3], episodes[0].observations["state"][1:])
    np.testing.assert_array_equal(batch["observations"]["state"][3:], episodes[1].observations["state"][:-1])
    assert batch["terminated"].tolist() == [False, False, True, False, False, False, False, True]


def test_transitions_of_an_empty_dataset_is_a_clear_error():
    with pytest.raises(ds.DatasetError, match="no episodes"):
        ds.transitions([])


def test_successful_only_filters_failed_human_demos(tmp_path):
    failed = synthetic_episode(2, source="human")
    failed = ds.Episode(failed.observations, failed.actions, failed.rewards, failed.terminated, failed.truncated,
                        {**failed.metadata, "success": False})
    ds.save_dataset(tmp_path / "d", [synthetic_episode(), failed])
    assert len(ds.load_dataset(tmp_path / "d")) == 2
    assert len(ds.load_dataset(tmp_path / "d", successful_only=True)) == 1


# ---------------------------------------------------------------------- scripted expert


@pytest.mark.parametrize("area", TRAINING_AREAS)
def test_routes_keep_clear_of_the_obstacles(area):
    route = GridPlanner(TRAINING).plan(TRAINING.start_position[:2], TRAINING.goal_area(area).center[:2])
    samples = np.array([route.point_at(s) for s in np.linspace(0.0, route.length, 400)])
    assert TRAINING.clearance(samples).min() >= 0.6 - 1e-6
    straight = np.linalg.norm(np.subtract(TRAINING.goal_area(area).center[:2], TRAINING.start_position[:2]))
    assert straight - 1e-9 <= route.length < 1.25 * straight


def test_expert_actions_are_in_bounds_and_turn_toward_the_travel_direction():
    expert = ScriptedExpert(TRAINING)
    goal = np.array([*TRAINING.goal_area("behind_cone").center, 0.0, 0.0, 0.0])
    rng = np.random.default_rng(0)
    expert.reset(np.array([0.0, 0.0, 2.0, 0, 0, 0]), goal)
    for s in np.linspace(0.0, expert.route.length - 2.0, 12):
        expert._progress = 0.0 if s == 0 else s - 0.5
        point = expert.route.point_at(s)
        yaw = float(rng.uniform(-np.pi, np.pi))
        pose = np.array([point[0], point[1], 2.0 + rng.uniform(-0.3, 0.3), 0.0, 0.0, yaw])
        action = expert.action(pose, goal)
        assert action.dtype == np.float32 and action.shape == (4,)
        assert np.all(np.abs(action[:3]) <= 1.9 + 1e-6) and abs(action[3]) <= np.pi + 1e-6
        # after the turn the nose points along the route ahead
        ahead = expert.route.point_at(expert.progress + 3.0) - point
        new_heading = yaw + action[3]
        cos = np.dot([np.cos(new_heading), np.sin(new_heading)], ahead / np.linalg.norm(ahead))
        assert cos > 0.99
        # and the subgoal moves along the route (forward in the travel direction)
        c, s_ = np.cos(yaw), np.sin(yaw)
        subgoal_world = np.array([c * action[0] - s_ * action[1], s_ * action[0] + c * action[1]])
        assert np.dot(subgoal_world, ahead) > 0


def test_expert_turns_first_then_goes():
    expert = ScriptedExpert(TRAINING)
    cfg = expert.config
    assert expert.carrot_fraction(0.0, 0.0) == 1.0
    assert expert.carrot_fraction(np.pi, 0.0) == cfg.min_carrot == expert.carrot_fraction(0.0, -1.9)
    fractions = [expert.carrot_fraction(psi, 0.0) for psi in np.linspace(0.0, np.pi, 20)]
    assert all(a >= b for a, b in zip(fractions, fractions[1:]))
    goal = np.array([*TRAINING.goal_area("near_cube").center, 0.0, 0.0, 0.0])
    aligned = expert.action(np.array([0.0, 0.0, 2.0, 0.0, 0.0, 0.37]), goal)
    backwards = expert.action(np.array([0.0, 0.0, 2.0, 0.0, 0.0, 0.37 + np.pi]), goal)
    assert np.linalg.norm(aligned[:2]) == pytest.approx(1.9, abs=1e-5)
    assert np.linalg.norm(backwards[:2]) == pytest.approx(1.9 * cfg.min_carrot, abs=1e-5)


def test_expert_reaches_one_goal_of_each_training_area_without_collision():
    from paper_repro.experiments.demos import evaluate_expert

    result = evaluate_expert(ExpertEvalConfig(episodes_per_area=1, controller="pd"), progress=False)
    assert result["ll_controller"] == "pd"
    for area in TRAINING_AREAS:
        counts = result["per_area"][area]
        assert counts == {**counts, "episodes": 1, "successes": 1, "collisions": 0}, area


def test_nearby_goals_are_in_open_water_near_the_area_but_outside_it():
    planner = GridPlanner(TRAINING)
    for area_name in TRAINING_AREAS:
        area = TRAINING.goal_area(area_name)
        rng = np.random.default_rng(1)
        for _ in range(5):
            goal = recorder.nearby_goal(area, TRAINING, rng, margin=2.0, min_clearance=1.0, planner=planner)
            offset = np.abs(goal - np.asarray(area.center))
            assert np.all(offset[:2] <= np.asarray(area.half_extents[:2]) + 2.0 + 1e-9)
            assert np.any(offset[:2] > np.asarray(area.half_extents[:2]))
            assert TRAINING.clearance(goal[None, :2])[0] >= 1.0


# ---------------------------------------------------------------------- recording


def test_recording_is_deterministic_and_resumes(tmp_path, env):
    config = DemoConfig(n_episodes=2, controller="pd", nearby_every=2)
    first = recorder.record_demos(config, tmp_path / "a", progress=False, env=env)
    second = recorder.record_demos(config, tmp_path / "b", progress=False, env=env)
    assert first["demos"] == second["demos"] == 2 and first["demos_missing"] == []
    a, b = ds.load_dataset(tmp_path / "a"), ds.load_dataset(tmp_path / "b")
    assert all(x.equals(y) for x, y in zip(a, b))
    meta = a[1].metadata
    assert meta["source"] == "expert" and meta["success"] and meta["ll_controller"] == "pd"
    assert meta["fog_density"] == 0.03 and meta["noise"] == "none" and meta["goal_kind"] == "nearby"
    assert a[0].metadata["goal_kind"] == "area" and a[0].metadata["goal_area"] == "near_cube"
    assert a[0].terminated[-1] and not a[0].terminated[:-1].any()
    # an interrupted recording (one demo lost) resumes to the same dataset
    ds.episode_files(tmp_path / "a")[1].unlink()
    resumed = recorder.record_demos(config, tmp_path / "a", progress=False, env=env)
    assert resumed["recorded_now"] == 1
    assert all(x.equals(y) for x, y in zip(ds.load_dataset(tmp_path / "a"), b))
    # other settings refuse to mix into the same folder
    with pytest.raises(ds.DatasetError, match="other settings.*seed"):
        recorder.record_demos(DemoConfig(n_episodes=2, controller="pd", seed=5), tmp_path / "a", progress=False,
                              env=env)


def test_recording_refuses_an_env_in_other_conditions(tmp_path, env):
    with pytest.raises(ValueError, match="fog 0.03.*fog 0.1"):
        recorder.record_demos(DemoConfig(n_episodes=1, controller="pd", fog_density=0.1), tmp_path / "x",
                              progress=False, env=env)


def test_demo_schedule_cycles_areas_and_sends_every_fourth_to_nearby_water():
    config = DemoConfig(n_episodes=8)
    plan = [recorder.demo_goal(config, TRAINING, k, 0)[:2] for k in range(8)]
    assert [area for area, _ in plan] == [TRAINING_AREAS[k % 3] for k in range(8)]
    assert [kind for _, kind in plan] == ["area", "area", "area", "nearby"] * 2
    assert recorder.demo_goal(config, TRAINING, 0, 0)[2].tolist() != recorder.demo_goal(config, TRAINING, 0, 1)[2].tolist()


# ---------------------------------------------------------------------- teleoperation


def test_pad_click_mapping_follows_flu():
    w = h = 240
    assert views.pad_to_action(w / 2, h / 2, w, h) == (0.0, 0.0)
    assert views.pad_to_action(0, 0, w, h) == pytest.approx((1.9, 1.9))  # top left: forward-left
    assert views.pad_to_action(w, 0, w, h) == pytest.approx((1.9, -1.9))
    assert views.pad_to_action(0, h, w, h) == pytest.approx((-1.9, 1.9))
    assert views.pad_to_action(w, h, w, h) == pytest.approx((-1.9, -1.9))
    assert views.pad_to_action(w / 2, 0, w, h) == pytest.approx((1.9, 0.0))  # up = forward
    assert views.pad_to_action(0, h / 2, w, h) == pytest.approx((0.0, 1.9))  # left = +dy
    assert views.pad_to_action(-50, 10_000, w, h) == pytest.approx((-1.9, 1.9))  # clipped to the pad
    x, y = views.action_to_pad(0.7, -1.2, w, h)
    assert views.pad_to_action(x, y, w, h) == pytest.approx((0.7, -1.2))
    with pytest.raises(ValueError, match="finite"):
        views.pad_to_action(float("nan"), 0, w, h)


def test_teleop_records_a_transition_per_action_and_saves_in_the_dataset_format(tmp_path, env):
    session = TeleopSession(env=env, dataset_path=tmp_path / "human")
    session.new_episode(goal_area="near_cube", seed=4)
    assert session.key("a") and session.key("w") and not session.key("x")
    assert session.pad_action(120, 0).tolist() == pytest.approx([1.9, 0.0, 0.5, math.pi / 8])
    session.click(120, 0)  # forward, with the pending depth and yaw
    assert session.pending_dz == 0.0 and session.pending_dpsi == 0.0
    session.click(240, 120)  # right
    session.key("ArrowRight")
    session.key(" ")  # yaw alone
    assert session.length == 3
    actions = session.episode().actions
    np.testing.assert_allclose(actions, [[1.9, 0, 0.5, math.pi / 8], [0, -1.9, 0, 0], [0, 0, 0, -math.pi / 8]],
                               atol=1e-6)
    file = session.save()
    loaded = ds.load_dataset(tmp_path / "human")
    assert file.name == "episode_00000.npz" and len(loaded) == 1
    assert loaded[0].equals(session.episode())
    meta = loaded[0].metadata
    assert meta["source"] == "human" and meta["goal_area"] == "near_cube" and meta["seed"] == 4
    # human and expert demos mix in one transitions batch
    assert ds.transitions(loaded + [synthetic_episode(2)])["actions"].shape == (5, 4)


def test_teleop_refuses_to_act_after_the_episode_ends(env):
    session = TeleopSession(env=env)
    with pytest.raises(RuntimeError, match="new_episode"):
        session.click(0, 0)
    session.new_episode(goal=[2.0, 0.0, 2.0], seed=0)  # within 1.9 m after one step forward
    session.click(120, 0)
    assert session.done
    with pytest.raises(RuntimeError, match="has ended"):
        session.click(120, 0)


def test_teleop_widget_builds_and_turns_events_into_steps(env):
    app = TeleopApp(session=TeleopSession(env=env))
    assert app.session.length == 0 and app.camera.value[:4] == b"\x89PNG"
    app._on_event({"type": "click", "dataX": 120, "dataY": 0})
    app._on_event({"type": "click", "relativeX": 60, "relativeY": 60, "boundingRectWidth": 120,
                   "boundingRectHeight": 120})  # displayed at half size: the centre
    app._on_event({"type": "keydown", "key": "s"})
    assert app.session.length == 2 and app.session.pending_dz == -0.5
    np.testing.assert_allclose(app.session.episode().actions[1], [0, 0, 0, 0], atol=1e-6)
    assert "step 2" in app.status.value


# ---------------------------------------------------------------------- figures and commands


def test_figures_are_written(tmp_path, env):
    episodes = [recorder.run_episode(env, ScriptedExpert(TRAINING), TRAINING.goal_area("near_cylinder").center,
                                     seed=0)[0].build({"scenario": "training", "goal_area": "near_cylinder",
                                                       "goal": [8.0, -2.7, 2.0], "source": "expert",
                                                       "success": True, "ll_controller": "pd"})]
    path = figures.trajectories_figure(episodes, tmp_path / "traj.png")
    image = cv2.imread(str(path))
    assert image is not None and image.shape[0] > 300 and image.shape[1] > 300
    # The committed path records (JSON) redraw exactly the same picture as the dataset.
    records = json.loads(json.dumps(figures.path_records(episodes)))
    assert records[0]["length"] == episodes[0].length and len(records[0]["xy"]) == episodes[0].length + 1
    np.testing.assert_array_equal(figures.trajectories_image(records), figures.trajectories_image(episodes))
    with pytest.raises(ValueError, match="make demos"):
        figures.trajectories_image([])
    view = TeleopSession(env=env)
    view.new_episode(goal_area="behind_cone", seed=0)
    picture = view.view()
    assert picture.shape[0] >= 336 and picture.shape[1] > 336 + 240 + 200


def test_demo_commands_are_registered():
    commands = cli.all_commands()
    for name in ("demos", "expert-success"):
        assert name in commands and callable(targets.resolve(commands[name].target))


def test_demos_command_records_figures_and_summary(tmp_path):
    from paper_repro.experiments import demos

    summary = demos.record(n=1, controller="pd", out=str(tmp_path / "d"), progress=False, figures_too=False)
    assert summary["demos"] == 1 and summary["bytes"] > 0
    written = json.loads(demos.summary_path().read_text())
    assert written["statistics"]["episodes"] == 1 and written["ll_controller"] == "pd"
    (episode,) = ds.load_dataset(tmp_path / "d")
    (path_record,) = json.loads(demos.demo_paths_path().read_text())
    assert path_record["length"] == episode.length and path_record["source"] == "expert"
    np.testing.assert_allclose(path_record["xy"], episode.poses[:, :2], atol=5e-4)
