"""Benchmarks of the low-level policy (``make bench ARGS="ll-sac-training ll-controller"``).

``training_rate``: env steps per second while SB3 SAC+HER learns with the shipping config
(the training run's model and env: ``train.make_model``); the learner, not the env, sets it.
``controller_rate``: ``act()`` calls per second of the shipped NumPy controller, beside SB3's
``predict`` on the same weights (the HL env makes 5 such calls per HL step).
"""

from __future__ import annotations

import time

import numpy as np

from paper_repro.benchmarks import Row
from paper_repro.config import by_scale


def training_rate() -> list[Row]:
    import torch

    from paper_repro.agents.low_level.train import _make_training_env, default_config, make_model

    config = default_config()
    torch.set_num_threads(config.torch_threads)
    steps = by_scale(smoke=100, paper=1_000)
    env = _make_training_env(config)
    model = make_model(config, env, buffer_size=config.learning_starts + 2 * steps)  # the training run's model
    model.learn(config.learning_starts + config.env.max_episode_steps)  # random steps, then one learning episode
    spent = _time_calls(model, "train", _time_calls(env, "step"))  # the learner's phases, the env's steps
    start = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    elapsed = time.perf_counter() - start
    env.close()
    arch = "x".join(str(n) for n in config.net_arch)
    learner, stepping = spent["train"], spent["step"]
    per_step = lambda seconds: 1e3 * seconds / steps  # noqa: E731
    return [Row(f"LL env steps/s in SAC+HER training (net {arch}, batch {config.batch_size}, "
                f"{config.gradient_steps} grad step / {config.train_freq} env step)", steps / elapsed, "steps/s"),
            Row("LL training, per env step: the learner (SB3 gradient steps with HER sampling)", per_step(learner), "ms"),
            Row("LL training, per env step: the env's step (physics, observation)", per_step(stepping), "ms"),
            Row("LL training, per env step: the rest (acting, buffer, callbacks)",
                per_step(elapsed - learner - stepping), "ms")]


def _time_calls(owner, method: str, spent: dict | None = None) -> dict:
    """Wrap ``owner.method`` so that ``spent[method]`` adds up the seconds its calls take."""
    spent = {} if spent is None else spent
    spent[method] = 0.0
    original = getattr(owner, method)

    def timed(*args, **kwargs):
        start = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            spent[method] += time.perf_counter() - start

    setattr(owner, method, timed)
    return spent


def controller_rate() -> list[Row]:
    from paper_repro.control import learned
    from paper_repro.envs.low_level import LowLevelEnv

    controller = learned.load_controller()
    env = LowLevelEnv()
    observations = []
    obs, _ = env.reset(seed=0)
    for _ in range(50):
        observations.append(obs)
        obs, *_ = env.step(controller.act(obs))
    env.close()
    calls = by_scale(smoke=500, paper=20_000)
    start = time.perf_counter()
    for i in range(calls):
        controller.act(observations[i % len(observations)])
    rows = [Row("learned controller act() (NumPy MLP, 1 observation)", calls / (time.perf_counter() - start),
                "calls/s")]
    zip_path = learned.shipped_checkpoint_dir() / "model.zip"
    if zip_path.exists():
        import torch

        torch.set_num_threads(1)
        model = learned.load_sb3_model(zip_path)
        sb3_calls = by_scale(smoke=100, paper=2_000)
        start = time.perf_counter()
        for i in range(sb3_calls):
            model.predict(observations[i % len(observations)], deterministic=True)
        rows.append(Row("same policy through SB3 predict() (torch, 1 thread)",
                        sb3_calls / (time.perf_counter() - start), "calls/s"))
        diff = max(float(np.max(np.abs(model.predict(o, deterministic=True)[0] - controller.act(o))))
                   for o in observations)
        rows.append(Row("max |NumPy act - SB3 predict| over 50 observations", diff, "action units"))
    return rows
