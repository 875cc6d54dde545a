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
"""

from __future__ import annotations

import csv
import json
import shutil
import time
from pathlib import Path
from typing import Any

import jax
import numpy as np

from paper_repro import atomic, manifest, paths, runlock
from paper_repro import config as config_lib
from paper_repro.agents.high_level import buffers, checkpoint, encoder
from paper_repro.agents.high_level import evaluate as evaluation
from paper_repro.agents.high_level import policy as policy_lib
from paper_repro.agents.high_level.checkpoint import CHECKPOINT_DIR, RESUME_FIX, load_checkpoint
from paper_repro.agents.high_level.rlpd import RLPDAgent
from paper_repro.config import ConfigError, HLTrainConfig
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

    ``demo_path``: ``expert`` (default), ``human``, ``mixed`` or a dataset folder
    (``paper_repro.demos.selection``)."""
    from paper_repro.demos import selection

    try:
        return selection.load(demo_path)
    except selection.DemoSelectionError as error:
        raise DemoError(str(error)) from None


def _features_of(extractor: encoder.FeatureExtractor, obs: dict) -> dict:
    feats = extractor({"camera": obs["camera"][None], "sonar": obs["sonar"][None]})
    return {"camera": feats["camera"][0], "sonar": feats["sonar"][0], "state": np.asarray(obs["state"], np.float32)}


def _acting_batch(features: dict) -> dict:
    return {"camera": features["camera"][None, 0], "sonar": features["sonar"][None, 0], "state": features["state"][None]}


class _Recorder:
    """Adapts report.recording.EpisodeRecording to evaluate()'s ``log_step(obs, info)``."""

    def __init__(self, name: str, scenario):
        from paper_repro.report.recording import EpisodeRecording

        self.recording = EpisodeRecording(name, scenario)
        self.t = 0.0

    def log_step(self, obs: dict, info: dict) -> None:
        self.recording.log_step(self.t, info["pose"], camera=obs["camera"], sonar=obs["sonar"], goal=info["goal"],
                                scalars={"distance": info["distance"]})
        self.t += 0.5

    def close(self):
        return self.recording.close()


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


def run_hash(config: HLTrainConfig) -> str:
    """The hash a resumed run must match: the config without its budget fields."""
    return encoder.config_hash({k: v for k, v in config_lib.describe(config).items() if k not in RESUMABLE_FIELDS})


def _check_run(run: Path, config: HLTrainConfig) -> None:
    meta_path = run / "config.json"
    if not meta_path.exists():
        return
    saved = read_json(meta_path, {"config": dict, "config_hash": str}, fix=RESUME_FIX)
    if saved.get("config_hash") != run_hash(config):
        old, new = saved.get("config", {}), _json(config_lib.describe(config))
        old, new = ({k: v for k, v in d.items() if k not in RESUMABLE_FIELDS} for d in (old, new))
        diff = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
        raise ConfigError(f"run {run} was started with another configuration (fields {', '.join(diff)} differ); "
                          "resume with the same settings, pass --fresh to start over, or use another run name")


# ---------------------------------------------------------------------- the loop


def train(config: HLTrainConfig | None = None, **options: Any) -> dict[str, Any]:
    """Train (or resume) the HL policy; returns the run summary (also ``summary.json``).

    One process per run: the run's lock (``runlock``) is held throughout; a second process on
    the same run is refused at once. The options are those of :func:`_train`.
    """
    config = config or HLTrainConfig.for_scale()
    with runlock.hold(paths.run_dir(config.run_name)):
        return _train(config, **options)


def _train(config: HLTrainConfig, *, encoder_weights: str | Path | None = None,
           demo_path: str | Path | None = None, fresh: bool = False, progress: bool = True,
           ship: bool | None = None, allow_random_trunk: bool = False, env=None) -> dict[str, Any]:
    """The training loop of :func:`train`, under the run's lock.

    ``ship`` (default: at paper scale): once the run has finished, its checkpoint's best policy
    and trunk replace ``data/checkpoints/hl_rlpd/`` in one atomic swap; nothing is shipped
    while it trains. ``allow_random_trunk`` lets tests run without a
    pretrained trunk. ``env`` replaces the training env (tests).
    """
    from tqdm import tqdm

    ship = (not config_lib.is_smoke()) if ship is None else ship
    agent_cfg = config.agent
    if agent_cfg.end_to_end:
        raise ConfigError("HLTrainConfig.agent.end_to_end=True is the GPU path (images in every update); the "
                          "training loop here caches trunk features: use end_to_end=False")
    run = paths.run_dir(config.run_name)
    if fresh:
        shutil.rmtree(run)
        run = paths.run_dir(config.run_name)
    _check_run(run, config)
    started = time.perf_counter()

    # The frozen trunk: the run's own copy once it exists, so a resume uses the same weights.
    run_encoder = run / encoder.ENCODER_FILE
    started_run = (run / "config.json").exists()  # written once trunk and demos are in place
    if started_run and run_encoder.exists():
        trunk_params, trunk_meta = encoder.load_trunk(run_encoder, agent_cfg.trunk)
        trunk_info = trunk_meta.get("trunk_source", {})
        if encoder_weights and trunk_info.get("path") != str(encoder_weights):
            raise ConfigError(f"run {run} was started with the trunk {trunk_info}; --encoder-weights {encoder_weights} "
                              "would change it: pass --fresh to start over with it")
    else:
        trunk_params, trunk_info = encoder.resolve_trunk(agent_cfg.trunk, encoder_weights, allow_random_trunk,
                                                         seed=config.seed)
        encoder.save_trunk(run_encoder, trunk_params, agent_cfg.trunk, trunk_source=trunk_info,
                           source=trunk_info.get("source"))
        trunk_params, _ = encoder.load_trunk(run_encoder, agent_cfg.trunk)  # float16 round trip, as shipped
    trunk_digest = encoder.weights_digest(trunk_params)
    extractor = encoder.FeatureExtractor(agent_cfg.trunk, trunk_params, views=agent_cfg.augment_views,
                                         pad=agent_cfg.drq_pad, seed=config.seed)
    shapes = extractor.shapes

    # Demonstrations, through the trunk once.
    demo_dir = run / "demo_buffer"
    if started_run and (demo_dir / "buffer.json").exists():
        demos = buffers.FeatureBuffer.load(demo_dir, "demo buffer")
        demo_info = read_json(run / "config.json", fix=RESUME_FIX).get("demos", {})
        from paper_repro.demos import selection

        selection.check_same(demo_info, demo_path, run)
    else:
        episodes, demo_info = load_demos(demo_path)
        demos = demo_buffer(episodes, extractor, agent_cfg.augment_views, config.demo_batch, progress)
        demos.save(demo_dir)
        del episodes
    if demos.feature_shapes != shapes or demos.views != agent_cfg.augment_views:
        raise buffers.BufferError(f"{demo_dir} holds features {demos.feature_shapes} x {demos.views} views; this "
                                  f"trunk makes {shapes} x {agent_cfg.augment_views}: start over with --fresh")
    if not (run / "config.json").exists():
        _write_json(run / "config.json", {"config": _json(config_lib.describe(config)),
                                          "config_hash": run_hash(config), "trunk": trunk_info,
                                          "demos": demo_info})

    own_env = env is None
    env = env or evaluation.make_env(controller=config.controller, env_config=config.env)
    low, high = env.action_space.low, env.action_space.high
    example = {"camera": np.zeros(shapes["camera"], np.float16), "sonar": np.zeros(shapes["sonar"], np.float16),
               "state": np.zeros(21, np.float32)}
    agent = RLPDAgent.create(agent_cfg, example, action_dim=4, seed=config.seed)
    rng = np.random.default_rng(config.seed)
    saved = run / CHECKPOINT_DIR
    best = {"agent": None}  # the best evaluated agent since the last checkpoint (immutable: a reference)
    if load_checkpoint(run) is not None:
        state = json.loads((saved / STATE_FILE).read_text())
        agent = checkpoint.load_agent(saved / checkpoint.AGENT_FILE, agent, shapes)
        online = buffers.FeatureBuffer.load(saved / "online_buffer", "online buffer", config.buffer_capacity)
        rng.bit_generator.state = state["rng"]
        extractor.rng.bit_generator.state = state["extractor_rng"]
    else:
        state = {"env_steps": 0, "updates": 0, "episodes": 0, "wall_clock_s": 0.0, "next_eval": config.eval_every,
                 "next_checkpoint": config.checkpoint_every, "best_success": -1.0, "best_env_steps": None,
                 "target_streak": 0, "first_target": None, "recent_returns": [], "recent_successes": [],
                 "evaluations": 0, "done": False, "stop_reason": None}
        online = buffers.FeatureBuffer(config.buffer_capacity, shapes, agent_cfg.augment_views, name="online buffer")
    rows = _read_progress(saved / PROGRESS_FILE, state["env_steps"])  # rows after the checkpoint come again
    _write_progress(run / PROGRESS_FILE, rows)
    wall_before = float(state["wall_clock_s"])
    act_key = jax.random.PRNGKey(config.seed + 7)
    batch_rows = agent_cfg.utd * agent_cfg.batch_size
    last_info: dict[str, float] = {}
    bar = tqdm(total=config.total_env_steps, initial=min(state["env_steps"], config.total_env_steps),
               desc="train HL (RLPD)", unit="step", disable=not progress, mininterval=5.0)

    def wall() -> float:
        return wall_before + time.perf_counter() - started

    def stop_reason() -> str | None:
        if state["env_steps"] >= config.total_env_steps:
            return "total_env_steps"
        if wall() >= config.max_wall_clock_s:
            return "max_wall_clock_s"
        if config.stop_after_target_evals and state["target_streak"] >= config.stop_after_target_evals:
            return "target_reached"
        return None

    def run_evaluation() -> None:
        pol = policy_lib.HLPolicy(agent_cfg, extractor, checkpoint.policy_arrays(agent))
        record = None
        if config.record_eval:
            index = state["evaluations"]
            record = lambda area, i: _Recorder(f"hl_train_eval{index:03d}_{area}", env.scenario) if i == 0 else None  # noqa: E731
        records = evaluation.evaluate(pol, config.env.goal_areas, config.eval_episodes_per_area, config.eval_seed,
                                      env=env, env_config=config.env, record=record, progress=False)
        state["evaluations"] += 1
        rate = evaluation.success_rate(records)
        row = {"env_steps": state["env_steps"], "wall_clock_s": round(wall(), 2), "updates": state["updates"],
               "episodes": state["episodes"], "eval_success_rate": rate,
               "eval_successes": sum(r.success for r in records), "eval_episodes": len(records),
               "eval_return_mean": float(np.mean([r.episode_return for r in records])),
               "eval_collisions": sum(r.collision for r in records),
               "train_return_mean": float(np.mean(state["recent_returns"])) if state["recent_returns"] else "",
               "train_success_rate": float(np.mean(state["recent_successes"])) if state["recent_successes"] else "",
               **{k: last_info.get(k, "") for k in ("critic_loss", "q", "actor_loss", "entropy", "temperature")}}
        rows.append(row)
        _write_progress(run / PROGRESS_FILE, rows)
        if rate >= state["best_success"]:  # kept for the next checkpoint, never shipped from here
            state["best_success"], state["best_env_steps"] = rate, state["env_steps"]
            best["agent"] = agent
        if rate >= config.success_target:
            state["target_streak"] += 1
            if state["first_target"] is None:
                state["first_target"] = {"env_steps": state["env_steps"], "wall_clock_s": round(wall(), 1),
                                         "updates": state["updates"], "success_rate": rate}
        else:
            state["target_streak"] = 0
        bar.write(f"eval @ {state['env_steps']} steps, {wall() / 60:.1f} min: success {rate:.2f} "
                  f"({row['eval_successes']}/{len(records)}), collisions {row['eval_collisions']}")

    def save_checkpoint() -> None:
        """Agent, buffer, best policy, progress and counters as one folder, swapped in by one rename."""
        state["wall_clock_s"] = wall()
        state["rng"] = rng.bit_generator.state
        state["extractor_rng"] = extractor.rng.bit_generator.state
        with manifest.staged(saved, state["env_steps"], best_success=state["best_success"]) as folder:
            checkpoint.save_agent(folder / checkpoint.AGENT_FILE, agent, shapes, env_steps=state["env_steps"])
            manifest.carry(saved, folder, "online_buffer")  # unchanged chunks: links, not copies
            online.save(folder / "online_buffer")
            if best["agent"] is not None:
                checkpoint.save_policy(folder / checkpoint.POLICY_FILE, best["agent"], shapes,
                                       env_steps=state["best_env_steps"], eval_success_rate=state["best_success"],
                                       trunk=trunk_info, demos=demo_info, trunk_weights_sha=trunk_digest)
            else:
                manifest.carry(saved, folder, checkpoint.POLICY_FILE)
            manifest.link_or_copy(run_encoder, folder / encoder.ENCODER_FILE)
            _write_progress(folder / PROGRESS_FILE, rows)
            _write_json(folder / STATE_FILE, state)
        best["agent"] = None

    reason = stop_reason()  # a finished run given a bigger budget continues
    try:
        while reason is None:
            obs, info = env.reset(seed=int(config.seed * 1_000_003 + state["episodes"]))
            features = _features_of(extractor, obs)
            episode_return, done = 0.0, False
            while not done:
                act_key_step = jax.random.fold_in(act_key, state["env_steps"])
                action = np.asarray(agent.sample_actions(_acting_batch(features), act_key_step))[0]
                obs, reward, terminated, truncated, info = env.step(policy_lib.to_env_action(action, low, high))
                next_features = _features_of(extractor, obs)
                online.add(features, action, reward, terminated, next_features)
                features = next_features
                episode_return += reward
                done = terminated or truncated
                state["env_steps"] += 1
                if len(online) >= config.learning_starts:
                    agent, info_update = agent.update(buffers.symmetric_batch(demos, online, rng, batch_rows))
                    state["updates"] += 1
                    if state["updates"] % 50 == 1 or done:
                        last_info = {k: float(v) for k, v in info_update.items()}
                bar.update(1)
            state["episodes"] += 1
            state["recent_returns"] = (state["recent_returns"] + [episode_return])[-20:]
            state["recent_successes"] = (state["recent_successes"] + [bool(info["is_success"])])[-20:]
            bar.set_postfix(updates=state["updates"], ep_return=f"{episode_return:.1f}",
                            best=f"{max(state['best_success'], 0):.2f}")
            if state["env_steps"] >= state["next_eval"]:
                state["next_eval"] = (state["env_steps"] // config.eval_every + 1) * config.eval_every
                run_evaluation()
            reason = stop_reason()
            if reason is not None or state["env_steps"] >= state["next_checkpoint"]:
                state["next_checkpoint"] = (state["env_steps"] // config.checkpoint_every + 1) * config.checkpoint_every
                if reason is not None and state["evaluations"] == 0:
                    run_evaluation()
                state["done"], state["stop_reason"] = reason is not None, reason
                save_checkpoint()
    finally:
        bar.close()
        if own_env:
            env.close()
    if ship:
        from paper_repro.agents.high_level import ship as ship_lib

        ship_lib.ship(run)
    summary = {
        "run": str(run), "stop_reason": reason, "env_steps": state["env_steps"], "updates": state["updates"],
        "episodes": state["episodes"], "wall_clock_s": round(float(state["wall_clock_s"]), 1),
        "env_steps_per_s": state["env_steps"] / max(float(state["wall_clock_s"]), 1e-9),
        "best_eval_success_rate": state["best_success"], "best_env_steps": state["best_env_steps"],
        "first_target": state["first_target"], "success_target": config.success_target,
        "evaluations": state["evaluations"], "trunk": trunk_info, "demos": demo_info,
        "shipped": str(policy_lib.output_dir()) if ship else None,
    }
    _write_json(run / "summary.json", summary)
    return summary


def main(fresh: bool = False, encoder_weights: str | None = None, demos: str | None = None,
         record: bool = False, max_minutes: float | None = None) -> None:
    """``train-hl`` command."""
    overrides: dict[str, Any] = {"record_eval": record}
    if max_minutes is not None:
        overrides["max_wall_clock_s"] = 60.0 * max_minutes
    try:
        summary = train(HLTrainConfig.for_scale(**overrides), encoder_weights=encoder_weights, demo_path=demos,
                        fresh=fresh)
    except (DemoError, FileNotFoundError, encoder.EncoderError, checkpoint.CheckpointError,
            buffers.BufferError) as error:
        raise SystemExit(f"train-hl: {error}") from None
    first = summary["first_target"]
    reached = (f"reached {summary['success_target']:.0%} at {first['env_steps']} env steps, "
               f"{first['wall_clock_s'] / 60:.1f} min" if first else f"did not reach {summary['success_target']:.0%}")
    print(f"HL training stopped ({summary['stop_reason']}) after {summary['env_steps']} env steps, "
          f"{summary['updates']} updates, {summary['wall_clock_s'] / 60:.1f} min; best evaluation success "
          f"{summary['best_eval_success_rate']:.2f}; {reached}. Run: {summary['run']}")
