"""Evaluation of an HL policy: episodes to goal areas under given conditions -> per-episode records.

``evaluate`` is generic on purpose: the success tables (no noise, sensor noise, fog 0.1)
differ only in ``fog_density`` and ``noise``, so they all call it. Goals are drawn in each
area by the env from ``seed + index`` (the same goals for every policy and condition); the
policy acts deterministically unless it was made stochastic. A record keeps the outcome and
the path (10 Hz true poses) for trajectory figures and lengths.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, Iterable, Sequence

import numpy as np
from tqdm import tqdm

from paper_repro.config import HighLevelEnvConfig, NoiseConfig
from paper_repro.scenario import get_scenario


@dataclasses.dataclass
class EpisodeRecord:
    """One evaluation episode (JSON-able through :meth:`as_dict`)."""

    goal_area: str
    seen: bool
    index: int
    seed: int
    goal: list[float]
    success: bool
    collision: bool
    collision_with: str | None
    steps: int
    final_distance: float
    path_length: float
    episode_return: float
    reason: str
    path: list[list[float]] = dataclasses.field(default_factory=list)  # [x, y, z] at 10 Hz (true poses)
    fog_density: float = 0.0
    noise: str = "none"

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def noise_name(noise: str | NoiseConfig | None) -> str:
    """The noise preset's name the records carry ("none" for None, "custom" for an unnamed config)."""
    if noise is None:
        return "none"
    if isinstance(noise, str):
        return noise
    from paper_repro.config import NOISE_PRESETS

    for name, preset in NOISE_PRESETS.items():
        if preset == noise:
            return name
    return "custom"


class EpisodeRecorder:
    """A rerun recording of one HL episode: adapts ``report.recording.EpisodeRecording`` to
    ``run_episode``'s ``on_step(obs, info)`` (the trainer's evaluations and the tables record with it)."""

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


def make_env(fog_density: float | None = None, noise: str | NoiseConfig | None = None, controller: Any = "default",
             env_config: HighLevelEnvConfig = HighLevelEnvConfig()):
    """The HL env in the given conditions (None: the config's training fog 0.03 and no noise)."""
    from paper_repro.envs.high_level import HighLevelEnv

    return HighLevelEnv(env_config, controller=controller, fog_density=fog_density, noise=noise)


def run_episode(env, policy: Any, goal_area: str | None, seed: int, goal: Sequence[float] | None = None,
                on_step: Callable[[dict, dict], None] | None = None, layout_seed: int | None = None) -> dict[str, Any]:
    """One episode of ``policy`` (``act(obs, info)``) from a seeded reset (in layout ``layout_seed`` of
    a randomised env); an outcome summary."""
    options = {"goal": list(goal)} if goal is not None else {"goal_area": goal_area}
    if layout_seed is not None:
        options["layout_seed"] = int(layout_seed)
    obs, info = env.reset(seed=int(seed), options=options)
    if hasattr(policy, "reset"):
        policy.reset(info["pose"], info["goal"])
    path = [np.asarray(info["pose"][:3], float)]
    total, truncated, terminated = 0.0, False, False
    if on_step is not None:
        on_step(obs, info)
    while not (terminated or truncated):
        action = policy.act(obs, info)
        obs, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        poses = info.get("ll_poses")
        path.extend(np.asarray(p[:3], float) for p in (poses if poses is not None and len(poses) else [info["pose"]]))
        if on_step is not None:
            on_step(obs, info)
    path_arr = np.array(path)
    reason = "success" if info["is_success"] else "collision" if info["collision"] else \
        "time_limit" if truncated else "unfinished"
    return {
        "goal": [float(v) for v in info["goal"][:3]],
        "success": bool(info["is_success"]),
        "collision": bool(info["collision"]),
        "collision_with": info["collision_with"],
        "steps": int(info["steps"]),
        "final_distance": float(info["distance"]),
        "path_length": float(np.sum(np.linalg.norm(np.diff(path_arr, axis=0), axis=1))) if len(path_arr) > 1 else 0.0,
        "episode_return": total,
        "reason": reason,
        "path": path_arr.round(3).tolist(),
    }


def evaluate(policy: Any, goal_areas: Iterable[str], episodes: int, seed: int, fog_density: float | None = None,
             noise: str | NoiseConfig | None = None, controller: Any = "default", env=None,
             env_config: HighLevelEnvConfig = HighLevelEnvConfig(), record: Callable[[str, int], Any] | None = None,
             progress: bool = True) -> list[EpisodeRecord]:
    """``episodes`` episodes of ``policy`` to each goal area in the given conditions.

    Episode ``i`` of area number ``a`` resets with seed ``seed + 1000 a + i``, so every
    policy and condition meets the same goals. ``env`` reuses an env (its fog and noise
    must then match the arguments); ``record(area, i)`` may return a recorder with
    ``log_step(obs, info)`` and ``close()`` (rerun recordings).
    """
    goal_areas = list(goal_areas)
    scenario = get_scenario(env_config.scenario)
    areas = [scenario.goal_area(name) for name in goal_areas]  # clear error for unknown names
    if episodes < 1:
        raise ValueError(f"episodes = {episodes!r} must be >= 1")
    own_env = env is None
    if hasattr(policy, "env_config"):  # a trained policy: its actions mean subgoals in the frame it learned in
        env_config = policy.env_config(env_config)
        if not own_env and env.config.subgoal_reference != policy.subgoal_reference:
            raise ValueError(f"the env given uses subgoal_reference {env.config.subgoal_reference!r}; the policy was "
                             f"trained with {policy.subgoal_reference!r}: build the env with policy.env_config()")
    if own_env:
        env = make_env(fog_density, noise, controller, env_config)
    fog = env.config.sim.camera.fog_density
    if fog_density is not None and not math.isclose(fog, fog_density):
        raise ValueError(f"the env given has fog {fog}; evaluate() was asked for fog {fog_density}")
    records: list[EpisodeRecord] = []
    bar = tqdm(total=episodes * len(areas), desc="HL evaluation", unit="episode", disable=not progress, leave=False)
    try:
        for a, area in enumerate(areas):
            for i in range(episodes):
                episode_seed = int(seed) + 1000 * a + i
                recorder = record(area.name, i) if record is not None else None
                outcome = run_episode(env, policy, area.name, episode_seed,
                                      on_step=recorder.log_step if recorder is not None else None)
                if recorder is not None:
                    recorder.close()
                records.append(EpisodeRecord(goal_area=area.name, seen=area.seen, index=i, seed=episode_seed,
                                             fog_density=float(fog), noise=noise_name(noise), **outcome))
                bar.update(1)
                bar.set_postfix(success=f"{np.mean([r.success for r in records]):.2f}")
    finally:
        bar.close()
        if own_env:
            env.close()
    return records


def success_rate(records: Sequence[EpisodeRecord]) -> float:
    return float(np.mean([r.success for r in records])) if records else float("nan")


def summarise(records: Sequence[EpisodeRecord]) -> dict[str, dict[str, Any]]:
    """Per goal area: successes, episodes, collisions, mean steps."""
    out: dict[str, dict[str, Any]] = {}
    for r in records:
        s = out.setdefault(r.goal_area, {"seen": r.seen, "successes": 0, "episodes": 0, "collisions": 0, "steps": []})
        s["successes"] += int(r.success)
        s["episodes"] += 1
        s["collisions"] += int(r.collision)
        s["steps"].append(r.steps)
    for s in out.values():
        s["mean_steps"] = float(np.mean(s.pop("steps")))
    return out
