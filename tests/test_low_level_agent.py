"""The low-level SAC+HER agent: real tiny training runs, resume, determinism, the controller and
the shipped checkpoint's behaviour on the paper's 20-goal protocol."""

from __future__ import annotations

import json
import pickle
import shutil

import numpy as np
import pytest

from paper_repro import cli, paths
from paper_repro.agents.low_level import evaluation
from paper_repro.agents.low_level import train as ll_train
from paper_repro.config import ConfigError, LowLevelTrainConfig, from_dict
from paper_repro.control import learned, resolve_controller

TINY = dict(total_steps=400, eval_interval=200, checkpoint_interval=200, learning_starts=150)


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    """Every output of this module goes to a temporary project root."""
    folder = tmp_path_factory.mktemp("ll_root")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv(paths.ROOT_ENV_VAR, str(folder))
        yield folder


@pytest.fixture(scope="module")
def tiny_run(root):
    config = ll_train.default_config(**TINY)
    return ll_train.train(config, run_name="tiny", out=root / "export")


def test_tiny_training_run_writes_config_progress_checkpoints(tiny_run, root):
    run = tiny_run.run_dir
    assert run == paths.runs_dir() / "tiny" and str(run).startswith(str(root))
    config = json.loads((run / "config.json").read_text())
    assert config["total_steps"] == 400 and config["seed"] == 1
    assert from_dict(LowLevelTrainConfig, config) == ll_train.default_config(**TINY)
    rows = ll_train.read_progress(run / "progress.csv")
    assert [row["env_steps"] for row in rows] == [200, 400]
    for column in ("wall_clock_s", "success_rate", "mean_final_position_error_m", "mean_final_yaw_error_deg",
                   "steps_per_s"):
        assert all(column in row for row in rows), column
    assert rows[1]["wall_clock_s"] > rows[0]["wall_clock_s"] > 0
    model_file, buffer_file = ll_train.checkpoint_files(run)
    assert model_file.name == "model_400.zip" and buffer_file.name == "replay_buffer_400.pkl"
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == [
        "best_400", "model_400.zip", "replay_buffer_400.pkl", "state.json"]  # older checkpoints are removed
    assert (run / "checkpoints" / "best_400" / "policy.npz").is_file()  # the best policy is part of it
    assert tiny_run.num_timesteps == 400 and tiny_run.replay_buffer_size == 400
    for name in ("policy.npz", "model.zip", "config.json", "progress.csv", "summary.json"):
        assert (root / "export" / name).is_file(), name


def test_a_run_name_that_exists_is_not_overwritten(tiny_run):
    with pytest.raises(SystemExit, match="--resume"):
        ll_train.train(ll_train.default_config(**TINY), run_name="tiny")


def test_interrupted_run_resumes_with_model_and_replay_buffer_intact(root):
    config = ll_train.default_config(**TINY)
    interrupted = ll_train.train(config, run_name="interrupted", callback=lambda model: model.num_timesteps < 250)
    assert interrupted.interrupted
    run = interrupted.run_dir
    state = json.loads((run / "checkpoints" / "state.json").read_text())
    assert state["num_timesteps"] == 200  # the checkpoint taken at the end of the second episode
    with open(ll_train.checkpoint_files(run)[1], "rb") as handle:
        saved = pickle.load(handle)
    assert saved.size() == 200

    seen = []
    resumed = ll_train.train(config, run_name="interrupted", resume=True,
                             callback=lambda model: seen.append(model.num_timesteps) or True)
    assert seen[0] == 201  # the step counter continues from the checkpoint
    assert resumed.num_timesteps == 400 and resumed.replay_buffer_size == 400
    with open(ll_train.checkpoint_files(run)[1], "rb") as handle:
        final = pickle.load(handle)
    for key in ("observation", "achieved_goal", "desired_goal"):  # the first 200 transitions are kept as they were
        np.testing.assert_array_equal(final.observations[key][:200], saved.observations[key][:200])
    np.testing.assert_array_equal(final.actions[:200], saved.actions[:200])
    assert [row["env_steps"] for row in ll_train.read_progress(run / "progress.csv")] == [200, 400]


def test_two_env_processes_keep_the_updates_per_step_and_resume(root):
    config = ll_train.default_config(**TINY, n_envs=2)
    assert config.sb3_schedule() == (1, 1)  # one gradient step per 2 transitions, as with one env
    interrupted = ll_train.train(config, run_name="two_envs", callback=lambda model: model.num_timesteps < 250)
    assert interrupted.interrupted
    state = json.loads((interrupted.run_dir / "checkpoints" / "state.json").read_text())
    assert state["num_timesteps"] == 200  # both envs' first episodes, checkpointed between episodes
    seen = []
    resumed = ll_train.train(config, run_name="two_envs", resume=True,
                             callback=lambda model: seen.append((model.num_timesteps, model._n_updates)) or True)
    assert seen[0][0] == 202 and resumed.num_timesteps == 400 and resumed.replay_buffer_size == 400
    steps, updates = seen[-1]
    # UTD 0.5 after learning_starts, as configured (the callback runs before its own step's update)
    assert updates == (steps - config.learning_starts) // 2 - 1
    assert [row["env_steps"] for row in ll_train.read_progress(resumed.run_dir / "progress.csv")] == [200, 400]


def test_schedule_keeps_updates_per_transition():
    for n_envs, train_freq, gradient_steps, expected in ((1, 2, 1, (2, 1)), (2, 2, 1, (1, 1)), (4, 2, 1, (1, 2)),
                                                        (2, 4, 3, (2, 3))):
        config = LowLevelTrainConfig(n_envs=n_envs, train_freq=train_freq, gradient_steps=gradient_steps)
        freq, steps = config.sb3_schedule()
        assert (freq, steps) == expected and steps / (freq * n_envs) == gradient_steps / train_freq
    with pytest.raises(ConfigError, match="n_envs"):
        LowLevelTrainConfig(n_envs=3, train_freq=2)


def test_resume_without_a_checkpoint_says_so(root):
    with pytest.raises(SystemExit, match="nothing to resume"):
        ll_train.train(ll_train.default_config(**TINY), run_name="never_started", resume=True)


def test_same_seed_gives_the_same_first_evaluation(root):
    config = ll_train.default_config(**{**TINY, "total_steps": 200})
    firsts = []
    for name in ("det_a", "det_b"):
        ll_train.train(config, run_name=name)
        firsts.append(ll_train.read_progress(paths.runs_dir() / name / "progress.csv")[0])
    ignore = {"wall_clock_s", "steps_per_s", "load_avg_1m"}  # measurements of the machine, not of the run
    a, b = ({k: v for k, v in row.items() if k not in ignore} for row in firsts)
    assert a == b


def test_train_ll_command_runs_and_ships_to_out(root):
    out = root / "cli_export"
    assert cli.main(["train-ll", "--steps", "200", "--seed", "3", "--run-name", "cli_run", "--out", str(out)]) == 0
    assert json.loads((paths.runs_dir() / "cli_run" / "config.json").read_text())["seed"] == 3
    controller = learned.load_controller(out)
    assert controller.metadata["run"] == "cli_run"


def test_learned_controller_matches_sb3_and_stays_in_bounds(tiny_run, root):
    controller = learned.load_controller(root / "export", mirror=False)  # the actor as trained: SB3's action
    model = learned.load_sb3_model(root / "export" / "model.zip")
    from paper_repro.envs.low_level import LowLevelEnv

    env = LowLevelEnv()
    obs, _ = env.reset(seed=4)
    for _ in range(30):
        action = controller.act(obs)
        assert action.shape == (4,) and action.dtype == np.float64
        assert np.all(np.abs(action) <= 1.0)
        np.testing.assert_allclose(action, model.predict(obs, deterministic=True)[0], atol=1e-5)
        obs, *_ = env.step(action)
    env.close()
    via_zip = learned.load_controller(root / "export" / "model.zip", mirror=False)  # an SB3 zip loads too
    np.testing.assert_allclose(via_zip.act(obs), controller.act(obs), atol=1e-6)


def test_missing_or_corrupt_checkpoint_says_how_to_get_one(tmp_path, tiny_run, root):
    with pytest.raises(learned.CheckpointError, match="make train-ll"):
        learned.load_controller(tmp_path / "nowhere")
    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    (corrupt / learned.POLICY_FILE).write_bytes(b"not a policy")
    with pytest.raises(learned.CheckpointError, match="corrupt.*make train-ll"):
        learned.load_controller(corrupt)
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes((root / "export" / learned.POLICY_FILE).read_bytes()[:500])
    with pytest.raises(learned.CheckpointError, match="make train-ll"):
        learned.load_controller(truncated)
    bad_zip = tmp_path / "model.zip"
    shutil.copyfile(root / "export" / "model.zip", bad_zip)
    bad_zip.write_bytes(bad_zip.read_bytes()[:2000])
    with pytest.raises(learned.CheckpointError, match="make train-ll"):
        learned.load_controller(bad_zip)


def test_controller_rejects_a_malformed_observation(tiny_run, root):
    controller = learned.load_controller(root / "export")
    with pytest.raises(ValueError, match="desired_goal"):
        controller.act({"observation": np.zeros(15), "achieved_goal": np.zeros(12)})
    with pytest.raises(ValueError, match="expects 39"):
        controller.act({"observation": np.zeros(14), "achieved_goal": np.zeros(12), "desired_goal": np.zeros(12)})


def test_train_config_rejects_bad_values():
    with pytest.raises(ConfigError, match="learning_starts = 100 .*> 100"):
        LowLevelTrainConfig(learning_starts=100)
    with pytest.raises(ConfigError, match="net_arch"):
        LowLevelTrainConfig(net_arch=())
    with pytest.raises(ConfigError, match="validation_seed"):
        LowLevelTrainConfig(eval_seed=5, validation_seed=5)


def test_protocol_goals_are_fixed_and_inside_the_cube():
    goals = evaluation.protocol_goals()
    assert goals.shape == (20, 4)
    np.testing.assert_array_equal(goals, evaluation.protocol_goals())
    assert np.all(np.abs(goals[:, :3]) <= 2.0) and np.all(np.abs(goals[:, 3]) <= np.pi)
    assert not np.allclose(goals, evaluation.protocol_goals(seed=LowLevelTrainConfig().validation_seed))


def test_pd_controller_passes_the_protocol_so_the_protocol_is_reachable():
    from paper_repro.control import PDController

    records = evaluation.evaluate(PDController().act, evaluation.protocol_goals(3))
    summary = evaluation.summarize(records)
    assert summary["successes"] == 3 and summary["successes_any_step"] == 3


def test_shipped_checkpoint_reaches_the_goals_and_table_ll_writes_its_outputs(root):
    assert learned.shipped_checkpoint_exists(), (
        f"no shipped policy in {learned.shipped_checkpoint_dir()}; {learned.HOW_TO_GET_ONE}")
    assert isinstance(resolve_controller("default"), learned.LearnedController)
    from paper_repro.experiments import table_ll

    result = table_ll.run()
    summary = result["summary"]
    assert summary["episodes"] == 20
    assert summary["successes"] >= 19, summary
    assert summary["successes_any_step"] >= summary["successes"]
    for name in ("table_ll.md", "table_ll.csv", "table_ll.tex", "ll_learning_curve.png", "ll_reached_poses.png"):
        assert (paths.figures_dir() / name).is_file(), name
    records = json.loads((paths.results_dir() / "ll_eval.json").read_text())["records"]
    assert len(records) == 20 and sum(r["success"] for r in records) == summary["successes"]
    assert "20/20" in (paths.figures_dir() / "table_ll.md").read_text()  # the paper's figure beside ours
