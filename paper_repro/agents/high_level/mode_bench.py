"""Both HL training modes back to back on one short run, so their paces compare on the same
machine at the same moment: env steps/s and updates/s of the sequential trainer and of the
actor/learner split (issue 15); and ``concurrency``, the measurement that chose processes over
threads for the split.

Each mode trains a fresh run (``bench_modes_<mode>``, the scale's runs folder, never shipped)
with the paper's agent (cpu preset) and env but a short budget, and two evaluations, one
halfway and one at the end. Rates are taken between the two progress rows, so start-up
(spawning the actor, compiling) is left out and one evaluation is inside, as in training.
"""

from __future__ import annotations

import multiprocessing
import threading
import time
from typing import Any, Callable

import jax
import numpy as np

from paper_repro.config import HL_TRAIN_MODES, HighLevelEnvConfig, HLTrainConfig, RLPDConfig


def bench_config(mode: str, env_steps: int, learning_starts: int) -> HLTrainConfig:
    """A short run of the paper's agent and env in ``mode``: evaluations halfway and at the end."""
    return HLTrainConfig.for_scale(agent=RLPDConfig.preset("cpu"), env=HighLevelEnvConfig(), mode=mode,
                                   total_env_steps=env_steps, learning_starts=learning_starts,
                                   buffer_capacity=max(env_steps, learning_starts), eval_every=env_steps // 2,
                                   checkpoint_every=env_steps, eval_episodes_per_area=1,
                                   run_name=f"bench_modes_{mode}")


def compare(env_steps: int = 400, learning_starts: int = 50, modes: tuple[str, ...] = HL_TRAIN_MODES,
            demo_path: Any = None) -> list[dict[str, Any]]:
    """One row per mode: steady env steps/s and updates/s, the whole run's, and the load average."""
    from paper_repro.agents.high_level import train

    if env_steps < 2 * learning_starts:
        raise ValueError(f"env_steps = {env_steps} must be at least 2 * learning_starts = {2 * learning_starts}")
    results = []
    for mode in modes:
        config = bench_config(mode, env_steps, learning_starts)
        summary = train.train(config, demo_path=demo_path, fresh=True, progress=False, ship=False)
        first, last = train.read_progress(f"{summary['run']}/progress.csv")[-2:]
        seconds = last["wall_clock_s"] - first["wall_clock_s"]
        results.append({
            "mode": mode, "env_steps": summary["env_steps"], "updates": summary["updates"],
            "wall_clock_s": summary["wall_clock_s"],
            "steady_env_steps_per_s": (last["env_steps"] - first["env_steps"]) / seconds,
            "steady_updates_per_s": (last["updates"] - first["updates"]) / seconds,
            "run_env_steps_per_s": summary["env_steps"] / summary["wall_clock_s"],
            "run_updates_per_s": summary["updates"] / summary["wall_clock_s"],
            "loadavg": open("/proc/loadavg").read().split()[:3],
        })
    return results


# ---------------------------------------------------------------------- threads or processes


def _acting_parts(config: RLPDConfig) -> tuple:
    """The actor's pieces, built as the trainer builds them (shipped trunk if any, learned LL controller)."""
    from paper_repro.agents.high_level import encoder
    from paper_repro.agents.high_level.evaluate import make_env
    from paper_repro.agents.high_level.rlpd import RLPDAgent

    params, _ = encoder.resolve_trunk(config.trunk, allow_random=True)
    extractor = encoder.FeatureExtractor(config.trunk, params, views=config.augment_views, pad=config.drq_pad)
    shapes = extractor.shapes
    example = {"camera": np.zeros(shapes["camera"], np.float16), "sonar": np.zeros(shapes["sonar"], np.float16),
               "state": np.zeros(21, np.float32)}
    return extractor, make_env(), RLPDAgent.create(config, example)


def _act_for(seconds: float, extractor, env, agent, sink: Callable) -> float:
    """Env steps/s of the actor's loop (features, act, step, features) for ``seconds``; ``sink`` gets each transition."""
    from paper_repro.agents.high_level import acting
    from paper_repro.agents.high_level import policy as policy_lib

    obs, _ = env.reset(seed=0)
    features, steps, start = acting.features_of(extractor, obs), 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        action = np.asarray(agent.sample_actions(acting.acting_batch(features), jax.random.PRNGKey(steps)))[0]
        obs, reward, terminated, truncated, _ = env.step(policy_lib.to_env_action(action))
        next_features = acting.features_of(extractor, obs)
        sink(features, action, reward, terminated, next_features)
        features, steps = next_features, steps + 1
        if terminated or truncated:
            obs, _ = env.reset(seed=steps)
            features = acting.features_of(extractor, obs)
    return steps / (time.perf_counter() - start)


def _update_for(seconds: float, agent, demos, online, lock: threading.Lock) -> float:
    """Updates/s of the learner's loop (symmetric batch, update) for ``seconds``, after one compiling update."""
    from paper_repro.agents.high_level import buffers

    rng, rows = np.random.default_rng(1), agent.config.utd * agent.config.batch_size
    agent, info = agent.update(buffers.symmetric_batch(demos, online, rng, rows))
    jax.block_until_ready(info)
    updates, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        with lock:
            batch = buffers.symmetric_batch(demos, online, rng, rows)
        agent, info = agent.update(batch)
        jax.block_until_ready(info)
        updates += 1
    return updates / (time.perf_counter() - start)


def _actor_process(seconds: float, out) -> None:
    extractor, env, agent = _acting_parts(RLPDConfig.preset("cpu"))
    _act_for(2.0, extractor, env, agent, lambda *t: None)  # compile first
    out.put(("started",))
    out.put(("rate", _act_for(seconds, extractor, env, agent, lambda *t: out.put(t))))


def concurrency(seconds: float = 30.0) -> dict[str, float]:
    """The actor's env steps/s and the learner's updates/s alone, taking turns, as two threads and as
    two processes (cpu preset, batch 256): the measurement behind actor_learner.py's choice."""
    from paper_repro.agents.high_level import buffers

    config = RLPDConfig.preset("cpu")
    extractor, env, agent = _acting_parts(config)
    r = np.random.default_rng(0)
    frame = lambda: {k: r.standard_normal((config.augment_views, *s)).astype(np.float16)  # noqa: E731
                     for k, s in extractor.shapes.items()} | {"state": r.standard_normal(21).astype(np.float32)}
    demos, online = (buffers.FeatureBuffer(4096, extractor.shapes, config.augment_views) for _ in range(2))
    for buffer in (demos, online):
        for _ in range(300):
            buffer.add(frame(), r.uniform(-1, 1, 4), 0.0, False, frame())
    lock, out = threading.Lock(), {"loadavg": open("/proc/loadavg").read().split()[0]}
    _act_for(2.0, extractor, env, agent, lambda *t: None)
    out["actor alone, env steps/s"] = _act_for(seconds, extractor, env, agent, lambda *t: None)
    out["learner alone, updates/s"] = _update_for(seconds, agent, demos, online, lock)
    rng, box = np.random.default_rng(2), [agent]

    def take_turns(*transition):
        online.add(*transition)
        box[0], _ = box[0].update(buffers.symmetric_batch(demos, online, rng, config.utd * config.batch_size))

    out["taking turns, env steps/s (= updates/s)"] = _act_for(seconds, extractor, env, agent, take_turns)

    def locked_add(*transition):
        with lock:
            online.add(*transition)

    learner: dict[str, float] = {}
    thread = threading.Thread(target=lambda: learner.update(u=_update_for(seconds, agent, demos, online, lock)))
    thread.start()
    out["threads, env steps/s"] = _act_for(seconds, extractor, env, agent, locked_add)
    thread.join()
    out["threads, updates/s"] = learner["u"]
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    process = context.Process(target=_actor_process, args=(seconds, queue))
    process.start()
    queue.get()  # the actor has compiled and starts its timed window
    done = threading.Event()

    def drain():
        while (item := queue.get())[0] != "rate":
            locked_add(*item)
        out["processes, env steps/s"] = item[1]
        done.set()

    drainer = threading.Thread(target=drain)
    drainer.start()
    out["processes, updates/s"] = _update_for(seconds, agent, demos, online, lock)
    drainer.join()
    process.join()
    env.close()
    out["loadavg after"] = open("/proc/loadavg").read().split()[0]
    return out
