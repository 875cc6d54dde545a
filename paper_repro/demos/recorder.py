"""Running a demonstrator (the scripted expert, or a person through ``teleop``) in the HL env
and recording its episodes in the dataset format, resumably and deterministically.

Determinism: demo ``k``'s ``a``-th attempt draws its goal and env seed from
``SeedSequence([config.seed, k, a])`` alone, and the simulation and the expert are
deterministic, so the same config gives the same dataset, and a resumed recording continues
exactly where an interrupted one stopped. Resuming: each kept demo is its own episode file
(``episode_<k>.npz``, written atomically), so the recorder skips the demos already on disk;
the folder's ``recording.json`` holds the settings, and a different setting refuses to mix.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from paper_repro import atomic, config as config_lib
from paper_repro.config import DemoConfig, HighLevelEnvConfig
from paper_repro.demos import dataset as ds
from paper_repro.demos.expert import ScriptedExpert
from paper_repro.demos.route import NoRouteError
from paper_repro.scenario import GoalArea, RandomisedScenes, Scenario, randomised_scenes

RECORDING_FILE = "recording.json"


class EpisodeBuilder:
    """Collects one episode step by step: ``start(obs, info)``, ``add(...)`` per step, ``build(meta)``."""

    def __init__(self) -> None:
        self.clear()

    def clear(self) -> None:
        self._obs: dict[str, list[np.ndarray]] = {key: [] for key in ds.OBSERVATION_KEYS}
        self._poses: list[np.ndarray] = []
        self.actions: list[np.ndarray] = []
        self.rewards: list[float] = []
        self.terminated: list[bool] = []
        self.truncated: list[bool] = []
        self.last_info: dict[str, Any] | None = None

    @property
    def started(self) -> bool:
        return bool(self._poses)

    @property
    def length(self) -> int:
        return len(self.actions)

    @property
    def done(self) -> bool:
        return bool(self.terminated and (self.terminated[-1] or self.truncated[-1]))

    def start(self, observation: Mapping[str, np.ndarray], info: Mapping[str, Any]) -> None:
        self.clear()
        self._append_observation(observation, info)

    def add(self, action: np.ndarray, observation: Mapping[str, np.ndarray], reward: float, terminated: bool,
            truncated: bool, info: Mapping[str, Any]) -> None:
        if not self.started:
            raise RuntimeError("EpisodeBuilder.add before start(): call start(obs, info) after env.reset()")
        if self.done:
            raise RuntimeError("EpisodeBuilder.add after the episode ended (terminated or truncated); "
                               "start a new episode")
        self.actions.append(np.asarray(action, dtype=np.float32).reshape(-1))
        self.rewards.append(float(reward))
        self.terminated.append(bool(terminated))
        self.truncated.append(bool(truncated))
        self._append_observation(observation, info)

    def _append_observation(self, observation: Mapping[str, np.ndarray], info: Mapping[str, Any]) -> None:
        for key in ds.OBSERVATION_KEYS:
            self._obs[key].append(np.array(observation[key]))
        self._poses.append(np.asarray(info["pose"], dtype=np.float32))
        self.last_info = dict(info)

    def poses(self) -> np.ndarray:
        return np.array(self._poses, dtype=np.float32)

    def build(self, metadata: Mapping[str, Any]) -> ds.Episode:
        if not self.started:
            raise RuntimeError("EpisodeBuilder.build before start(): nothing was recorded")
        return ds.Episode(
            observations={key: np.stack(frames) for key, frames in self._obs.items()},
            actions=np.array(self.actions, dtype=np.float32).reshape(-1, ds.ACTION_SIZE),
            rewards=np.array(self.rewards, dtype=np.float32),
            terminated=np.array(self.terminated, dtype=bool),
            truncated=np.array(self.truncated, dtype=bool),
            metadata=dict(metadata),
            poses=self.poses(),
        )


def controller_name(controller: Any) -> str:
    """A short name for the LL controller that executed the subgoals: ``pd``, ``learned`` or its class."""
    from paper_repro.control import PDController

    if isinstance(controller, PDController):
        return "pd"
    if type(controller).__name__ == "LearnedController":
        return "learned"
    return type(controller).__name__


def controller_details(controller: Any) -> dict[str, Any]:
    """JSON-able facts about a learned controller's checkpoint (empty for the PD controller)."""
    meta = getattr(controller, "metadata", None)
    if not isinstance(meta, Mapping):
        return {}
    keep = {}
    for key, value in meta.items():
        if isinstance(value, (str, int, float, bool)) or value is None:
            keep[key] = value
    return keep


def make_env(controller: Any = "default", fog_density: float = 0.03, noise: str = "none",
             env_config: HighLevelEnvConfig = HighLevelEnvConfig()):
    """The HL env in the given conditions (training: fog 0.03, no noise)."""
    from paper_repro.envs.high_level import HighLevelEnv

    return HighLevelEnv(env_config, controller=controller, fog_density=fog_density, noise=noise)


def check_conditions(env, fog_density: float, noise: str) -> None:
    """Refuse an env whose fog or noise differ from what the metadata will say."""
    from paper_repro.config import NoiseConfig

    sim = env.config.sim
    if abs(sim.camera.fog_density - fog_density) > 1e-12 or sim.noise != NoiseConfig.preset(noise):
        raise ValueError(f"the env has fog {sim.camera.fog_density} and noise {sim.noise}; the recording is "
                         f"configured for fog {fog_density} and noise preset {noise!r}: make the env with "
                         "recorder.make_env(controller, fog_density, noise)")


def termination_reason(info: Mapping[str, Any], truncated: bool) -> str:
    if info.get("is_success"):
        return "success"
    if info.get("collision"):
        return "collision"
    return "time_limit" if truncated else "unfinished"


def run_episode(env, policy: Any, goal: np.ndarray, seed: int, record: bool = True,
                on_step: Callable[[dict], None] | None = None,
                layout_seed: int | None = None) -> tuple[EpisodeBuilder, dict[str, Any]]:
    """Reset ``env`` to ``goal`` with ``seed`` (in layout ``layout_seed`` of a randomised env), run
    ``policy`` (``reset(pose, goal)``, ``act(obs, info)``) to the episode's end; return the recorded
    steps and an outcome summary."""
    options = {"goal": np.asarray(goal, dtype=np.float64)[:3]}
    if layout_seed is not None:
        options["layout_seed"] = int(layout_seed)
    obs, info = env.reset(seed=int(seed), options=options)
    builder = EpisodeBuilder()
    builder.start(obs, info)
    if hasattr(policy, "reset"):
        policy.reset(info["pose"], info["goal"])
    truncated = False
    path_length = 0.0
    while True:
        action = policy.act(obs, info)
        previous = np.asarray(info["pose"][:3])
        obs, reward, terminated, truncated, info = env.step(action)
        path_length += _path_length(previous, info)
        builder.add(action, obs, reward, terminated, truncated, info)
        if on_step is not None:
            on_step(info)
        if terminated or truncated:
            break
    outcome = {
        "success": bool(info["is_success"]),
        "collision": bool(info["collision"]),
        "collision_with": info["collision_with"],
        "reason": termination_reason(info, truncated),
        "steps": builder.length,
        "final_distance": float(info["distance"]),
        "path_length": path_length,
    }
    if not record:
        builder.clear()
    return builder, outcome


def _path_length(previous: np.ndarray, info: Mapping[str, Any]) -> float:
    """Metres travelled in one HL step: along the 10 Hz LL poses when the env reports them."""
    points = [np.asarray(previous, dtype=np.float64)[:3]]
    if info.get("ll_poses") is not None and len(info["ll_poses"]):
        points += [np.asarray(p, dtype=np.float64)[:3] for p in info["ll_poses"]]
    else:
        points.append(np.asarray(info["pose"], dtype=np.float64)[:3])
    return float(np.sum(np.linalg.norm(np.diff(np.array(points), axis=0), axis=1)))


# ---------------------------------------------------------------------- the demo schedule


def nearby_goal(area: GoalArea, scenario: Scenario, rng: np.random.Generator, margin: float,
                min_clearance: float, planner=None, tries: int = 1000) -> np.ndarray:
    """A goal in open water near ``area``: in its box widened by ``margin`` (x, y), outside the area,
    at least ``min_clearance`` from every footprint and reachable by ``planner`` (if given)."""
    center, half = np.asarray(area.center, float), np.asarray(area.half_extents, float)
    wide = half + np.array([margin, margin, 0.0])
    for _ in range(tries):
        goal = rng.uniform(center - wide, center + wide)
        if np.all(np.abs(goal[:2] - center[:2]) <= half[:2]):
            continue  # inside the area itself: not "near" it
        if scenario.clearance(goal[None, :2])[0] < min_clearance:
            continue
        if planner is not None:
            try:
                planner.plan(scenario.start_position[:2], goal[:2])
            except NoRouteError:
                continue
        return goal
    raise RuntimeError(f"no open-water goal found near {area.name!r} within margin {margin} m and clearance "
                       f">= {min_clearance} m after {tries} draws; lower DemoConfig.nearby_min_clearance")


def demo_goal(config: DemoConfig, scenario: Scenario, index: int, attempt: int,
              planner=None) -> tuple[str, str, np.ndarray, int]:
    """(goal area, goal kind "area"|"nearby", goal [x, y, z], env seed) of demo ``index``'s ``attempt``."""
    rng = np.random.default_rng(np.random.SeedSequence([config.seed, int(index), int(attempt)]))
    names = demo_areas(config)
    area = scenario.goal_area(names[index % len(names)])
    nearby = config.nearby_every > 0 and index % config.nearby_every == config.nearby_every - 1
    if nearby:
        goal = nearby_goal(area, scenario, rng, config.nearby_margin, config.nearby_min_clearance, planner)
    else:
        goal = area.sample(rng)
    env_seed = int(rng.integers(0, 2**31 - 1))
    return area.name, "nearby" if nearby else "area", goal, env_seed


def demo_areas(config: DemoConfig) -> tuple[str, ...]:
    """The goal areas demos cycle through: the config's, or every layout's own in randomised scenes."""
    family = _family(config)
    return family.goal_areas if family else tuple(config.goal_areas)


def demo_layout_seed(config: DemoConfig, index: int) -> int | None:
    """The layout demo ``index`` flies in (None: the fixed training scene)."""
    if not _family(config):
        return None
    return int(index) % config.layouts if config.layouts else int(index)


def demo_env_config(config: DemoConfig, env_config: HighLevelEnvConfig = HighLevelEnvConfig()) -> HighLevelEnvConfig:
    """The HL env config demos are recorded in: ``env_config`` in the config's scenes."""
    if not _family(config):  # the paper's scene as ``env_config`` has it, or the one the config names
        return env_config if config.scenario == DemoConfig().scenario else \
            dataclasses.replace(env_config, scenario=config.scenario)
    return dataclasses.replace(env_config, scenario=config.scenario, goal_areas=_family(config).goal_areas)


def _family(config: DemoConfig) -> RandomisedScenes | None:
    """The randomised family a demo config records in (None: the paper's fixed scene)."""
    return randomised_scenes(config.scenario)


def _layout(config: DemoConfig, index: int, env) -> tuple[Scenario, int | None]:
    """Demo ``index``'s world: the env's fixed scene, or its layout checked solvable by RRT*."""
    layout_seed = demo_layout_seed(config, index)
    if layout_seed is None:
        return env.scenario, None
    from paper_repro.planning import layouts

    family = _family(config)
    return layouts.solvable_layout(layout_seed, capsule=family.capsule, boxes=family.boxes,
                                   colours=family.colours, gaps=family.gaps).scenario, layout_seed


def _settings(config: DemoConfig, controller: Any, subgoal_reference: str) -> dict[str, Any]:
    """What must match to resume into a folder: the settings, the LL controller (for a learned
    one, its checkpoint's facts) and the HL env's subgoal frame; the number of demos may grow or
    shrink. The scenes' fields, added after the paper's recordings, are left out at their defaults
    so those recordings still resume."""
    described = config_lib.describe(config)
    described.pop("n_episodes")
    described.pop("controller")  # the spec ("default"): the controller it resolves to is compared
    defaults = DemoConfig()
    for name in ("scenario", "layouts"):
        if described[name] == getattr(defaults, name):
            described.pop(name)
    return {"format": ds.FORMAT, "config": described, "ll_controller": controller_name(controller),
            "ll_controller_details": controller_details(controller), "subgoal_reference": subgoal_reference}


def _check_settings(folder: Path, settings: dict[str, Any], overwrite: bool) -> None:
    record = folder / RECORDING_FILE
    files = ds.episode_files(folder) if folder.is_dir() else []
    if overwrite:
        for file in files:
            file.unlink()
        return
    if not record.exists():
        if files:
            raise ds.DatasetError(f"{folder} holds {len(files)} episode files but no {RECORDING_FILE}: not a "
                                  "recording this command made; pass overwrite=True (--overwrite) or another path")
        return
    old = json.loads(record.read_text())
    # Recordings from before the subgoal frame was a choice were made in kit v1's, "pose".
    old_settings = {key: old.get(key, "pose" if key == "subgoal_reference" else None) for key in settings}
    if old_settings != json.loads(json.dumps(settings)):
        changed = sorted(_diff(old_settings, json.loads(json.dumps(settings))))
        raise ds.DatasetError(f"{folder} was recorded with other settings ({', '.join(changed)}); resuming would "
                              "mix them: pass overwrite=True (--overwrite) or choose another path")


def _diff(a: Any, b: Any, prefix: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for key in sorted(set(a) | set(b)):
            out += _diff(a.get(key), b.get(key), f"{prefix}{key}.")
        return out
    return [] if a == b else [f"{prefix[:-1] or 'value'}: {a!r} -> {b!r}"]


def record_demos(config: DemoConfig | None = None, path: str | Path | None = None, overwrite: bool = False,
                 progress: bool = True, env=None) -> dict[str, Any]:
    """Record ``config.n_episodes`` successful expert demos into the folder ``path``; resumes.

    Returns a summary: demos kept, attempts, failures, seconds spent in this call, bytes on disk.
    """
    from tqdm import tqdm

    config = config or DemoConfig.for_scale()
    folder = Path(path) if path is not None else ds.default_demo_path()
    env = env or make_env(config.controller, config.fog_density, config.noise, demo_env_config(config))
    check_conditions(env, config.fog_density, config.noise)
    if (config.scenario != DemoConfig().scenario or randomised_scenes(env.config.scenario) is not None) \
            and config.scenario != env.config.scenario:
        raise ValueError(f"DemoConfig.scenario = {config.scenario!r} but the env flies scenario "
                         f"{env.config.scenario!r}: make it with recorder.demo_env_config(config)")
    controller = controller_name(env.controller)
    settings = _settings(config, env.controller, env.config.subgoal_reference)
    _check_settings(folder, settings, overwrite)
    folder.mkdir(parents=True, exist_ok=True)
    state = {**settings, "failed_attempts": [], "seconds": 0.0}
    if (folder / RECORDING_FILE).exists() and not overwrite:
        previous = json.loads((folder / RECORDING_FILE).read_text())
        state["failed_attempts"] = previous.get("failed_attempts", [])
        state["seconds"] = float(previous.get("seconds", 0.0))
    seconds_before = state["seconds"]
    expert = ScriptedExpert(env.scenario, config.expert)
    fixed_scene = _family(config) is None
    started = time.perf_counter()
    done = {int(f.stem.split("_")[-1]) for f in ds.episode_files(folder)}
    todo = [k for k in range(config.n_episodes) if k not in done]
    failed_attempts = 0
    bar = tqdm(total=config.n_episodes, initial=config.n_episodes - len(todo), desc="expert demos", unit="demo",
               disable=not progress)
    for index in todo:
        scene, layout_seed = _layout(config, index, env)
        if not fixed_scene:
            expert = ScriptedExpert(scene, config.expert)
        for attempt in range(config.max_attempts):
            area, kind, goal, env_seed = demo_goal(config, scene, index, attempt, expert.planner)
            builder, outcome = run_episode(env, expert, goal, env_seed, layout_seed=layout_seed)
            if env.scenario != scene:
                raise RuntimeError(f"demo {index}: the env flew {env.scenario.name}, not the checked {scene.name}")
            if outcome["success"]:
                extra = {} if fixed_scene else {"layout_seed": layout_seed}
                metadata = ds.make_metadata(
                    scenario=env.scenario.name, goal_area=area, goal=env.goal_pose_world.tolist(), seed=env_seed,
                    source="expert", fog_density=config.fog_density, noise=config.noise, success=True,
                    ll_controller=controller, subgoal_reference=env.config.subgoal_reference, goal_kind=kind,
                    demo_index=index, attempt=attempt,
                    demo_seed=config.seed, ll_controller_details=controller_details(env.controller),
                    route_length=float(expert.route.length), **{k: outcome[k] for k in
                                                                  ("reason", "final_distance", "path_length")},
                    **extra,
                )
                ds.write_episode(ds.episode_path(folder, index), builder.build(metadata))
                break
            failed_attempts += 1
            state["failed_attempts"].append({"demo_index": index, "attempt": attempt, "goal_area": area,
                                             **({} if fixed_scene else {"layout_seed": layout_seed}),
                                             "goal_kind": kind, "goal": goal.tolist(), "env_seed": env_seed,
                                             **outcome})
        else:
            bar.write(f"demo {index}: the expert failed all {config.max_attempts} attempts "
                      f"(last: {state['failed_attempts'][-1]['reason']}); it is left out")
        state["seconds"] = seconds_before + time.perf_counter() - started
        atomic.write_json(folder / RECORDING_FILE, state, indent=2, default=_json_default)
        bar.update(1)
        bar.set_postfix(failed_attempts=failed_attempts)
    bar.close()
    atomic.write_json(folder / RECORDING_FILE, state, indent=2, default=_json_default)
    kept = ds.episode_files(folder)
    kept_indices = {int(f.stem.split("_")[-1]) for f in kept}
    return {
        "path": str(folder),
        "demos": len(kept),
        "requested": config.n_episodes,
        "recorded_now": len(todo),
        "failed_attempts_now": failed_attempts,
        "failed_attempts_total": len(state["failed_attempts"]),
        "demos_missing": [k for k in range(config.n_episodes) if k not in kept_indices],
        "seconds": time.perf_counter() - started,
        "seconds_total": state["seconds"],  # over every call that recorded into this folder
        "bytes": ds.dataset_size_bytes(folder),
        "ll_controller": controller,
    }


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if dataclasses.is_dataclass(value):
        return dataclasses.asdict(value)
    raise TypeError(f"not JSON-serialisable: {type(value).__name__}")
