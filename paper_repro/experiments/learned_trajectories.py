"""The learned policy's runs for the trajectory-length table ("our method", 10 runs per goal).

Like-for-like with the RRT* + PD follower: a run starts at the scenario's start, perturbed
by the follower's seeded start offset (so repeated runs differ as the follower's do), and
ends by the follower's rule (``END_RULE``): at the first true 10 Hz pose within
``FollowerConfig.goal_tolerance`` (0.2 m, in the plane) of the exact goal. The HL policy flies
until it is within its own success radius (1.9 m, where its training episodes ended); from
there the goal is within one subgoal (the subgoal bound is also 1.9 m), so the final leg is
that subgoal, executed by the same LL controller. Lengths are summed over the true 10 Hz
positions (``info["ll_poses"]``) up to that pose.

Why the end is checked here at 10 Hz, not by the HL env: the env decides success once per HL
step (2 Hz). Ended that way, a run also counted what it flew in the rest of the HL step after it
was first within 0.2 m of the goal, which the follower's runs never count: 0.05-0.11 m per goal
for the shipped policy. (Depth does not matter here: the runs end within a centimetre of the
goal's depth, ``end_depth_error``.)
"""

from __future__ import annotations

import dataclasses
from typing import Any, Sequence

import numpy as np

from paper_repro.config import FollowerConfig, HighLevelEnvConfig, LearnedRunConfig
from paper_repro.geometry import relative_pose
from paper_repro.scenario import TRAINING

HL_SUCCESS_RADIUS = HighLevelEnvConfig().success_radius
GOAL_TOLERANCE = FollowerConfig().goal_tolerance
END_RULE = f"first 10 Hz pose within {GOAL_TOLERANCE:g} m of the goal in the plane (the follower's rule)"


def available() -> bool:
    """Whether a trained HL policy is there to measure (else the table keeps its rows pending)."""
    from paper_repro.agents.high_level import policy as policy_lib

    try:
        policy_lib.load_policy()
    except FileNotFoundError:
        return False
    return True


def final_leg_action(info: dict) -> np.ndarray:
    """The subgoal straight to the goal (in the env's subgoal frame), keeping the heading."""
    goal = relative_pose(np.asarray(info["goal"]), np.asarray(info["subgoal_frame"]))[:3]
    bound = HighLevelEnvConfig().max_subgoal
    return np.array([*np.clip(goal, -bound, bound), 0.0], np.float32)


def make_env(controller: Any = "default", policy: Any = None):
    """The HL env these runs use: the follower's goal tolerance as success radius, room for the far goal,
    in the subgoal frame the ``policy`` was trained in (when it says: an HL policy does)."""
    from paper_repro.envs.high_level import HighLevelEnv

    config = dataclasses.replace(HighLevelEnvConfig(), success_radius=FollowerConfig().goal_tolerance,
                                 max_episode_steps=LearnedRunConfig().max_hl_steps)
    if hasattr(policy, "env_config"):
        config = policy.env_config(config)
    return HighLevelEnv(config, controller=controller)


def learned_run(env, policy: Any, goal_xyz: Sequence[float], run_seed: int, execution: int) -> dict:
    """One run from the seeded start offset to the exact goal; a function of ``run_seed`` alone."""
    follower = FollowerConfig()
    rng = np.random.default_rng(run_seed)
    start = np.array([*TRAINING.start_position, TRAINING.start_yaw], dtype=np.float64)
    start[:2] += rng.normal(0.0, follower.start_position_sigma, 2)
    start[3] += rng.normal(0.0, follower.start_yaw_sigma)
    obs, info = env.reset(seed=run_seed, options={"goal": list(goal_xyz), "start_pose": start.tolist()})
    if hasattr(policy, "reset"):
        policy.reset(info["pose"], info["goal"])
    goal_xy = np.asarray(goal_xyz, dtype=np.float64)[:2]
    positions, yaws = [np.asarray(info["pose"][:3])], [float(info["pose"][5])]
    reached_hl_radius, reached, hl_steps, terminated, truncated = False, False, 0, False, False
    while not (reached or terminated or truncated):
        if info["distance"] < HL_SUCCESS_RADIUS:
            reached_hl_radius = True
        action = final_leg_action(info) if reached_hl_radius else policy.act(obs, info)
        hl_steps += 0 if reached_hl_radius else 1
        obs, _, terminated, truncated, info = env.step(action)
        for pose in info["ll_poses"]:
            positions.append(np.asarray(pose[:3]))
            yaws.append(float(pose[5]))
            if np.hypot(*(pose[:2] - goal_xy)) < GOAL_TOLERANCE:
                reached = True  # the follower stops here; so does the run (a later collision is not part of it)
                break
    collided = bool(info["collision"]) and not reached
    return {
        "positions": np.array(positions), "yaws": np.round(yaws, 3).tolist(),
        "success": reached,
        "collided": collided, "collision_with": info["collision_with"] if collided else None,
        "reason": "success" if reached else "collision" if collided else "time_limit",
        "seed": int(run_seed), "execution": execution, "path_index": 0, "policy_hl_steps": hl_steps,
        "reached_hl_radius": reached_hl_radius,
        "end_depth_error": round(float(abs(positions[-1][2] - goal_xyz[2])), 4),
    }


def learned_runs(goal_name: str, goal_xyz: Sequence[float], n_runs: int, seed: int, policy: Any = None,
                 controller: Any = "default") -> list[dict]:
    """``n_runs`` runs of the HL + LL policy to an exact goal (run ``e`` seeded ``seed + e``); records
    for ``table_trajectory``, serially (``table_trajectory.measure`` runs them in workers)."""
    from paper_repro.agents.high_level import policy as policy_lib

    policy = policy or policy_lib.load_policy()
    env = make_env(controller, policy)
    try:
        return [learned_run(env, policy, goal_xyz, int(seed) + e, e) for e in range(n_runs)]
    finally:
        env.close()


@dataclasses.dataclass(frozen=True)
class LearnedRun:
    """One run to an exact goal, for a worker: which goal, the run's seed and number."""

    goal: str
    goal_xyz: tuple[float, float, float]
    seed: int
    execution: int


class LearnedWorker:
    """One worker's env and policy: the shipped HL policy, or the scripted expert (``expert``: its config)."""

    def __init__(self, controller: Any = "default", expert: Any = None):
        if expert is not None:
            from paper_repro.demos.expert import ScriptedExpert

            self.policy = ScriptedExpert(TRAINING, expert)
        else:
            from paper_repro.agents.high_level import policy as policy_lib

            self.policy = policy_lib.load_policy()
        self.env = make_env(controller, self.policy)

    def close(self) -> None:
        self.env.close()


def learned_episode(worker: LearnedWorker, spec: LearnedRun) -> dict:
    return learned_run(worker.env, worker.policy, spec.goal_xyz, spec.seed, spec.execution)
