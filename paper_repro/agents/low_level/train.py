"""Train the low-level policy: SAC + HER (Stable-Baselines3) on ``paper_repro/LowLevel-v0``.

CleanRL-style: one readable function, :func:`train`, with a fixed seeding block, a run
directory named after env/algo/seed, and everything a run produces inside it::

    data/runs/<run name>/
      config.json              the LowLevelTrainConfig, as a dict
      progress.csv             one row per evaluation (env steps, wall clock, success, errors, steps/s)
      checkpoints/             the latest resumable state: state.json naming model_<step>.zip and
                               replay_buffer_<step>.pkl (SB3 save / save_replay_buffer)
      best/                    the policy with the best validation result (policy.npz + model.zip)

Every ``eval_interval`` env steps the current actor is exported to the NumPy controller that
ships (so the numbers are those of the shipped artifact) and run on the paper's protocol goals
(``eval_seed``) and on validation goals (``validation_seed``); the validation goals choose the
best policy and stop training early, the protocol goals are only reported.

Checkpoints are taken at episode boundaries (episodes are always 100 steps: truncation, never
termination), so a resumed run starts a fresh episode and its replay buffer holds only whole
episodes; ``--resume`` continues with model, optimiser, temperature, replay buffer and step
counter intact.

Hyperparameters. The paper fixes SAC, HER ("future" goals), the MDP and the 150k-step budget;
the rest is ours, chosen by tuning runs on this kit's 2-core CPU, shared with other jobs (seed 1
unless noted; env steps at the first evaluation, every 2.5k, where all 20 protocol goals were held):

  [64, 64],   UTD 1            27.5k    [128, 128], UTD 1                        20k
  [128, 128], UTD 1, gamma .98 no (7/20 at 20k)   [128, 128], UTD 0.5 (train_freq 2)  25k; seed 2: 25k
  [128, 128], UTD 0.25         no (11/20 at 35k)

* ``net_arch=(128, 128)``: [64, 64] needs more steps; [256, 256] costs twice the time per
  gradient step (~31 vs ~15 ms measured under load) for a 39-number input and 4 outputs.
* ``train_freq=2, gradient_steps=1`` (one gradient step per two env steps): about as sample
  efficient as one per step here (25k vs 20k steps) for 60% of the gradient steps, so less wall
  clock; one per four steps was clearly worse. The learner sets the pace: the env alone runs
  ~1,200 steps/s, an SB3 gradient step with HER sampling takes ~10 ms or more.
* ``gamma=0.95``: the horizon (~20 steps, 2 s) of the HER papers; 0.98 learned more slowly.
* ``learning_rate=1e-3, batch_size=256, n_sampled_goal=4, learning_starts=1000``: rl-baselines3-
  zoo's SAC+HER settings for FetchReach (1000 random steps = ten whole episodes, more than the one
  HER needs). ``tau=0.05``: faster target tracking than SB3's 0.005, usual for HER; not tuned.
* ``torch_threads=1``: two threads made a gradient step 10-20 times slower on the shared cores.
* ``n_envs=1``: ``n_envs=2`` steps two envs in worker processes (``SubprocVecEnv``) and acts on
  both observations in one forward pass, with the configured updates per transition
  (``LowLevelTrainConfig.sb3_schedule``: ``train_freq`` counts transitions, not vectorised steps).
  It halves only the env and acting time per transition, and the learner (an SB3 gradient step
  with HER sampling every 2 transitions) is most of a training step: 3k steps from scratch ran at
  24.9 train-only steps/s with two envs against 28.8 with one, back to back on the 2 shared cores
  (load average 17 and 14). Episodes are all 100 steps, so the envs' episodes end together and
  checkpoints still fall between episodes; a run resumes with the ``n_envs`` of its config.json.
  The env processes are spawned (as ``experiments.parallel``'s workers), so a script that calls
  :func:`train` with ``n_envs > 1`` needs the ``if __name__ == "__main__":`` guard.
* Episodes as the HL uses the LL (``LowLevelTrainConfig.env``): half the runs start with a random
  velocity and heading, half re-anchor the goal every 5 steps (the same subgoal re-issued or a new
  one); trained only from rest on held goals, the policy reached every goal of the 20-goal test but
  spun when the HL re-issued a subgoal every 0.5 s (``agents/low_level/tracking.py``).
* Pilot runs for these episodes (seed 1, 2 shared cores; "yaw" = the smallest, over evaluations, of
  the largest heading excursion on 6 random re-issued validation commands, PD: 0 deg):

    HL-use episodes, target entropy -4 (SB3's default)      first 20/20 at 55k, yaw 37 deg (72k steps)
    + subgoal-like goals                                    no 20/20 by 92k, yaw 79 deg
    + subgoal-like goals, gamma 0.98                        no 20/20 by 25k (stopped)
    + subgoal-like, held/re-issued re-anchors, entropy -2   first 20/20 at 55k, yaw 102 deg (60k)
    + subgoal-like, held/re-issued re-anchors, entropy 0    first 20/20 at 50k, yaw 39 deg (130k)
    the same on the "holoocean" dynamics preset             no 20/20 by 62k, yaw 33 deg
    the same, "holoocean", 150k steps (train-ll --dynamics holoocean; shipped as ll_sac_her_holoocean)
                                                            first 20/20 at 100k, yaw 28 deg (122.5k)
    the same on "fossen" + Baselines-HER action penalty 1 (action_l2.py)
                                                            no 20/20 by 62.5k (stopped), yaw 205 deg

  (the last two were run while the machine was shared three ways; steps, not minutes, compare.)
  ``target_entropy=0`` reached 20/20 fastest: where the critic is flat in an action (a far goal does
  not care how the heading goes on the way), the entropy term pulls that action's mean to 0. None
  held the heading within 5 deg: under the paper's sparse reward a far subgoal's value hardly depends
  on the heading in transit (our vehicle turns ~1 rad/s at 10 % yaw command and can fix its heading
  on arrival), and the HL's 1.9 m subgoals are out of reach within one 0.5 s HL step for a 0.9 m/s
  vehicle, so re-issuing one never rewards holding the heading (``tracking.py``; the README's notes).
* Model selection and early stop also need every random re-issued *validation* command tracked
  (heading within 5 deg, straight path, >= 90 % of PD's progress; ``tracking.TrackingValidator``).
* Early stop after 3 evaluations in a row with every *validation* goal held; ``total_steps``
  (the paper's 150k) is only the ceiling.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import platform
import random
import shutil
import time
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np

from paper_repro import manifest, paths, runlock
from paper_repro.agents.low_level import evaluation
from paper_repro.agents.low_level.export import export_policy, ship
from paper_repro.config import LowLevelTrainConfig, by_scale, describe, from_dict
from paper_repro.control import learned

ENV_ID = "paper_repro/LowLevel-v0"
ALGO = "sac_her"
SHIPPED_NAME = learned.CHECKPOINT_NAME  # the "fossen" policy; learned.checkpoint_name(dynamics) in general
PROGRESS_FIELDS = (
    "env_steps", "wall_clock_s", "success_rate", "successes", "success_any_step_rate",
    "mean_final_position_error_m", "max_final_position_error_m",
    "mean_final_yaw_error_deg", "max_final_yaw_error_deg",
    "val_success_rate", "val_mean_final_position_error_m", "val_mean_final_yaw_error_deg",
    "track_ok_rate", "track_max_yaw_deg", "track_max_path_ratio", "track_min_progress_vs_pd",
    "train_success_rate", "episodes", "steps_per_s", "load_avg_1m",
)


def default_config(dynamics: str | None = None, **overrides: Any) -> LowLevelTrainConfig:
    """The configuration for the current scale (``LowLevelTrainConfig.for_scale``; smoke: a few
    hundred steps with a tiny net), on another vehicle preset if ``dynamics`` is given."""
    return LowLevelTrainConfig.for_scale(dynamics, **overrides)


def run_name_for(config: LowLevelTrainConfig) -> str:
    """CleanRL-style run name: env, algorithm, seed, and the vehicle preset unless it is "fossen" (no
    timestamp, so a run can be resumed by name)."""
    dynamics = config.env.sim.dynamics
    suffix = "" if dynamics == "fossen" else f"__{dynamics}"
    return f"{ENV_ID.split('/')[-1]}__{ALGO}__seed{config.seed}{suffix}"


@dataclasses.dataclass
class TrainResult:
    """What a training call produced: where, how far, and the best validation evaluation."""

    run_dir: Path
    num_timesteps: int
    replay_buffer_size: int  # transitions (all envs)
    first_perfect_step: int | None  # first evaluation with every protocol goal reached
    best: dict[str, Any]
    stopped_early: bool
    export_dir: Path | None
    interrupted: bool = False


def _make_env(config: LowLevelTrainConfig, from_rest: bool = False):
    """The training env (episodes as the HL uses the LL), or with ``from_rest`` the paper's protocol env."""
    from paper_repro.envs.low_level import LowLevelEnv

    return LowLevelEnv(config.env.from_rest() if from_rest else config.env)


class _EnvFactory:
    """Builds one training env in a worker process (a picklable callable for ``SubprocVecEnv``)."""

    def __init__(self, config: LowLevelTrainConfig):
        self.config = config

    def __call__(self):
        from stable_baselines3.common.monitor import Monitor

        return Monitor(_make_env(self.config))


def _make_training_env(config: LowLevelTrainConfig):
    """The env SB3 trains on: the env itself (SB3 wraps it) for one, else ``n_envs`` worker processes."""
    if config.n_envs == 1:
        return _make_env(config)
    from stable_baselines3.common.vec_env import SubprocVecEnv

    return SubprocVecEnv([_EnvFactory(config)] * config.n_envs, start_method="spawn")


def make_model(config: LowLevelTrainConfig, env, buffer_size: int | None = None):
    """A fresh SB3 SAC + HER model of ``config`` on ``env`` (training and ``make bench`` build the same)."""
    from stable_baselines3 import HerReplayBuffer

    from paper_repro.agents.low_level.action_l2 import ActionL2SAC

    train_freq, gradient_steps = config.sb3_schedule()
    return ActionL2SAC(
        "MultiInputPolicy", env, action_l2=config.action_l2, seed=config.seed, device="cpu", verbose=0,
        learning_rate=config.learning_rate, buffer_size=buffer_size or config.buffer_size,
        batch_size=config.batch_size, gamma=config.gamma, tau=config.tau, train_freq=(train_freq, "step"),
        gradient_steps=gradient_steps, learning_starts=config.learning_starts,
        ent_coef=config.ent_coef, target_entropy=config.target_entropy,
        # foreach Adam: one vectorised update over a network's tensors instead of a loop over them;
        # the same numbers (tests/test_action_l2.py), 0.43 instead of 0.61 ms per critic step here
        policy_kwargs=dict(net_arch=list(config.net_arch), optimizer_kwargs=dict(foreach=True)),
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs=dict(n_sampled_goal=config.n_sampled_goal, goal_selection_strategy="future"),
    )


def _make_callback(model, config, run, state, eval_env, validator, progress_bar, extra):
    """The SB3 callback: progress bar, evaluations (at episode ends), checkpoints (between episodes)."""
    from stable_baselines3.common.callbacks import BaseCallback

    from paper_repro.control.learned import LearnedController, actor_layers

    protocol = evaluation.protocol_goals(config.eval_episodes, config.eval_seed, config.env.goal_half_extent)
    validation = evaluation.protocol_goals(config.eval_episodes, config.validation_seed,
                                           config.env.goal_half_extent)

    class Tracker(BaseCallback):
        def __init__(self):
            super().__init__()
            self.stop = False
            self.episode_end = False
            self.recent = deque(maxlen=20)
            self.mark = time.perf_counter()  # state["wall_clock_s"] counts everything up to here
            self.clock = self.mark  # start of the training stretch since the last evaluation
            self.steps_at_clock = state["num_timesteps"]

        def tick(self) -> float:
            """Bring state["wall_clock_s"] (training + evaluations, all sessions) up to now."""
            now = time.perf_counter()
            state["wall_clock_s"] += now - self.mark
            self.mark = now
            return now

        def _on_step(self) -> bool:
            dones = self.locals["dones"]
            progress_bar.update(len(dones))
            if extra is not None and not extra(model):
                raise KeyboardInterrupt("stopped by the caller's callback")
            # Every episode is max_episode_steps long, so the envs' episodes end on the same step.
            self.episode_end = bool(np.all(dones))
            for done, info in zip(dones, self.locals["infos"]):
                if done:
                    self.recent.append(bool(info.get("is_success", False)))
            if self.episode_end and model.num_timesteps >= state["next_eval"]:
                self.evaluate()
            return not self.stop

        def _on_rollout_start(self) -> None:
            # Called after the last step's transition is stored and the learner has trained.
            if self.episode_end and model.num_timesteps >= state["next_checkpoint"]:
                self.tick()
                save_checkpoint(model, run, state)
                state["next_checkpoint"] = _next_multiple(model.num_timesteps, config.checkpoint_interval)

        def evaluate(self) -> None:
            now = self.tick()
            steps_per_s = (model.num_timesteps - self.steps_at_clock) / max(now - self.clock, 1e-9)
            controller = LearnedController(*actor_layers(model))
            row = evaluate_row(controller, eval_env, config, protocol, validation)
            row.update({k: round(v, 5) for k, v in validator(controller).items()})
            row.update(env_steps=int(model.num_timesteps), wall_clock_s=round(state["wall_clock_s"], 2),
                       train_success_rate=float(np.mean(self.recent)) if self.recent else 0.0,
                       episodes=int(model._episode_num), steps_per_s=round(steps_per_s, 2),
                       load_avg_1m=round(os.getloadavg()[0], 2))  # other jobs on the CPU slow steps/s
            append_progress(run / "progress.csv", row)
            record_evaluation(model, run, state, config, row)
            progress_bar.set_postfix(success=f"{row['successes']}/{config.eval_episodes}",
                                     val=f"{row['val_success_rate']:.2f}",
                                     err_m=f"{row['mean_final_position_error_m']:.3f}")
            state["next_eval"] = _next_multiple(model.num_timesteps, config.eval_interval)
            state["last_eval_step"] = model.num_timesteps
            if config.stop_after_perfect_evals and state["perfect_streak"] >= config.stop_after_perfect_evals:
                progress_bar.write(f"stopping early at {model.num_timesteps} steps: "
                                   f"{state['perfect_streak']} evaluations in a row reached every validation goal")
                state["stopped_early"] = True
                self.stop = True
            self.clock, self.steps_at_clock = time.perf_counter(), model.num_timesteps  # steps/s: training only

    return Tracker()


def _next_multiple(value: int, step: int) -> int:
    return (value // step + 1) * step


def evaluate_row(controller, eval_env, config, protocol, validation) -> dict[str, Any]:
    """Protocol and validation figures of one controller, as one progress row (without step/time)."""
    kwargs = dict(env=eval_env, success_distance_m=config.success_distance_m, success_yaw_deg=config.success_yaw_deg)
    test = evaluation.summarize(evaluation.evaluate(controller.act, protocol, **kwargs))
    val = evaluation.summarize(evaluation.evaluate(controller.act, validation, **kwargs))
    row = {key: test[key] for key in ("success_rate", "successes", "success_any_step_rate",
                                     "mean_final_position_error_m", "max_final_position_error_m",
                                     "mean_final_yaw_error_deg", "max_final_yaw_error_deg")}
    row.update(val_success_rate=val["success_rate"],
               val_mean_final_position_error_m=val["mean_final_position_error_m"],
               val_mean_final_yaw_error_deg=val["mean_final_yaw_error_deg"])
    return {k: (round(v, 5) if isinstance(v, float) else v) for k, v in row.items()}


def record_evaluation(model, run: Path, state: dict, config: LowLevelTrainConfig, row: dict) -> None:
    """Track the first all-success point, the best validation policy and the perfect-eval streak."""
    if row["successes"] == config.eval_episodes and state["first_perfect_step"] is None:
        state["first_perfect_step"] = row["env_steps"]
        state["first_perfect_wall_clock_s"] = row["wall_clock_s"]
    tracking = row.get("track_ok_rate", 1.0)  # 1.0 where no tracking validation ran
    perfect = row["val_success_rate"] >= 1.0 and tracking >= 1.0
    state["perfect_streak"] = state["perfect_streak"] + 1 if perfect else 0
    # Best: most validation goals held plus re-issued commands tracked, then the smallest heading
    # excursion under re-issued commands, then the smallest mean final error (metres + degrees/50). A policy that reaches goals from rest but spins under re-issued
    # subgoals is no use to the HL.
    score = (row["val_success_rate"] + tracking, -row.get("track_max_yaw_deg", 0.0),
             -(row["val_mean_final_position_error_m"] + row["val_mean_final_yaw_error_deg"] / 50.0))
    if state["best"] is None or score > tuple(state["best"]["score"]):
        state["best"] = {"score": list(score), **row}
        export_policy(model, run / "best", {"run": run.name, "env_steps": row["env_steps"],
                                             "validation_success_rate": row["val_success_rate"]})


def append_progress(path: Path, row: dict[str, Any]) -> None:
    new = not path.exists()
    with open(path, "a", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=PROGRESS_FIELDS)
        if new:
            writer.writeheader()
        writer.writerow({key: row.get(key, "") for key in PROGRESS_FIELDS})


def read_progress(path: Path) -> list[dict[str, float]]:
    """The rows of a progress.csv, numbers as floats (empty cells dropped)."""
    with open(path, newline="") as handle:
        return [{k: float(v) for k, v in row.items() if v not in ("", None)} for row in csv.DictReader(handle)]


def _truncate_progress(path: Path, num_timesteps: int) -> None:
    """Drop rows written after the checkpoint being resumed (they will be written again)."""
    if not path.exists():
        return
    with open(path, newline="") as handle:
        rows = [row for row in csv.DictReader(handle) if float(row["env_steps"]) <= num_timesteps]
    path.unlink()
    for row in rows:
        append_progress(path, row)


def save_checkpoint(model, run: Path, state: dict) -> None:
    """Model + replay buffer + trainer state, under step-numbered names; ``state.json`` is replaced
    last and names the pair, so an interruption at any moment leaves the previous checkpoint whole."""
    folder = run / "checkpoints"
    folder.mkdir(exist_ok=True)
    step = int(model.num_timesteps)
    files = {"model": f"model_{step}.zip", "replay_buffer": f"replay_buffer_{step}.pkl"}
    model.save(folder / files["model"])
    model.save_replay_buffer(folder / files["replay_buffer"])
    if (run / "best").is_dir():  # the best policy so far belongs to this checkpoint (restored on resume)
        files["best"] = f"best_{step}"
        shutil.copytree(run / "best", folder / files["best"], dirs_exist_ok=True)
    hashed = [folder / files["model"], folder / files["replay_buffer"]]
    if "best" in files:
        hashed += sorted(p for p in (folder / files["best"]).iterdir() if p.is_file())
    # The manifest: resume verifies every file against it (a damaged checkpoint is refused by name).
    sha = {str(p.relative_to(folder)): manifest.sha256(p) for p in hashed}
    state = {**state, "num_timesteps": step, "checkpoint": files, "sha256": sha}
    (folder / "state_tmp.json").write_text(json.dumps(state, indent=2) + "\n")
    os.replace(folder / "state_tmp.json", folder / "state.json")
    for old in [*folder.glob("model_*.zip"), *folder.glob("replay_buffer_*.pkl"), *folder.glob("best_*")]:
        if old.name not in files.values():
            shutil.rmtree(old) if old.is_dir() else old.unlink()


def _verify_checkpoint(run: Path, state: dict) -> None:
    """Every file the checkpoint's manifest lists is there with its sha256 (older runs have none)."""
    folder = run / "checkpoints"
    for name, digest in (state.get("sha256") or {}).items():
        path = folder / name
        if not path.is_file() or manifest.sha256(path) != digest:
            raise SystemExit(f"train-ll: checkpoint file {path} is missing or damaged (sha256 differs from "
                             f"state.json); delete {folder} and resume to start the run over")


def _restore_best(run: Path, state: dict) -> None:
    """Make ``run/best`` the best policy the checkpoint knows (a later best, exported after the last
    checkpoint, is dropped with the evaluations that found it: they are run again)."""
    saved = (state.get("checkpoint") or {}).get("best")
    shutil.rmtree(run / "best", ignore_errors=True)
    if saved and (run / "checkpoints" / saved).is_dir():
        shutil.copytree(run / "checkpoints" / saved, run / "best")


def checkpoint_files(run: Path) -> tuple[Path, Path]:
    """The (model, replay buffer) files of a run's last checkpoint, as named by its state.json."""
    folder = run / "checkpoints"
    files = json.loads((folder / "state.json").read_text()).get(
        "checkpoint", {"model": "model.zip", "replay_buffer": "replay_buffer.pkl"})
    return folder / files["model"], folder / files["replay_buffer"]


def has_checkpoint(run: Path) -> bool:
    return (run / "checkpoints" / "state.json").is_file()


def train(config: LowLevelTrainConfig | None = None, *, run_name: str | None = None, **options: Any) -> TrainResult:
    """:func:`_train` holding the run's lock (``runlock``): a second process on the same run is refused
    at once instead of writing one interleaved ``progress.csv``."""
    config = config or default_config()
    run_name = run_name or run_name_for(config)
    with runlock.hold(paths.run_dir(run_name)):
        return _train(config, run_name=run_name, **options)


def _train(config: LowLevelTrainConfig | None = None, *, run_name: str | None = None, resume: bool = False,
           out: str | Path | None = None, callback=None, fresh: bool = False) -> TrainResult:
    """Train (or resume) SAC + HER on the LL env; evaluate, checkpoint, and ship the best policy to ``out``.

    ``callback(model) -> bool`` is called every env step; returning False interrupts the run as
    Ctrl-C would (tests use it to check that a resumed run continues where the checkpoint was).
    ``out=None`` ships nowhere; the ``train-ll`` command passes the shipped folder.
    ``fresh=True`` deletes an existing run of the same name first (notebooks rerun this way).
    """
    import torch

    from paper_repro.agents.low_level.action_l2 import ActionL2SAC
    from tqdm import tqdm

    config = config or default_config()
    run_name = run_name or run_name_for(config)
    run = paths.run_dir(run_name)
    if fresh and not resume:
        shutil.rmtree(run)
        run = paths.run_dir(run_name)

    if resume and not has_checkpoint(run):
        if not (run / "config.json").exists() and not (run / "progress.csv").exists():
            raise SystemExit(f"train-ll: nothing to resume in {run} (no such run); start it without --resume")
        # Killed before its first checkpoint: nothing resumable was written, so the run starts over.
        print(f"train-ll: {run} has no checkpoint yet; starting it over from step 0")
        for stale in ("progress.csv", "config.json"):
            (run / stale).unlink(missing_ok=True)
        shutil.rmtree(run / "best", ignore_errors=True)
        resume = False
    if resume:
        saved_dict = json.loads((run / "config.json").read_text())
        saved_dict.setdefault("n_envs", 1)  # runs from before n_envs stepped one env (their buffers say so)
        saved = from_dict(LowLevelTrainConfig, saved_dict)
        if saved.seed != config.seed:
            raise SystemExit(f"train-ll: run {run_name} was trained with seed {saved.seed}, not {config.seed}")
        config = dataclasses.replace(saved, total_steps=config.total_steps)  # only the budget may change
        state = json.loads((run / "checkpoints" / "state.json").read_text())
        _verify_checkpoint(run, state)
        state["stopped_early"] = False
        _truncate_progress(run / "progress.csv", state["num_timesteps"])
        _restore_best(run, state)
    else:
        if has_checkpoint(run) or (run / "progress.csv").exists():
            raise SystemExit(f"train-ll: run {run_name} already exists at {run}; pass --resume to continue it "
                             f"(one killed before its first checkpoint starts over) or --run-name NAME for a new one")
        state = {"num_timesteps": 0, "wall_clock_s": 0.0, "next_eval": config.eval_interval,
                 "next_checkpoint": config.checkpoint_interval, "first_perfect_step": None,
                 "first_perfect_wall_clock_s": None, "perfect_streak": 0, "best": None, "stopped_early": False,
                 "machine": {"cpus": os.cpu_count(), "platform": platform.platform(),
                             "processor": platform.processor() or platform.machine()}}
    (run / "config.json").write_text(json.dumps(describe(config), indent=2) + "\n")

    # Seeding block. A resumed run reseeds from (seed, step) so it is reproducible from its checkpoint.
    seed = config.seed + state["num_timesteps"]
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
    torch.set_num_threads(config.torch_threads)

    env = _make_training_env(config)
    eval_env = _make_env(config, from_rest=True)
    from paper_repro.agents.low_level.tracking import TrackingValidator

    validator = TrackingValidator(config.tracking_validation_commands, config.validation_seed,
                                  dynamics=config.env.sim.dynamics)
    if resume:
        model_file, buffer_file = checkpoint_files(run)
        model = ActionL2SAC.load(model_file, env=env, device="cpu")
        model.load_replay_buffer(buffer_file)  # HER: the buffer gets the env from the model
        model.set_random_seed(seed)
    else:
        model = make_model(config, env)
    start = int(model.num_timesteps)
    remaining = config.total_steps - start
    interrupted = False
    with tqdm(total=config.total_steps, initial=start, desc=f"train-ll {run_name}", unit="step",
              dynamic_ncols=True, mininterval=1.0) as progress_bar:
        tracker = _make_callback(model, config, run, state, eval_env, validator, progress_bar, callback)
        if remaining > 0 and not state.get("stopped_early"):
            try:
                model.learn(total_timesteps=remaining, reset_num_timesteps=False, callback=tracker,
                            log_interval=None)
            except KeyboardInterrupt:
                interrupted = True
    if interrupted:
        resumable = json.loads((run / "checkpoints" / "state.json").read_text())["num_timesteps"] \
            if has_checkpoint(run) else 0
        print(f"train-ll: interrupted at {model.num_timesteps} steps; the last checkpoint holds {resumable} "
              f"steps: continue with --resume --run-name {run_name}")
    else:
        if state.get("last_eval_step", 0) < model.num_timesteps:
            tracker.evaluate()  # the budget's last steps get an evaluation row too
        tracker.tick()
        save_checkpoint(model, run, state)
    export_dir = None
    if out is not None and not interrupted and state["best"] is not None:
        export_dir = ship(run / "best", Path(out), run, {
            "run": run_name, "best": state["best"], "first_perfect_step": state["first_perfect_step"],
            "first_perfect_wall_clock_s": state["first_perfect_wall_clock_s"],
            "num_timesteps": int(model.num_timesteps), "stopped_early": bool(state["stopped_early"]),
            "machine": state.get("machine"),
        })
    env.close()
    eval_env.close()
    validator.close()
    return TrainResult(run_dir=run, num_timesteps=int(model.num_timesteps),
                       replay_buffer_size=int(model.replay_buffer.size()) * model.replay_buffer.n_envs,
                       first_perfect_step=state["first_perfect_step"], best=state["best"] or {},
                       stopped_early=bool(state["stopped_early"]), export_dir=export_dir, interrupted=interrupted)


def cli(steps: int | None = None, seed: int | None = None, resume: bool = False, run_name: str | None = None,
        out: str | None = None, dynamics: str | None = None) -> TrainResult:
    """``train-ll``: train from scratch (or ``--resume``) and ship the best policy.

    At paper scale the policy goes to ``data/checkpoints/ll_sac_her/`` (the shipped one; another
    ``--dynamics`` preset to ``ll_sac_her_<preset>/``); at smoke scale to ``<run dir>/export``
    unless ``--out`` says otherwise.
    """
    overrides = {k: v for k, v in (("total_steps", steps), ("seed", seed)) if v is not None}
    config = default_config(dynamics=dynamics, **overrides)
    name = run_name or run_name_for(config)
    if out is None:
        shipped_name = learned.checkpoint_name(config.env.sim.dynamics)
        out = by_scale(smoke=paths.run_dir(name) / "export", paper=paths.checkpoints_dir() / shipped_name)
    result = train(config, run_name=name, resume=resume, out=out)
    if result.interrupted:
        raise SystemExit(1)
    best = result.best
    print(f"train-ll: {result.num_timesteps} env steps in {result.run_dir}")
    if result.first_perfect_step is not None:
        print(f"  first evaluation with {config.eval_episodes}/{config.eval_episodes}: "
              f"{result.first_perfect_step} env steps")
    if best:
        print(f"  best (validation) at {best['env_steps']} steps: protocol {best['successes']}/"
              f"{config.eval_episodes}, mean final error {best['mean_final_position_error_m']:.3f} m, "
              f"{best['mean_final_yaw_error_deg']:.2f} deg")
    if result.export_dir is not None:
        print(f"  shipped to {result.export_dir}")
    return result
