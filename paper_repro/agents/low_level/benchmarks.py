"""Benchmarks of the low-level policy (``make bench ARGS="ll-sac-training ll-controller"``).

``training_rate``: env steps per second while SB3 SAC+HER learns with the shipping config
(one gradient step per env step after ``learning_starts``); the learner, not the env, sets it.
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
    from stable_baselines3 import SAC, HerReplayBuffer

    from paper_repro.agents.low_level.train import default_config
    from paper_repro.envs.low_level import LowLevelEnv

    config = default_config()
    torch.set_num_threads(config.torch_threads)
    steps = by_scale(smoke=100, paper=1_000)
    env = LowLevelEnv(config.env)
    model = SAC("MultiInputPolicy", env, seed=0, device="cpu", learning_rate=config.learning_rate,
                batch_size=config.batch_size, buffer_size=config.learning_starts + steps + 1, gamma=config.gamma,
                tau=config.tau, train_freq=(config.train_freq, "step"), gradient_steps=config.gradient_steps,
                learning_starts=config.learning_starts, policy_kwargs=dict(net_arch=list(config.net_arch)),
                replay_buffer_class=HerReplayBuffer,
                replay_buffer_kwargs=dict(n_sampled_goal=config.n_sampled_goal, goal_selection_strategy="future"))
    model.learn(config.learning_starts + config.env.max_episode_steps)  # random steps, then one learning episode
    start = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    rate = steps / (time.perf_counter() - start)
    env.close()
    arch = "x".join(str(n) for n in config.net_arch)
    return [Row(f"LL env steps/s in SAC+HER training (net {arch}, batch {config.batch_size}, "
                f"{config.gradient_steps} grad step / {config.train_freq} env step)", rate, "steps/s")]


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
