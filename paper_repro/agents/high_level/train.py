"""``make train-hl``: RLPD from the demonstrations in the training scenario, resumable.

One run lives in ``data/runs/<run_name>/`` (``build/<scale>/data/runs/`` below paper scale):
  config.json          the HLTrainConfig, its hash, the trunk's source and the demos used
  encoder.npz          the frozen trunk this run uses (float16), so a resume uses the same one
  demo_buffer/         the demos' cached trunk features (computed once)
  progress.csv         one row per evaluation: env steps, wall clock, updates, success rate, returns
  checkpoint/          the last checkpoint, one folder swapped in by one rename (``manifest``):
    agent.npz          the full agent state; state.json: counters, rng states, wall clock
    online_buffer/     the agent's own transitions (chunked; unchanged chunks hard-linked)
    policy.npz         the best evaluated policy so far (float16) + encoder.npz: a policy folder
    progress.csv       the rows up to this checkpoint; manifest.json: the step, sha256 of each file
  summary.json         what the run reached, for the report

Nothing is shipped while training: a finished run (``ship``, default at paper scale) or
``make ship-hl`` copies the checkpoint's best policy to ``data/checkpoints/hl_rlpd/`` in one
atomic folder swap (``ship.py``). A kill at any instant (SIGINT, SIGKILL, also mid-save) leaves
the previous checkpoint, which resume verifies against its manifest; killed before the first
checkpoint, the run starts over from its trunk and demo features.

The loop, every env step: the stochastic policy acts on the unshifted trunk features of the
current frame; the next frame's features are computed once (``views`` of them) and stored as
this transition's next observation and the next transition's observation; then, once
``learning_starts`` online transitions exist, one ``agent.update`` on a symmetric batch
(half demos, half online, interleaved). Evaluations and checkpoints happen at episode ends,
so a resumed run starts a fresh episode and loses nothing it saved.

That is ``HLTrainConfig.mode = "sequential"`` (the default; the same seed gives the same run).
``"actor_learner"`` splits the loop as SERL does (``actor_learner.py``: why processes, the UTD
bound, what is seeded): an actor process acts, steps, computes features and evaluates, and this
process (``_learn_concurrently``) stores its transitions, updates at most once per env step,
and records evaluations and checkpoints at the same episode ends, in the same files.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import shutil
import time
from pathlib import Path
from typing import Any, Callable

import jax
import numpy as np

from paper_repro import atomic, manifest, paths, runlock
from paper_repro import config as config_lib
from paper_repro.agents.high_level import acting, buffers, checkpoint, encoder
from paper_repro.agents.high_level import evaluate as evaluation
from paper_repro.agents.high_level import policy as policy_lib
from paper_repro.agents.high_level.acting import acting_batch, features_of
from paper_repro.agents.high_level.checkpoint import CHECKPOINT_DIR, RESUME_FIX, load_checkpoint
from paper_repro.agents.high_level.rlpd import RLPDAgent
from paper_repro.config import CONCURRENT_FIELDS, ConfigError, HLTrainConfig
from paper_repro.validate import read_json

PROGRESS_FIELDS = ("env_steps", "wall_clock_s", "updates", "episodes", "eval_success_rate", "eval_successes",
                   "eval_episodes", "eval_return_mean", "eval_collisions", "train_return_mean",
                   "train_success_rate", "critic_loss", "q", "actor_loss", "entropy", "temperature")
STATE_FILE = "state.json"
PROGRESS_FILE = "progress.csv"


class DemoError(ValueError):
    """No usable demonstrations."""


# ---------------------------------------------------------------------- pieces


def _json(value: Any) -> Any:
    return json.loads(json.dumps(value, default=str))


def _write_json(path: Path, value: Any) -> None:
    atomic.write_json(path, value, indent=2, default=str)


def demo_buffer(episodes: list, extractor: encoder.FeatureExtractor, views: int, batch: int,
                progress: bool = True) -> buffers.FeatureBuffer:
    """Every demo transition with cached trunk features (each frame through the trunk once)."""
    from tqdm import tqdm

    if not episodes:
        raise DemoError("the demonstration set is empty: no successful episodes to learn from; record demos "
                        "with `make demos` (or check the demo path)")
    rows = sum(e.length for e in episodes)
    buffer = buffers.FeatureBuffer(rows, extractor.shapes, views, name="demo buffer")
    for episode in tqdm(episodes, desc="demo features", unit="episode", disable=not progress, leave=False):
        obs = episode.observations
        feats = extractor.batched({"camera": obs["camera"], "sonar": obs["sonar"]}, batch=batch)
        now = {"camera": feats["camera"][:-1], "sonar": feats["sonar"][:-1], "state": obs["state"][:-1]}
        after = {"camera": feats["camera"][1:], "sonar": feats["sonar"][1:], "state": obs["state"][1:]}
        buffer.add_batch(now, policy_lib.to_normalised(episode.actions), episode.rewards, episode.terminated, after)
    return buffer


def load_demos(demo_path: str | Path | None) -> tuple[list, dict]:
    """Successful demo episodes and facts about them (path, count, LL controllers).

    ``demo_path``: ``expert`` (default), ``human``, ``mixed``, a dataset folder or a list of them
    (``paper_repro.demos.selection``)."""
    from paper_repro.demos import selection

    try:
        return selection.load(demo_path)
    except selection.DemoSelectionError as error:
        raise DemoError(str(error)) from None


def check_demo_frame(demo_info: dict, wanted: str) -> None:
    """Refuse demos recorded in another subgoal frame: their actions would mean other subgoals here."""
    frames = demo_info["subgoal_references"]
    if frames != [wanted]:
        raise DemoError(f"the demos {demo_info['path']} were recorded with the HL env's subgoal_reference "
                        f"{' and '.join(map(repr, frames))}; this run's env uses {wanted!r}: record them again "
                        "(make demos ARGS=--overwrite) or train in the env they were recorded in")


def _read_progress(path: Path, up_to_steps: int) -> list[dict]:
    if not path.exists():
        return []
    with open(path, newline="") as handle:
        return [row for row in csv.DictReader(handle) if int(float(row["env_steps"])) <= up_to_steps]


def _write_progress(path: Path, rows: list[dict]) -> None:
    with atomic.replacing(path) as temporary, open(temporary, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=PROGRESS_FIELDS)
        writer.writeheader()
        writer.writerows(rows)


def read_progress(path: str | Path) -> list[dict[str, float]]:
    """A run's progress.csv as floats (empty cells as NaN)."""
    path = Path(path)
    if not path.exists():
        return []
    with open(path, newline="") as handle:
        return [{k: float(v) if v not in ("", None) else float("nan") for k, v in row.items()}
                for row in csv.DictReader(handle)]


# Budget fields may change between a run and its resume ("train longer"); nothing else may.
RESUMABLE_FIELDS = ("total_env_steps", "max_wall_clock_s", "stop_after_target_evals", "record_eval")


def _unhashed(config: HLTrainConfig) -> tuple[str, ...]:
    """The fields a resume may change: the budget, and the actor/learner fields of a sequential run
    (which they do not touch, and which runs started before they existed lack)."""
    return RESUMABLE_FIELDS + (CONCURRENT_FIELDS if config.mode == "sequential" else ())


def run_hash(config: HLTrainConfig) -> str:
    """The hash a resumed run must match: the config without its budget fields."""
    return encoder.config_hash({k: v for k, v in config_lib.describe(config).items() if k not in _unhashed(config)})


def _check_run(run: Path, config: HLTrainConfig) -> None:
    meta_path = run / "config.json"
    if not meta_path.exists():
        return
    saved = read_json(meta_path, {"config": dict, "config_hash": str}, fix=RESUME_FIX)
    if saved.get("config_hash") != run_hash(config):
        old, new = saved.get("config", {}), _json(config_lib.describe(config))
        both_sequential = old.get("mode", "sequential") == config.mode == "sequential"
        unhashed = RESUMABLE_FIELDS + (CONCURRENT_FIELDS if both_sequential else ())
        old, new = ({k: v for k, v in d.items() if k not in unhashed} for d in (old, new))
        diff = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
        raise ConfigError(f"run {run} was started with another configuration (fields {', '.join(diff)} differ); "
                          "resume with the same settings, pass --fresh to start over, or use another run name")


# ---------------------------------------------------------------------- the run's state


@dataclasses.dataclass
class Counters:
    """What a checkpoint's ``state.json`` holds besides the two rng states (field order: the file's)."""

    env_steps: int
    updates: int
    episodes: int
    wall_clock_s: float  # of all sessions of the run, up to the checkpoint
    next_eval: int  # env steps at which the next episode end evaluates
    next_checkpoint: int
    best_success: float  # the best evaluation's success rate (-1 before the first)
    best_env_steps: int | None
    target_streak: int  # consecutive evaluations at the success target
    first_target: dict[str, Any] | None  # when the target was first reached
    recent_returns: list[float]  # of the last 20 training episodes
    recent_successes: list[bool]
    evaluations: int
    done: bool
    stop_reason: str | None

    @classmethod
    def start(cls, config: HLTrainConfig) -> "Counters":
        """The counters of a run that has not taken a step."""
        return cls(env_steps=0, updates=0, episodes=0, wall_clock_s=0.0, next_eval=config.eval_every,
                   next_checkpoint=config.checkpoint_every, best_success=-1.0, best_env_steps=None, target_streak=0,
                   first_target=None, recent_returns=[], recent_successes=[], evaluations=0, done=False,
                   stop_reason=None)


RNG_KEYS = ("rng", "extractor_rng")  # state.json's keys beside the counters: the batch and augmentation rngs


@dataclasses.dataclass(frozen=True)
class Trunk:
    """The frozen image trunk a run uses: weights, where they came from, their digest, the run's copy."""

    params: Any
    info: dict[str, Any]
    digest: str
    path: Path


@dataclasses.dataclass
class Run:
    """One training run in memory: what it learns from, the learner, its counters and progress rows."""

    config: HLTrainConfig
    folder: Path
    trunk: Trunk
    extractor: encoder.FeatureExtractor
    demos: buffers.FeatureBuffer
    demo_info: dict[str, Any]
    env: Any
    agent: RLPDAgent
    online: buffers.FeatureBuffer
    rng: np.random.Generator  # draws the training batches
    act_key: Any  # the acting key, folded with the env step
    counters: Counters
    rows: list[dict]  # progress.csv so far
    wall_before: float  # wall clock of the run's earlier sessions
    started: float  # time.perf_counter() when this session started
    bar: Any  # the tqdm progress bar
    best_agent: RLPDAgent | None = None  # the best evaluated agent since the last checkpoint (immutable)
    last_info: dict[str, float] = dataclasses.field(default_factory=dict)  # the latest update's losses

    @property
    def saved(self) -> Path:
        return self.folder / CHECKPOINT_DIR

    def wall(self) -> float:
        """Wall-clock seconds of the whole run so far, earlier sessions included."""
        return self.wall_before + time.perf_counter() - self.started


# ---------------------------------------------------------------------- the loop


def train(config: HLTrainConfig | None = None, **options: Any) -> dict[str, Any]:
    """Train (or resume) the HL policy; returns the run summary (also ``summary.json``).

    One process per run: the run's lock (``runlock``) is held throughout; a second process on
    the same run is refused at once. The options are those of :func:`_train`.
    """
    config = config or HLTrainConfig.for_scale()
    _check_mode(config, options.get("env"))
    folder = paths.run_dir(config.run_name, make=False)  # not made yet: bad input writes nothing
    if runlock.lock_path(folder).exists():
        with runlock.hold(folder):  # another process training this run: refused first
            pass
    if options.get("fresh") or not (folder / "config.json").exists():
        trunk = None if options.get("allow_random_trunk") else options.get("trunk_path")  # tests: a random one
        _check_sources(options.get("encoder_weights"), trunk, options.get("demo_path"))
    with runlock.hold(paths.run_dir(config.run_name)):
        return _train(config, **options)


def _check_mode(config: HLTrainConfig, env) -> None:
    """Settings this training loop cannot run, refused first."""
    if config.mode == "actor_learner" and env is not None:
        raise ConfigError("train(env=...) replaces the training env of mode='sequential'; mode='actor_learner' "
                          "builds its env in the actor process from HLTrainConfig.env and controller")
    if config.agent.end_to_end:
        raise ConfigError("HLTrainConfig.agent.end_to_end=True is the GPU path (images in every update); the "
                          "training loop here caches trunk features: use end_to_end=False")


def _check_sources(encoder_weights, trunk_path, demo_path) -> None:
    """The trunk and demo sources a new run is given exist, checked before its folder and lock are made
    (a started run has its own copies of both)."""
    for what, value in (("encoder weights", encoder_weights), ("trunk", trunk_path)):
        if value is not None and not Path(value).is_file():
            raise FileNotFoundError(f"the {what} {value} do not exist (a file is needed); nothing was written")
    from paper_repro.demos import selection

    try:
        selection.check_folders(demo_path)
    except selection.DemoSelectionError as error:
        raise DemoError(str(error)) from None


def _train(config: HLTrainConfig, *, encoder_weights: str | Path | None = None,
           demo_path: str | Path | None = None, fresh: bool = False, progress: bool = True,
           ship: bool | None = None, allow_random_trunk: bool = False, env=None,
           trunk_path: str | Path | None = None) -> dict[str, Any]:
    """The training loop of :func:`train`, under the run's lock.

    ``ship`` (default: at paper scale): once the run has finished, its checkpoint's best policy
    and trunk replace ``data/checkpoints/hl_rlpd/`` in one atomic swap; nothing is shipped
    while it trains. ``allow_random_trunk`` lets tests run without a
    pretrained trunk. ``env`` replaces the training env (tests). ``trunk_path``: the pretrained trunk
    to start from instead of ``make pretrain-encoder``'s (the randomised scenes' own).
    """
    ship = (not config_lib.is_smoke()) if ship is None else ship
    _check_mode(config, env)
    folder = paths.run_dir(config.run_name)
    if fresh:
        shutil.rmtree(folder)
        folder = paths.run_dir(config.run_name)
    _check_run(folder, config)
    started = time.perf_counter()
    started_run = (folder / "config.json").exists()  # written once trunk and demos are in place
    trunk = _trunk(folder, config, encoder_weights, allow_random_trunk, started_run, trunk_path)
    extractor = encoder.FeatureExtractor(config.agent.trunk, trunk.params, views=config.agent.augment_views,
                                         pad=config.agent.drq_pad, seed=config.seed)
    demos, demo_info = _demos(folder, config, extractor, demo_path, started_run, progress)
    if not (folder / "config.json").exists():
        _write_json(folder / "config.json", {"config": _json(config_lib.describe(config)),
                                             "config_hash": run_hash(config), "trunk": trunk.info,
                                             "demos": demo_info})
    concurrent = config.mode == "actor_learner"
    own_env = env is None and not concurrent  # the actor process makes its own env
    env = evaluation.make_env(controller=config.controller, env_config=config.env) if own_env else env
    run = _start(config, folder, trunk, extractor, demos, demo_info, env, started, progress)
    reason = _stop_reason(run)  # a finished run given a bigger budget continues
    try:
        if concurrent and reason is None:
            reason = _learn_concurrently(run)
        while reason is None:
            _episode(run)
            reason = _evaluate_and_save(run)
    finally:
        run.bar.close()
        if own_env:
            env.close()
    if ship:
        from paper_repro.agents.high_level import ship as ship_lib

        ship_lib.ship(folder)
    return _finish(run, reason, ship)


# ---------------------------------------------------------------------- the steps of a run


def _trunk(folder: Path, config: HLTrainConfig, encoder_weights: str | Path | None, allow_random_trunk: bool,
           started_run: bool, trunk_path: str | Path | None = None) -> Trunk:
    """The frozen trunk: the run's own copy once it exists, so a resume uses the same weights."""
    trunk_config, path = config.agent.trunk, folder / encoder.ENCODER_FILE
    if started_run and path.exists():
        params, meta = encoder.load_trunk(path, trunk_config)
        info = meta.get("trunk_source", {})
        if encoder_weights and info.get("path") != str(encoder_weights):
            raise ConfigError(f"run {folder} was started with the trunk {info}; --encoder-weights {encoder_weights} "
                              "would change it: pass --fresh to start over with it")
    else:
        params, info = encoder.resolve_trunk(trunk_config, encoder_weights, allow_random_trunk, seed=config.seed,
                                             trunk_path=trunk_path)
        encoder.save_trunk(path, params, trunk_config, trunk_source=info, source=info.get("source"))
        params, _ = encoder.load_trunk(path, trunk_config)  # float16 round trip, as shipped
    return Trunk(params, info, encoder.weights_digest(params), path)


def _demos(folder: Path, config: HLTrainConfig, extractor: encoder.FeatureExtractor,
           demo_path: str | Path | None, started_run: bool, progress: bool) -> tuple[buffers.FeatureBuffer, dict]:
    """The demonstrations through the trunk once: the run's cached features once they exist."""
    demo_dir, views = folder / "demo_buffer", config.agent.augment_views
    if started_run and (demo_dir / "buffer.json").exists():
        demos = buffers.FeatureBuffer.load(demo_dir, "demo buffer")
        demo_info = read_json(folder / "config.json", fix=RESUME_FIX).get("demos", {})
        from paper_repro.demos import selection

        selection.check_same(demo_info, demo_path, folder)
    else:
        episodes, demo_info = load_demos(demo_path)
        check_demo_frame(demo_info, config.env.subgoal_reference)
        demos = demo_buffer(episodes, extractor, views, config.demo_batch, progress)
        demos.save(demo_dir)
    if demos.feature_shapes != extractor.shapes or demos.views != views:
        raise buffers.BufferError(f"{demo_dir} holds features {demos.feature_shapes} x {demos.views} views; this "
                                  f"trunk makes {extractor.shapes} x {views}: start over with --fresh")
    return demos, demo_info


def _start(config: HLTrainConfig, folder: Path, trunk: Trunk, extractor: encoder.FeatureExtractor,
           demos: buffers.FeatureBuffer, demo_info: dict, env, started: float, progress: bool) -> Run:
    """A new agent, or the last checkpoint's agent, buffer, counters and rng states (verified)."""
    from tqdm import tqdm

    shapes = extractor.shapes
    example = {"camera": np.zeros(shapes["camera"], np.float16), "sonar": np.zeros(shapes["sonar"], np.float16),
               "state": np.zeros(21, np.float32)}
    agent = RLPDAgent.create(config.agent, example, action_dim=4, seed=config.seed)
    rng = np.random.default_rng(config.seed)
    saved = folder / CHECKPOINT_DIR
    if load_checkpoint(folder) is not None:
        counters, rng_states = read_state(saved / STATE_FILE)
        agent = checkpoint.load_agent(saved / checkpoint.AGENT_FILE, agent, shapes)
        online = buffers.FeatureBuffer.load(saved / "online_buffer", "online buffer", config.buffer_capacity)
        rng.bit_generator.state = rng_states["rng"]
        extractor.rng.bit_generator.state = rng_states["extractor_rng"]
    else:
        counters = Counters.start(config)
        online = buffers.FeatureBuffer(config.buffer_capacity, shapes, config.agent.augment_views,
                                       name="online buffer")
    rows = _read_progress(saved / PROGRESS_FILE, counters.env_steps)  # rows after the checkpoint come again
    _write_progress(folder / PROGRESS_FILE, rows)
    bar = tqdm(total=config.total_env_steps, initial=min(counters.env_steps, config.total_env_steps),
               desc="train HL (RLPD)", unit="step", disable=not progress, mininterval=5.0)
    return Run(config, folder, trunk, extractor, demos, demo_info, env, agent, online, rng,
               act_key=jax.random.PRNGKey(config.seed + 7), counters=counters, rows=rows,
               wall_before=float(counters.wall_clock_s), started=started, bar=bar)


def read_state(path: Path) -> tuple[Counters, dict[str, Any]]:
    """A checkpoint's counters and rng states (the manifest has verified the file)."""
    saved = json.loads(path.read_text())
    names = {field.name for field in dataclasses.fields(Counters)}
    if set(saved) != names | set(RNG_KEYS):
        raise checkpoint.CheckpointError(f"{path} holds the keys {sorted(saved)}, not a checkpoint's counters "
                                         f"{sorted(names | set(RNG_KEYS))}; {RESUME_FIX}")
    return Counters(**{k: v for k, v in saved.items() if k in names}), {k: saved[k] for k in RNG_KEYS}


def _stop_reason(run: Run) -> str | None:
    """Why the run stops now (a budget or the success target), or None to go on."""
    config, counters = run.config, run.counters
    if counters.env_steps >= config.total_env_steps:
        return "total_env_steps"
    if run.wall() >= config.max_wall_clock_s:
        return "max_wall_clock_s"
    if config.stop_after_target_evals and counters.target_streak >= config.stop_after_target_evals:
        return "target_reached"
    return None


def _episode(run: Run) -> None:
    """One training episode: act, store each transition, and update once enough online data exists."""
    config, counters, env = run.config, run.counters, run.env
    low, high = env.action_space.low, env.action_space.high
    batch_rows = config.agent.utd * config.agent.batch_size
    obs, info = env.reset(seed=int(config.seed * 1_000_003 + counters.episodes))
    features = features_of(run.extractor, obs)
    episode_return, done = 0.0, False
    while not done:
        key = jax.random.fold_in(run.act_key, counters.env_steps)
        action = np.asarray(run.agent.sample_actions(acting_batch(features), key))[0]
        obs, reward, terminated, truncated, info = env.step(policy_lib.to_env_action(action, low, high))
        next_features = features_of(run.extractor, obs)
        run.online.add(features, action, reward, terminated, next_features)
        features = next_features
        episode_return += reward
        done = terminated or truncated
        counters.env_steps += 1
        if len(run.online) >= config.learning_starts:
            run.agent, update_info = run.agent.update(buffers.symmetric_batch(run.demos, run.online, run.rng,
                                                                               batch_rows))
            counters.updates += 1
            if counters.updates % 50 == 1 or done:
                run.last_info = {k: float(v) for k, v in update_info.items()}
        run.bar.update(1)
    counters.episodes += 1
    counters.recent_returns = (counters.recent_returns + [episode_return])[-20:]
    counters.recent_successes = (counters.recent_successes + [bool(info["is_success"])])[-20:]
    run.bar.set_postfix(updates=counters.updates, ep_return=f"{episode_return:.1f}",
                        best=f"{max(counters.best_success, 0):.2f}")


def _learn_concurrently(run: Run) -> str:
    """``mode="actor_learner"``: update while the actor process steps; returns why the run stopped.

    Messages are handled in the order the actor sent them, so at an episode end the online
    buffer holds exactly the transitions up to it: evaluations (the actor's) are recorded and
    checkpoints saved there, as the sequential trainer does. Between messages the learner
    updates while the UTD bound allows (``actor_learner.allowed_updates``) and otherwise waits
    for the next message, pushing its policy first if the actor has not seen the latest."""
    from paper_repro.agents.high_level import actor_learner as al

    config, counters = run.config, run.counters
    batch_rows = config.agent.utd * config.agent.batch_size
    start = al.ActorStart(config, str(run.trunk.path), run.extractor.rng.bit_generator.state, jax.device_get(run.agent),
                          counters.updates, counters.env_steps, counters.episodes, counters.evaluations,
                          counters.next_eval, os.getpid())
    pushed, info = counters.updates, None
    with al.ActorProcess(start) as actor:
        while True:
            may_update = (len(run.online) >= config.learning_starts
                          and counters.updates < al.allowed_updates(config, counters.env_steps))
            if not may_update and pushed != counters.updates:
                actor.push(counters.updates, run.agent)  # before waiting: the actor may be waiting for it
                pushed = counters.updates
            message = actor.receive(wait=not may_update)
            if message is not None and message[0] == "step":
                run.online.add(*message[1:])
                counters.env_steps += 1
                run.bar.update(1)
            elif message is not None:  # an episode end
                if info is not None:
                    run.last_info = {k: float(v) for k, v in info.items()}
                reason = _episode_end(run, actor, message[1])
                if reason is not None:
                    return reason
            else:
                run.agent, info = run.agent.update(buffers.symmetric_batch(run.demos, run.online, run.rng,
                                                                           batch_rows))
                counters.updates += 1
                if counters.updates % 50 == 1:
                    run.last_info = {k: float(v) for k, v in info.items()}
                if counters.updates - pushed >= config.param_push_interval:
                    actor.push(counters.updates, run.agent)
                    pushed = counters.updates


def _episode_end(run: Run, actor, end) -> str | None:
    """The actor's episode end (``actor_learner.EpisodeEnd``): counters, its evaluation, a checkpoint when due."""
    counters = run.counters
    if end.env_steps != counters.env_steps or end.episodes != counters.episodes + 1:
        raise RuntimeError(f"the actor ended episode {end.episodes} at env step {end.env_steps}; the learner has "
                           f"{counters.episodes} episodes and {counters.env_steps} steps (a lost message)")
    counters.episodes = end.episodes
    counters.recent_returns = (counters.recent_returns + [end.episode_return])[-20:]
    counters.recent_successes = (counters.recent_successes + [end.success])[-20:]
    run.extractor.rng.bit_generator.state = end.extractor_rng  # the actor's, for the checkpoint
    run.bar.set_postfix(updates=counters.updates, ep_return=f"{end.episode_return:.1f}",
                        best=f"{max(counters.best_success, 0):.2f}")

    from paper_repro.agents.high_level.actor_learner import with_policy

    evaluations = [end.evaluation] if end.evaluation is not None else []
    if bool(evaluations) != (counters.env_steps >= counters.next_eval):
        raise RuntimeError(f"the actor's evaluations ({counters.evaluations} + {len(evaluations)}) disagree with the "
                           f"learner's schedule (next at {counters.next_eval} env steps, now {counters.env_steps})")

    def evaluate(run: Run) -> None:  # the actor's evaluation when due (the same rule), else a final one
        done = evaluations.pop() if evaluations else actor.final_evaluation(run.agent)
        _record_evaluation(run, done.records, with_policy(run.agent, done.policy))

    return _evaluate_and_save(run, evaluate)


def _evaluate_and_save(run: Run, evaluate: Callable[[Run], None] | None = None) -> str | None:
    """At an episode end: evaluate and checkpoint when due; returns why the run stops (None: go on).

    ``evaluate`` (default :func:`_evaluate`) evaluates the policy and records it."""
    config, counters = run.config, run.counters
    evaluate = evaluate or _evaluate
    if counters.env_steps >= counters.next_eval:
        counters.next_eval = (counters.env_steps // config.eval_every + 1) * config.eval_every
        evaluate(run)
    reason = _stop_reason(run)
    if reason is not None or counters.env_steps >= counters.next_checkpoint:
        counters.next_checkpoint = (counters.env_steps // config.checkpoint_every + 1) * config.checkpoint_every
        if reason is not None and counters.evaluations == 0:
            evaluate(run)
        counters.done, counters.stop_reason = reason is not None, reason
        _save_checkpoint(run)
    return reason


def _evaluate(run: Run) -> None:
    """Evaluate the deterministic policy on the seen areas; append a progress row; track the best."""
    config, counters = run.config, run.counters
    pol = policy_lib.HLPolicy(config.agent, run.extractor, checkpoint.policy_arrays(run.agent),
                              metadata={"subgoal_reference": config.env.subgoal_reference})
    record = acting.evaluation_recorder(run.env.scenario, counters.evaluations) if config.record_eval else None
    records = evaluation.evaluate(pol, config.env.goal_areas, config.eval_episodes_per_area, config.eval_seed,
                                  env=run.env, env_config=config.env, record=record, progress=False)
    _record_evaluation(run, records, run.agent)


def _record_evaluation(run: Run, records: list, evaluated: RLPDAgent) -> None:
    """An evaluation's progress row and the best-so-far bookkeeping (``evaluated``: the agent whose policy ran)."""
    config, counters = run.config, run.counters
    counters.evaluations += 1
    rate = evaluation.success_rate(records)
    row = _progress_row(run, records, rate)
    run.rows.append(row)
    _write_progress(run.folder / PROGRESS_FILE, run.rows)
    if rate >= counters.best_success:  # kept for the next checkpoint, never shipped from here
        counters.best_success, counters.best_env_steps = rate, counters.env_steps
        run.best_agent = evaluated
    if rate >= config.success_target:
        counters.target_streak += 1
        if counters.first_target is None:
            counters.first_target = {"env_steps": counters.env_steps, "wall_clock_s": round(run.wall(), 1),
                                     "updates": counters.updates, "success_rate": rate}
    else:
        counters.target_streak = 0
    run.bar.write(f"eval @ {counters.env_steps} steps, {run.wall() / 60:.1f} min: success {rate:.2f} "
                  f"({row['eval_successes']}/{len(records)}), collisions {row['eval_collisions']}")


def _progress_row(run: Run, records: list, rate: float) -> dict[str, Any]:
    """One progress.csv row: counters, the evaluation, recent training episodes and the latest losses."""
    counters = run.counters
    return {"env_steps": counters.env_steps, "wall_clock_s": round(run.wall(), 2), "updates": counters.updates,
            "episodes": counters.episodes, "eval_success_rate": rate,
            "eval_successes": sum(r.success for r in records), "eval_episodes": len(records),
            "eval_return_mean": float(np.mean([r.episode_return for r in records])),
            "eval_collisions": sum(r.collision for r in records),
            "train_return_mean": float(np.mean(counters.recent_returns)) if counters.recent_returns else "",
            "train_success_rate": float(np.mean(counters.recent_successes)) if counters.recent_successes else "",
            **{k: run.last_info.get(k, "") for k in ("critic_loss", "q", "actor_loss", "entropy", "temperature")}}


def _save_checkpoint(run: Run) -> None:
    """Agent, buffer, best policy, progress and counters as one folder, swapped in by one rename."""
    counters, saved = run.counters, run.saved
    counters.wall_clock_s = run.wall()
    state = {**dataclasses.asdict(counters), "rng": run.rng.bit_generator.state,
             "extractor_rng": run.extractor.rng.bit_generator.state}
    shapes = run.extractor.shapes
    with manifest.staged(saved, counters.env_steps, best_success=counters.best_success) as folder:
        checkpoint.save_agent(folder / checkpoint.AGENT_FILE, run.agent, shapes, env_steps=counters.env_steps)
        manifest.carry(saved, folder, "online_buffer")  # unchanged chunks: links, not copies
        run.online.save(folder / "online_buffer")
        if run.best_agent is not None:
            checkpoint.save_policy(folder / checkpoint.POLICY_FILE, run.best_agent, shapes,
                                   env_steps=counters.best_env_steps, eval_success_rate=counters.best_success,
                                   trunk=run.trunk.info, demos=run.demo_info, trunk_weights_sha=run.trunk.digest,
                                   subgoal_reference=run.config.env.subgoal_reference)
        else:
            manifest.carry(saved, folder, checkpoint.POLICY_FILE)
        manifest.link_or_copy(run.trunk.path, folder / encoder.ENCODER_FILE)
        _write_progress(folder / PROGRESS_FILE, run.rows)
        _write_json(folder / STATE_FILE, state)
    run.best_agent = None


def _finish(run: Run, reason: str | None, shipped: bool) -> dict[str, Any]:
    """The run's summary, also written to ``summary.json``."""
    counters = run.counters
    summary = {
        "run": str(run.folder), "stop_reason": reason, "env_steps": counters.env_steps, "updates": counters.updates,
        "episodes": counters.episodes, "wall_clock_s": round(float(counters.wall_clock_s), 1),
        "env_steps_per_s": counters.env_steps / max(float(counters.wall_clock_s), 1e-9),
        "best_eval_success_rate": counters.best_success, "best_env_steps": counters.best_env_steps,
        "first_target": counters.first_target, "success_target": run.config.success_target,
        "evaluations": counters.evaluations, "trunk": run.trunk.info, "demos": run.demo_info,
        "shipped": str(policy_lib.output_dir()) if shipped else None, "mode": run.config.mode,
    }
    _write_json(run.folder / "summary.json", summary)
    return summary


def main(fresh: bool = False, encoder_weights: str | None = None, demos: str | None = None,
         record: bool = False, max_minutes: float | None = None, mode: str | None = None,
         run_name: str | None = None, no_ship: bool = False, smoothness: float | None = None) -> None:
    """``train-hl`` command."""
    overrides: dict[str, Any] = {"record_eval": record}
    if max_minutes is not None:
        overrides["max_wall_clock_s"] = 60.0 * max_minutes
    overrides.update({k: v for k, v in (("mode", mode), ("run_name", run_name)) if v is not None})
    config = HLTrainConfig.for_scale(**overrides)
    if smoothness is not None:
        config = dataclasses.replace(config, agent=dataclasses.replace(config.agent, smoothness=smoothness))
    try:
        summary = train(config, encoder_weights=encoder_weights, demo_path=demos,
                        fresh=fresh, ship=False if no_ship else None)
    except (DemoError, FileNotFoundError, encoder.EncoderError, checkpoint.CheckpointError,
            buffers.BufferError) as error:
        raise SystemExit(f"train-hl: {error}") from None
    first = summary["first_target"]
    reached = (f"reached {summary['success_target']:.0%} at {first['env_steps']} env steps, "
               f"{first['wall_clock_s'] / 60:.1f} min" if first else f"did not reach {summary['success_target']:.0%}")
    print(f"HL training ({summary['mode']}) stopped ({summary['stop_reason']}) after {summary['env_steps']} env steps, "
          f"{summary['updates']} updates, {summary['wall_clock_s'] / 60:.1f} min; best evaluation success "
          f"{summary['best_eval_success_rate']:.2f}; {reached}. Run: {summary['run']}")
