"""What the HL policy sees at one step, and what it decides: one picture for the tutorial.

The HL policy's observation is hard to imagine from its shapes alone, so this draws it:
the 84x84 camera frame, the three stacked sonar frames (oldest first, each in its fan
geometry), and a top-down map with the path so far, the vehicle's pose, the goal with the
1.9 m success radius, and the subgoal the policy just chose (an arrow from the vehicle).
``hl_step`` runs the env to that step; ``draw`` turns its result into one BGR image.
``learning_curve`` draws an HL training run's ``progress.csv``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from paper_repro.config import HighLevelEnvConfig
from paper_repro.geometry import compose_pose
from paper_repro.report import images, plots
from paper_repro.report.topdown import TopDown
from paper_repro.scenario import TRAINING

VEHICLE, SUBGOAL, GOAL, PATH = (40, 160, 40), (200, 80, 30), (40, 40, 220), (120, 120, 120)


@dataclass
class HLStep:
    """One HL decision: the observation it was made from, the pose, the goal and the subgoal."""

    observation: dict[str, np.ndarray]
    pose: np.ndarray  # true world pose [x, y, z, roll, pitch, yaw] when the subgoal was chosen
    goal: np.ndarray  # world goal pose
    subgoal: np.ndarray  # [dx, dy, dz, dpsi] in the heading frame of ``frame``
    path: np.ndarray  # (N, 3) true positions at 10 Hz up to ``pose``
    who: str  # which policy chose the subgoal
    success_radius: float
    frame: np.ndarray  # the env's subgoal frame (info["subgoal_frame"]): where the subgoal is measured from

    def target(self) -> np.ndarray:
        """The world pose the subgoal names."""
        return compose_pose(self.frame, self.subgoal)


def default_policy() -> tuple[Any, str]:
    """The shipped HL policy, or the scripted expert when none is shipped (so the picture always draws)."""
    from paper_repro.agents.high_level import policy as policy_lib

    try:
        return policy_lib.load_policy(), "shipped HL policy"
    except FileNotFoundError:
        from paper_repro.config import DemoConfig
        from paper_repro.demos.expert import ScriptedExpert

        return ScriptedExpert(TRAINING, DemoConfig().expert), "scripted expert (no HL policy shipped)"


def hl_step(goal_area: str = "behind_cone", steps_before: int = 3, seed: int = 0, policy: Any = None,
            who: str | None = None, controller: Any = "default", fog_density: float | None = None,
            noise: str | None = None) -> HLStep:
    """Run ``steps_before`` HL steps (so the three sonar frames differ), then record the next decision."""
    from paper_repro.agents.high_level import evaluate

    if policy is None:
        policy, who = default_policy()
    env_config = policy.env_config() if hasattr(policy, "env_config") else HighLevelEnvConfig()  # the policy's subgoal frame
    env = evaluate.make_env(fog_density=fog_density, noise=noise, controller=controller, env_config=env_config)
    try:
        obs, info = env.reset(seed=seed, options={"goal_area": goal_area})
        if hasattr(policy, "reset"):
            policy.reset(info["pose"], info["goal"])
        path = [np.asarray(info["pose"][:3])]
        for _ in range(steps_before):
            obs, _, terminated, truncated, info = env.step(policy.act(obs, info))
            path += [p[:3] for p in info["ll_poses"]]
            if terminated or truncated:
                break
        subgoal = np.asarray(policy.act(obs, info), dtype=np.float64)
        return HLStep({k: np.asarray(v).copy() for k, v in obs.items()}, np.asarray(info["pose"]),
                      np.asarray(info["goal"]), subgoal, np.array(path), who or type(policy).__name__,
                      env.config.success_radius, np.asarray(info["subgoal_frame"]))
    finally:
        env.close()


def _sonar_panels(sonar: np.ndarray, size: int) -> list[np.ndarray]:
    names = [f"sonar t-{k}" if k else "sonar t (newest)" for k in range(sonar.shape[-1] - 1, -1, -1)]
    return [images.label(images.sonar_fan(sonar[..., i], size=size), name) for i, name in enumerate(names)]


def map_canvas(step: HLStep, width: int = 1000) -> TopDown:
    """A blank map ``width`` pixels wide fitting the scenario, the path and the subgoal's end."""
    points = np.vstack([step.path[:, :2], step.target()[None, :2]])
    x_min, x_max, _, _ = TopDown.around(TRAINING, points=points, margin=1.5, include_unseen=False).bounds
    return TopDown.around(TRAINING, points=points, margin=1.5, pixels_per_metre=width / (x_max - x_min),
                          include_unseen=False)


def topdown(step: HLStep, width: int = 1000) -> np.ndarray:
    """The map (``width`` pixels wide): obstacles, goal areas, the path so far, the vehicle's
    heading and the chosen subgoal."""
    target = step.target()
    canvas = map_canvas(step, width)
    canvas.draw_grid(1.0).draw_scenario(TRAINING, include_unseen=False)
    canvas.draw_polyline(step.path, PATH, 2)
    goal_px, vehicle_px = canvas.to_pixels(step.goal[:2]), canvas.to_pixels(step.pose[:2])
    cv2.circle(canvas.image, tuple(int(v) for v in goal_px), int(step.success_radius * canvas.scale), GOAL, 1,
               cv2.LINE_AA)
    canvas.draw_point(step.goal[:2], GOAL, radius=5)
    nose = step.pose[:2] + 0.8 * np.array([np.cos(step.pose[5]), np.sin(step.pose[5])])
    cv2.arrowedLine(canvas.image, tuple(int(v) for v in vehicle_px), tuple(int(v) for v in canvas.to_pixels(nose)),
                    VEHICLE, 3, cv2.LINE_AA, tipLength=0.35)
    cv2.arrowedLine(canvas.image, tuple(int(v) for v in vehicle_px), tuple(int(v) for v in canvas.to_pixels(target[:2])),
                    SUBGOAL, 2, cv2.LINE_AA, tipLength=0.2)
    canvas.draw_point(target[:2], SUBGOAL, radius=4)
    canvas.draw_title(f"subgoal [dx dy dz dpsi] = {np.round(step.subgoal, 2).tolist()} ({step.who})")
    canvas.draw_legend([("vehicle (nose)", VEHICLE), ("subgoal", SUBGOAL), ("goal, 1.9 m radius", GOAL),
                        ("path so far", PATH)])
    return canvas.image


def draw(step: HLStep, panel: int = 252) -> np.ndarray:
    """One image: camera and the three sonar frames on top, the top-down map with the subgoal below."""
    camera = images.label(cv2.resize(images.rgb_to_bgr(step.observation["camera"]), (panel, panel),
                                     interpolation=cv2.INTER_NEAREST), "camera 84x84")
    top = images.tile([camera, *_sonar_panels(step.observation["sonar"], panel)])
    state = step.observation["state"].astype(np.float64)
    caption = (f"state (21 numbers): body velocity u, v, w = {np.round(state[:3], 2).tolist()} m/s; "
               f"goal in the body frame x, y, z = {np.round(state[9:12], 2).tolist()} m")
    top = plots.stack([top, images.label(np.full((4, top.shape[1], 3), 255, np.uint8), caption)])
    return plots.stack([top, topdown(step, width=int(0.7 * top.shape[1]))], gap=6)


def shipped_run_progress() -> list[dict[str, float]] | None:
    """The ``progress.csv`` of the run the shipped HL policy came from (its manifest names the run),
    or None: run folders (``data/runs/``) are not committed, so a fresh clone has none."""
    import json

    from paper_repro import paths
    from paper_repro.agents.high_level import policy as policy_lib, train

    manifest = policy_lib.shipped_dir() / "manifest.json"
    if not manifest.exists():
        return None
    run = json.loads(manifest.read_text()).get("run")
    progress = paths.root() / run / "progress.csv" if run else None
    return train.read_progress(progress) if progress is not None and progress.exists() else None


def learning_curve(rows: list[dict[str, float]], title: str = "HL RLPD training") -> np.ndarray:
    """Success rate of the periodic evaluations and of the training episodes against env steps."""
    steps = [r["env_steps"] for r in rows]
    series = [plots.Series(steps, [r["eval_success_rate"] for r in rows], "evaluation episodes", plots.BLUE),
              plots.Series(steps, [r["train_success_rate"] for r in rows], "training episodes", plots.color(4),
                           dashed=True)]
    return plots.line_plot(series, title=f"{title}: success rate", xlabel="env steps (HL, 2 Hz)",
                           ylabel="success rate", ylim=(0.0, 1.05), size=(640, 300))
