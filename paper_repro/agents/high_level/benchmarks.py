"""Benchmarks of the HL agent (``make bench ARGS="hl-rlpd-updates hl-env-steps"``).

``update_rate``: critic gradient steps per second at batch 256 for the CPU and SERL presets,
from jitted ``update`` calls on cached features (each call: ``utd`` critic steps + one actor
and temperature step; the actor step's cost is included, spread over the critic steps), and
the compiled FLOPs of one critic step, so the two presets compare by arithmetic too.
``env_step_rate``: HL env steps per second with the frozen trunk in the loop (both trunks,
``augment_views`` views per frame) and the learned LL controller when shipped, without and
with one RLPD update per env step (the training loop's pace), and with the shipped policy acting
(one unshifted view per frame, what every evaluation runs).
``update_profile``: one critic step cut into its jitted pieces, with the machine's matrix-product
rate beside it (issue 15: where the time goes, with the agent unchanged).
``update_curves``: critic steps/s of the CPU preset against batch size and against the number of
critics in the RLPD ensemble (everything else the preset's).
``encoder_rate``: milliseconds of one frame's features (camera and sonar trunks, 1 and
``augment_views`` views), the two trunks side by side as ``FeatureExtractor`` runs them, and one
after the other as it ran them before (the features are the same: ``tests/test_high_level_agent.py``).
``seed_ensemble_rate``: milliseconds of one HL action from the shipped policy, from three such
policies acting one after the other, and from a seed ensemble of three (``seed_ensemble``: one
trunk pass, the members' heads in one vmapped call), what ``table-seed-ensembles`` pays per HL step.
``clearance_shaping_cost``: milliseconds of one HL env step, plain and with ``train-hl-clearance``'s
clearance shaping (its footprint distances at the step's LL poses).
"""

from __future__ import annotations

import dataclasses
import time

import jax
import numpy as np

from paper_repro.benchmarks import Curve, Row, rate
from paper_repro.config import RLPDConfig, by_scale


def _batch(config: RLPDConfig, shapes: dict, rows: int, seed: int = 0) -> dict:
    r = np.random.default_rng(seed)
    obs = lambda: {"camera": r.standard_normal((rows, *shapes["camera"])).astype(np.float16),  # noqa: E731
                   "sonar": r.standard_normal((rows, *shapes["sonar"])).astype(np.float16),
                   "state": r.standard_normal((rows, 21)).astype(np.float32)}
    return {"observations": obs(), "next_observations": obs(), "actions": r.uniform(-1, 1, (rows, 4)).astype(np.float32),
            "rewards": r.standard_normal(rows).astype(np.float32), "masks": np.ones(rows, np.float32)}


def critic_step_gflop(config: RLPDConfig) -> float:
    """Compiled FLOPs of one critic step at the config's batch size (XLA's cost analysis)."""
    from paper_repro.agents.high_level import encoder, rlpd

    shapes = encoder.feature_shapes(config.trunk)
    one = dataclasses.replace(config, utd=1)
    example = {k: v[0] for k, v in _batch(one, shapes, 1)["observations"].items()}
    agent = rlpd.RLPDAgent.create(one, example)
    batch = jax.device_put(_batch(one, shapes, one.batch_size))
    cost = jax.jit(rlpd.critic_step).lower(agent, batch).compile().cost_analysis()
    cost = cost[0] if isinstance(cost, list) else cost
    return float(cost.get("flops", float("nan"))) / 1e9


def measure_updates(config: RLPDConfig, calls: int, fused: int = 1) -> float:
    """Critic steps per second of jitted ``update`` calls (after one compiling call); ``fused`` > 1:
    of ``update_many`` calls of that many updates each."""
    from paper_repro.agents.high_level import encoder, rlpd

    shapes = encoder.feature_shapes(config.trunk)
    rows = config.utd * config.batch_size
    example = {k: v[0] for k, v in _batch(config, shapes, 1)["observations"].items()}
    agent = rlpd.RLPDAgent.create(config, example)
    batch = jax.device_put(_batch(config, shapes, rows))
    if fused > 1:
        batch = jax.tree_util.tree_map(lambda x: jax.numpy.stack([x] * fused), batch)
    step = rlpd.RLPDAgent.update if fused == 1 else rlpd.RLPDAgent.update_many
    agent, info = step(agent, batch)
    jax.block_until_ready(info)
    start = time.perf_counter()
    for _ in range(calls):
        agent, info = step(agent, batch)
    jax.block_until_ready(info)
    return calls * fused * config.utd / (time.perf_counter() - start)


def update_rate() -> list[Row]:
    rows = []
    for name, calls in (("cpu", by_scale(smoke=2, paper=60)), ("serl", by_scale(smoke=1, paper=4))):
        config = RLPDConfig.preset(name)
        rate = measure_updates(config, calls)
        gflop = critic_step_gflop(config)
        label = (f"HL critic steps/s, {name} preset (batch {config.batch_size}, {config.num_critics} critics "
                 f"{list(config.critic_hidden)}, heads {config.image_bottleneck}, trunk channels "
                 f"{config.trunk.reduce_channels or 512}, utd {config.utd})")
        rows.append(Row(label, rate, "steps/s", 200.0 if name == "cpu" else None))
        if name == "cpu":
            fused = measure_updates(config, max(1, calls // 4), fused=4)
            rows.append(Row("HL critic steps/s, cpu preset, 4 updates fused per call (update_many)", fused,
                            "steps/s", 200.0))
        rows.append(Row(f"HL critic step cost, {name} preset", gflop, "GFLOP"))
    return rows


def _timed(function, *args, calls: int) -> float:
    """Milliseconds per call of a jitted ``function(*args)``, after one compiling call."""
    jax.block_until_ready(function(*args))
    start = time.perf_counter()
    for _ in range(calls):
        out = function(*args)
    jax.block_until_ready(out)
    return 1e3 * (time.perf_counter() - start) / calls


def encoder_rate() -> list[Row]:
    """Milliseconds of trunk features per frame, the two trunks side by side and in turn.

    The trunks are most of an HL step (the env itself is ~11 ms). Tried and not used, on the AVX2
    EPYC: XLA's oneDNN and XNNPACK paths (``XLA_FLAGS=--xla_cpu_use_onednn=true`` or
    ``--xla_cpu_use_xnnpack=true``) gave 20-21 ms per frame against 17-22 ms without; the same
    ResNet in torch (oneDNN) 17-22 ms per trunk against ~12 ms here; batching frames, 14 ms per
    frame at 4 frames against 21 ms at one, but not the same bits as one at a time."""
    from paper_repro.agents.high_level import encoder

    config = RLPDConfig.preset("cpu")
    params, info = encoder.resolve_trunk(config.trunk, allow_random=True)
    extractor = encoder.FeatureExtractor(config.trunk, params, views=config.augment_views, pad=config.drq_pad)
    r = np.random.default_rng(0)
    frame = {"camera": r.integers(0, 256, (1, *encoder.IMAGE_SHAPES["camera"]), dtype=np.uint8),
             "sonar": r.random((1, *encoder.IMAGE_SHAPES["sonar"]), dtype=np.float32)}
    calls = by_scale(smoke=3, paper=60)

    def in_turn(views: int) -> dict:
        return {key: extractor._trunk(key, frame[key], np.zeros((1, views, 2), np.int32))
                for key in encoder.IMAGE_KEYS}

    rows = []
    for views in sorted({1, config.augment_views}):
        # the best of three windows: the least disturbed one on a shared machine
        timings = {name: 1e3 / max(rate(function, calls) for _ in range(3)) for name, function in
                   (("side by side", lambda: extractor(frame, views=views)), ("in turn", lambda: in_turn(views)))}
        for name, ms in timings.items():
            rows.append(Row(f"HL features of one frame, camera + sonar trunks {name} ({views} view"
                            f"{'s' if views > 1 else ''}, trunk {info['source']})", ms, "ms"))
    return rows


# A new process's first RLPD update and first act of the shipped policy, timed from inside it
# (imports excluded): what every start or resume of train-hl, each evaluation worker and each test
# pays before its first step. It also prints a digest of every number they made and how many
# programs JAX loaded from its persistent cache (tests/test_compile_cache.py reads those).
_FIRST_CALLS = """
import hashlib, json, time
import jax, numpy as np
from paper_repro.agents.high_level import benchmarks, encoder, policy, rlpd
from paper_repro.config import RLPDConfig

hits = []
jax.monitoring.register_event_listener(
    lambda event, **kwargs: hits.append(event) if event == "/jax/compilation_cache/cache_hits" else None)
start = time.perf_counter()
config = RLPDConfig.preset("cpu")
shapes = encoder.feature_shapes(config.trunk)
example = {k: v[0] for k, v in benchmarks._batch(config, shapes, 1)["observations"].items()}
agent = rlpd.RLPDAgent.create(config, example)
agent, metrics = rlpd.RLPDAgent.update(agent, jax.device_put(benchmarks._batch(config, shapes, config.utd * config.batch_size)))
jax.block_until_ready(metrics)
update = time.perf_counter() - start
start = time.perf_counter()
hl = policy.load_policy(None)
r = np.random.default_rng(0)
observation = {"camera": r.integers(0, 256, encoder.IMAGE_SHAPES["camera"], dtype=np.uint8),
               "sonar": r.random(encoder.IMAGE_SHAPES["sonar"], dtype=np.float32),
               "state": np.zeros(policy.STATE_SIZE, np.float32)}
action = hl.act(observation)
act = time.perf_counter() - start
digest = hashlib.sha256()
for leaf in jax.tree_util.tree_leaves((agent, metrics, action)):
    if hasattr(leaf, "dtype"):
        digest.update(np.asarray(leaf).tobytes())
print(json.dumps({"update": update, "act": act, "digest": digest.hexdigest(), "cache_hits": len(hits)}))
"""


def first_calls(cache: str) -> dict:
    """Run :data:`_FIRST_CALLS` in a new process with ``PAPER_REPRO_JAX_CACHE=cache`` (a folder, or
    ``off``): its timings (s), digest and cache hits."""
    import json
    import os
    import subprocess
    import sys

    from paper_repro import compile_cache

    env = {k: v for k, v in os.environ.items() if k != "JAX_COMPILATION_CACHE_DIR"}
    env[compile_cache.ENV_VAR] = cache
    done = subprocess.run([sys.executable, "-c", _FIRST_CALLS], env=env, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"the first-calls process failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def compile_cache_timings() -> list[Row]:
    """Seconds to a new process's first RLPD update (cpu preset, batch 256, utd 4: create, compile,
    one update) and to the shipped policy's first act (load, compile, act): without the persistent
    compilation cache, with an empty one (it is filled), and with the filled one (loaded)."""
    import tempfile

    from paper_repro import compile_cache

    rows = []
    with tempfile.TemporaryDirectory() as folder:
        runs = {"cache off": first_calls(compile_cache.OFF), "empty cache": first_calls(folder),
                "filled cache": first_calls(folder)}
    for key, what in (("update", "first RLPD update (create, compile, 1 update)"),
                      ("act", "first act of the shipped HL policy (load, compile, act)")):
        for mode, seconds in runs.items():
            rows.append(Row(f"New process: {what}, {mode}", seconds[key], "s"))
    return rows


def matmul_gflops(size: int = 1024, calls: int = 20) -> float:
    """This machine's float32 matrix-product rate through XLA (GFLOP/s): the ceiling a dense update
    could reach here, to read the critic step's rate against."""
    a = jax.device_put(np.random.default_rng(0).standard_normal((size, size)).astype(np.float32))
    ms = _timed(jax.jit(lambda x: x @ x), a, calls=calls)
    return 2.0 * size ** 3 / (ms * 1e6)


def update_profile() -> list[Row]:
    """Where one critic step of the cpu preset (batch 256) spends its time, piece by piece.

    Each piece is its own jitted function on the same minibatch: the shared encoder forward
    (image heads + proprio layer), the target (actor on s' + the 2-critic target subset), the
    critic loss with its gradient (encoder + 10 critics, forward and backward), and Adam with the
    Polyak update. Separate calls do not fuse across pieces, so their sum exceeds the whole step;
    the shares say where the arithmetic is. Read beside ``matmul_gflops``: a step at a large share
    of the machine's matrix-product rate has no headroom left without changing the agent.
    """
    from paper_repro.agents.high_level import encoder, rlpd

    config = dataclasses.replace(RLPDConfig.preset("cpu"), utd=1)
    calls = by_scale(smoke=1, paper=40)
    shapes = encoder.feature_shapes(config.trunk)
    example = {k: v[0] for k, v in _batch(config, shapes, 1)["observations"].items()}
    agent = rlpd.RLPDAgent.create(config, example)
    batch = jax.device_put(_batch(config, shapes, config.batch_size))
    key = jax.random.PRNGKey(0)

    def loss_and_grad(agent, minibatch, key):
        target, _ = rlpd._target_values(agent, minibatch, key)
        return jax.grad(rlpd.critic_loss, has_aux=True)(agent.critic.params, agent, minibatch, target, key)[0]

    grads = jax.jit(loss_and_grad)(agent, batch, key)
    pieces = {
        "encoder forward (heads + proprio)": (jax.jit(lambda a, o, k: rlpd.encode(a, a.critic.params["encoder"], o, k)),
                                              (agent, batch["observations"], key)),
        "target: actor on s' + 2 target critics": (jax.jit(rlpd._target_values), (agent, batch, key)),
        "target + critic loss and gradient": (jax.jit(loss_and_grad), (agent, batch, key)),
        "Adam + Polyak update": (jax.jit(rlpd.apply_critic_gradients), (agent, grads)),
        "whole critic step": (jax.jit(rlpd.critic_step), (agent, batch)),
    }
    gflop = critic_step_gflop(config)
    rows = []
    for name, (function, args) in pieces.items():
        rows.append(Row(f"HL critic step profile (cpu preset, batch {config.batch_size}): {name}",
                        _timed(function, *args, calls=calls), "ms"))
    step_ms = rows[-1].value
    peak = matmul_gflops(calls=by_scale(smoke=2, paper=20))
    rows += [Row("HL critic step: achieved arithmetic rate (compiled FLOPs / time)", gflop / (step_ms * 1e-3), "GFLOP/s"),
             Row("this machine: float32 1024x1024 matrix product through XLA", peak, "GFLOP/s")]
    return rows


def update_curves() -> list[Curve]:
    """Critic steps/s (and rows/s) of the CPU preset against batch size and against ensemble size."""
    base = RLPDConfig.preset("cpu", batch_size=by_scale(smoke=8, paper=256))
    batches = by_scale(smoke=(8, 16), paper=(64, 128, 256, 512))
    critics = by_scale(smoke=(2, 4), paper=(2, 5, 10, 20))
    calls = by_scale(smoke=1, paper=15)
    measured: dict[tuple[int, int], float] = {}  # (batch, critics) -> rate: the shared point is measured once

    def point(batch: int, num_critics: int) -> float:
        if (batch, num_critics) not in measured:
            config = dataclasses.replace(base, batch_size=batch, num_critics=num_critics)
            measured[batch, num_critics] = measure_updates(config, calls)
        return measured[batch, num_critics]

    by_batch = [point(b, base.num_critics) for b in batches]
    by_critics = [point(base.batch_size, n) for n in critics]
    note = (f"Measured: {calls} jitted update() calls per point after a compiling one, cached features, utd "
            f"{base.utd} (critic steps per call; the actor step's cost is spread over them).")
    return [Curve("hl_updates_batch", "HL critic steps/s against batch size (cpu preset)", "batch size (rows per critic step)",
                  "critic steps/s", (("critic steps/s", batches, tuple(by_batch)),),
                  f"{note} {base.num_critics} critics."),
            Curve("hl_updates_critics", "HL critic steps/s against critics in the ensemble (cpu preset)",
                  "critics (RLPD ensemble; target subset 2)", "critic steps/s",
                  ((f"batch {base.batch_size}", critics, tuple(by_critics)),), note)]


def env_step_rate() -> list[Row]:
    from paper_repro.agents.high_level import acting, buffers, encoder
    from paper_repro.agents.high_level import policy as policy_lib
    from paper_repro.agents.high_level.rlpd import RLPDAgent
    from paper_repro.agents.high_level.evaluate import make_env

    config = RLPDConfig.preset("cpu")
    params, info = encoder.resolve_trunk(config.trunk, allow_random=True)
    extractor = encoder.FeatureExtractor(config.trunk, params, views=config.augment_views, pad=config.drq_pad)
    env = make_env()
    shapes = extractor.shapes
    example = {"camera": np.zeros(shapes["camera"], np.float16), "sonar": np.zeros(shapes["sonar"], np.float16),
               "state": np.zeros(21, np.float32)}
    agent = RLPDAgent.create(config, example)
    demos = buffers.FeatureBuffer(1024, shapes, config.augment_views)
    online = buffers.FeatureBuffer(4096, shapes, config.augment_views)
    rng = np.random.default_rng(0)
    steps = by_scale(smoke=4, paper=150)
    rates = {}
    for with_updates in (False, True):
        obs, _ = env.reset(seed=0)
        features = acting.features_of(extractor, obs)
        count, start = 0, None
        while count < steps + 3:
            if count == 3:  # the first steps compile
                start = time.perf_counter()
            key = jax.random.PRNGKey(count)
            action = np.asarray(agent.sample_actions(acting.acting_batch(features), key))[0]
            obs, reward, terminated, truncated, _ = env.step(policy_lib.to_env_action(action))
            next_features = acting.features_of(extractor, obs)
            for buffer in (demos, online):  # stand-ins: only the sampling cost matters here
                buffer.add(features, action, reward, terminated, next_features)
            features = next_features
            if with_updates and len(online):
                agent, _ = agent.update(buffers.symmetric_batch(demos, online, rng, config.utd * config.batch_size))
            count += 1
            if terminated or truncated:
                obs, _ = env.reset(seed=count)
                features = acting.features_of(extractor, obs)
        jax.block_until_ready(agent.critic.params)
        rates[with_updates] = steps / (time.perf_counter() - start)
    controller = type(env.controller).__name__
    deployed = _deployed_policy_rate(env, steps)
    env.close()
    trunk = f"trunk {info['source']}, {config.augment_views} views"
    rows = [Row(f"HL env steps/s, encoder in the loop ({trunk}, LL {controller})", rates[False], "steps/s", 40.0),
            Row(f"HL env steps/s in training (+1 update of utd {config.utd} per step)", rates[True], "steps/s")]
    if deployed is not None:
        rows.append(Row(f"HL env steps/s, the shipped policy acting (1 view, LL {controller})", deployed, "steps/s", 40.0))
    return rows


def _deployed_policy_rate(env, steps: int) -> float | None:
    """HL env steps/s with the shipped policy choosing every action (None when none is shipped)."""
    from paper_repro.agents.high_level.policy import load_policy

    try:
        policy = load_policy()
    except FileNotFoundError:
        return None
    obs, _ = env.reset(seed=0)
    count, start = 0, None
    while count < steps + 3:
        if count == 3:  # the first steps compile
            start = time.perf_counter()
        obs, _, terminated, truncated, _ = env.step(policy.act(obs))
        count += 1
        if terminated or truncated:
            obs, _ = env.reset(seed=count)
    return steps / (time.perf_counter() - start)


def seed_ensemble_rate() -> list[Row]:
    """Milliseconds per HL action: one policy, three policies in turn, a seed ensemble of three."""
    from paper_repro import paths
    from paper_repro.agents.high_level import encoder, seed_ensemble

    folder = paths.shipped("checkpoints/hl_rlpd_randomised")
    if not (folder / "policy.npz").exists():
        return []
    ensemble = seed_ensemble.load_ensemble([folder] * 3)
    r = np.random.default_rng(0)
    obs = {"camera": r.integers(0, 256, encoder.IMAGE_SHAPES["camera"], dtype=np.uint8),
           "sonar": r.random(encoder.IMAGE_SHAPES["sonar"], dtype=np.float32),
           "state": r.standard_normal(21).astype(np.float32)}
    calls = by_scale(smoke=3, paper=40)
    one = ensemble.members[0]
    timings = {"one policy": lambda: one.act(obs),
               "three policies in turn": lambda: [m.act(obs) for m in ensemble.members],
               "seed ensemble of three (one trunk pass)": lambda: ensemble.act(obs)}
    for function in timings.values():
        function()  # compiles
    best_ms = {name: 1e3 / max(rate(f, calls) for _ in range(3)) for name, f in timings.items()}  # least disturbed
    return [Row(f"HL action from the shipped randomised policy: {name}", ms, "ms") for name, ms in best_ms.items()]


def clearance_shaping_cost() -> list[Row]:
    """Milliseconds per HL env step (5 LL steps, camera and sonar), plain and with clearance shaping
    (``train-hl-clearance``'s training env): what the shaping's footprint distances add."""
    from paper_repro.agents.high_level.clearance import ClearancePenalty
    from paper_repro.agents.high_level.evaluate import make_env
    from paper_repro.config import HighLevelEnvConfig

    steps = by_scale(smoke=3, paper=60)
    action = np.zeros(4, dtype=np.float32)
    rows = []
    for name, wrap in (("plain", lambda env: env), ("clearance-shaped", ClearancePenalty)):
        env = wrap(make_env(env_config=HighLevelEnvConfig(scenario="randomised_colours")))
        try:
            env.reset(seed=0)

            def step(env=env):
                if env.step(action)[2]:
                    env.reset(seed=0)

            rows.append(Row(f"HL env step in the colour layouts, {name}", 1e3 / rate(step, steps), "ms"))
        finally:
            env.close()
    return rows
