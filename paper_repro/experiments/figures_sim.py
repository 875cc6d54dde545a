"""Figures of the simulation-environment section, one function per figure (OpenCV PNGs).

- ``figure_scenario``: the training scenario from above, start and goal areas (fog removed).
- ``figure_auv_frame``: the vehicle's FLU frame with its 8 thrusters and the paper's numbering.
- ``figure_camera_fog``: the forward camera at fog 0, 0.03 (training) and 0.1 (test), 2, 5 and 10 m
  from the cone; ``camera_fog_image``: one row of densities from one pose (notebooks).
- ``figure_sonar_noise``: one sonar frame without and with the paper's noise, HoloOcean's model (the
  default) beside the kit's first one; ``sonar_noise_image``: one row of noise presets (notebooks).
- ``manoeuvre``: a short manoeuvre with a chosen LL controller, and ``manoeuvre_plot`` of it.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from paper_repro import paths, scenario
from paper_repro.config import SONAR_MODELS, CameraConfig, NoiseConfig, SimConfig, SonarConfig
from paper_repro.report import images
from paper_repro.sim import vehicle, views
from paper_repro.sim.task import make_environment


def _world(scene=scenario.TRAINING, config: SimConfig = SimConfig(), seed: int = 0, pose=None):
    env = make_environment(scene, config, seed=seed)
    if pose is not None:
        env.task.start_pose = np.asarray(pose, dtype=float)
    env.reset()
    return env


def figure_scenario(path: Path | None = None) -> Path:
    """Overhead render with the start (green) and goal areas (red: seen, magenta: unseen)."""
    env = _world()
    center, distance, size = np.array([11.0, 1.0, 0.0]), 36.0, (800, 640)
    image = images.rgb_to_bgr(views.overhead_view(env.physics, center, distance, *size))
    # Pixel scale of the overhead camera: height covers 2 d tan(fovy / 2) metres.
    fovy = np.deg2rad(env.physics.model.vis.global_.fovy)
    metres_per_pixel = 2 * distance * np.tan(fovy / 2) / size[1]

    def px(x, y):
        return (int(size[0] / 2 + (x - center[0]) / metres_per_pixel), int(size[1] / 2 - (y - center[1]) / metres_per_pixel))

    for area in scenario.TRAINING.goal_areas:
        (cx, cy, _), (hx, hy, _) = area.center, area.half_extents
        colour = (40, 40, 220) if area.seen else (200, 60, 200)
        cv2.rectangle(image, px(cx - hx, cy + hy), px(cx + hx, cy - hy), colour, 2)
        cv2.circle(image, px(cx, cy), 5, colour, -1)
        cv2.putText(image, area.name, px(cx - hx, cy - hy - 0.5), cv2.FONT_HERSHEY_SIMPLEX, 0.45, colour, 1,
                    cv2.LINE_AA)
    sx, sy, _ = scenario.TRAINING.start_position
    cv2.circle(image, px(sx, sy), 8, (40, 180, 40), -1)
    cv2.putText(image, "start", px(sx - 1, sy - 1.2), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (40, 180, 40), 1, cv2.LINE_AA)
    return images.save_png(image, path or paths.figures_dir() / "training_scenario.png")


def figure_auv_frame(path: Path | None = None, scale: float = 700.0) -> Path:
    """Top view of the vehicle: hull, thrusters (paper's T1..T8), thrust directions, FLU axes."""
    size = 560
    image = np.full((size + 60, size, 3), 255, np.uint8)
    origin = np.array([size / 2, size / 2 + 20])

    def px(xy):  # body x forward = up in the picture, body y left = left
        return tuple(int(v) for v in origin + np.array([-xy[1], -xy[0]]) * scale)

    hx, hy = vehicle.HULL_SIZE[0] / 2, vehicle.HULL_SIZE[1] / 2
    cv2.rectangle(image, px((hx, hy)), px((-hx, -hy)), (200, 200, 200), -1)
    cv2.rectangle(image, px((hx, hy)), px((-hx, -hy)), (90, 90, 90), 2)
    paper_number = {physical: i + 1 for i, physical in enumerate(vehicle.PAPER_TO_PHYSICAL)}
    for index, (position, direction) in enumerate(zip(vehicle.THRUSTER_POSITIONS, vehicle.THRUSTER_DIRECTIONS)):
        p = px(position[:2])
        if index < 4:  # vertical: a circle (thrust up, out of the page)
            cv2.circle(image, p, 14, (60, 60, 200), 2)
            cv2.circle(image, p, 3, (60, 60, 200), -1)
            offset = (-34, -18)
        else:
            tip = px(position[:2] + 0.12 * direction[:2])
            cv2.arrowedLine(image, p, tip, (200, 90, 30), 3, cv2.LINE_AA, tipLength=0.3)
            offset = (8, 22)
        cv2.putText(image, f"T{paper_number[index]}", (p[0] + offset[0], p[1] + offset[1]), cv2.FONT_HERSHEY_SIMPLEX,
                    0.6, (0, 0, 0), 2, cv2.LINE_AA)
    o = px((0, 0))
    cv2.arrowedLine(image, o, px((0.22, 0)), (0, 0, 220), 3, cv2.LINE_AA, tipLength=0.2)
    cv2.arrowedLine(image, o, px((0, 0.22)), (0, 160, 0), 3, cv2.LINE_AA, tipLength=0.2)
    cv2.circle(image, o, 7, (220, 0, 0), 2)
    cv2.circle(image, o, 2, (220, 0, 0), -1)
    cv2.putText(image, "x (forward)", (px((0.24, 0))[0] - 50, px((0.24, 0))[1] - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.55,
                (0, 0, 220), 1, cv2.LINE_AA)
    cv2.putText(image, "y (left)", (px((0, 0.24))[0] - 70, px((0, 0.24))[1] + 5), cv2.FONT_HERSHEY_SIMPLEX, 0.55,
                (0, 160, 0), 1, cv2.LINE_AA)
    cv2.putText(image, "z up (out of page)", (o[0] + 12, o[1] + 30), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (220, 0, 0), 1,
                cv2.LINE_AA)
    lines = ["T1-T4: vertical (circles), T5-T8: horizontal at 45 deg (arrows = +thrust)",
             "T5=Tx-Tpsi+Ty  T6=Tx-Tpsi-Ty  T7=Tx+Tpsi-Ty  T8=Tx+Tpsi+Ty"]
    for i, text in enumerate(lines):
        cv2.putText(image, text, (10, size + 20 + 20 * i), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    return images.save_png(image, path or paths.figures_dir() / "auv_frame.png")


def camera_at_fog(density: float, pose=(3.0, 0.0, 2.0, 0.0, 0.0, 0.0)) -> np.ndarray:
    """The forward camera (RGB uint8) at a fog density, looking at the cone."""
    env = _world(config=SimConfig(camera=CameraConfig(fog_density=density)), pose=pose)
    return env.task.read_camera(env.physics)


def pose_facing_cone(distance: float, height: float = 2.0) -> tuple[float, ...]:
    """A pose ``distance`` metres in front of the cone's surface at ``height``, facing it."""
    cone = scenario.CONE
    radius, cone_height = cone.size
    surface = radius * (1.0 - height / cone_height)  # the cone's radius at that height
    return (cone.position[0] - surface - distance, cone.position[1], height, 0.0, 0.0, 0.0)


def camera_fog_image(densities=(0.03, 0.1), pose=(3.0, 0.0, 2.0, 0.0, 0.0, 0.0)) -> np.ndarray:
    """Camera views side by side from one pose, one per fog density, each captioned with its density."""
    panels = [images.label(images.enlarge(images.rgb_to_bgr(camera_at_fog(d, pose))), f"fog {d}") for d in densities]
    return images.tile(panels)


def figure_camera_fog(path: Path | None = None, densities=(0.0, 0.03, 0.1), distances=(2.0, 5.0, 10.0)) -> Path:
    """The camera at each fog density (rows) and distance from the cone (columns)."""
    rows = []
    for density in densities:
        panels = [images.label(images.enlarge(images.rgb_to_bgr(camera_at_fog(density, pose_facing_cone(d)))),
                               f"fog {density}, {d:g} m") for d in distances]
        rows.append(images.tile(panels))
    return images.save_png(images.stack(rows), path or paths.figures_dir() / "camera_fog.png")


def sonar_frames(noise: NoiseConfig, pose=(3.0, 0.0, 2.0, 0.0, 0.0, 0.0), seed: int = 0,
                 sonar: SonarConfig = SonarConfig()) -> np.ndarray:
    """One sonar frame at ``pose`` with the given noise and sonar model."""
    env = _world(config=SimConfig(noise=noise, sonar=sonar), pose=pose, seed=seed)
    return env.task.read_sonar(env.physics, env.random_state)


def sonar_noise_image(presets=("none", "paper"), captions=None, sonar: SonarConfig = SonarConfig()) -> np.ndarray:
    """Sonar fans side by side from one pose, one per noise preset (``config.NOISE_PRESETS`` names)."""
    captions = captions or [f"FLS, noise preset '{name}'" for name in presets]
    panels = [images.label(images.sonar_fan(sonar_frames(NoiseConfig.preset(name), sonar=sonar), sonar), caption)
              for name, caption in zip(presets, captions)]
    return images.tile(panels)


def figure_sonar_noise(path: Path | None = None, models=SONAR_MODELS) -> Path:
    """The sonar fan without noise and with the paper's sonar noise, one row per sonar model."""
    rows = [sonar_noise_image(("none", "paper"), (f"{model} model, no noise", f"{model} model, the paper's noise"),
                              SonarConfig.for_model(model)) for model in models]
    return images.save_png(images.stack(rows), path or paths.figures_dir() / "sonar_noise.png")


def manoeuvre(goal=(2.0, 1.5, 0.5, 1.2), seconds: float = 8.0, controller: str = "pd") -> dict[str, np.ndarray]:
    """Drive to a goal [x, y, z, yaw] (relative to the start) at 10 Hz with a controller
    (``control.resolve_controller`` names: "pd", or "learned" for the shipped SAC+HER policy)."""
    from paper_repro.control import resolve_controller
    from paper_repro.envs.low_level import LowLevelEnv

    env = LowLevelEnv()
    obs, info = env.reset(seed=0, options={"goal": list(goal)})
    controller = resolve_controller(controller)
    poses, commands = [info["pose"]], []
    for _ in range(int(seconds * 10)):
        command = controller.act(obs)
        obs, _, _, _, info = env.step(command)
        poses.append(info["pose"])
        commands.append(command)
    env.close()
    return {"time": np.arange(len(poses)) / 10.0, "pose": np.array(poses), "command": np.array(commands),
            "goal": np.asarray(goal), "final_position_error": info["position_error"],
            "final_yaw_error": info["yaw_error"]}


def manoeuvre_plot(run: dict[str, np.ndarray], title: str = "manoeuvre") -> np.ndarray:
    """x, y, z (relative to the start) and yaw of a :func:`manoeuvre` run against time, with
    the goal's values as dashed lines, so overshoot and settling show at a glance."""
    from paper_repro.report import plots

    start = np.array([*scenario.OPEN_WATER.start_position, 0.0, 0.0, 0.0])
    columns = (("x", 0), ("y", 1), ("z", 2), ("yaw", 5))
    series = []
    for i, (name, column) in enumerate(columns):
        series.append(plots.Series(run["time"], run["pose"][:, column] - start[column], name, plots.color(i),
                                   markers=False))
        series.append(plots.Series(run["time"][[0, -1]], [run["goal"][min(i, 3)]] * 2, "", plots.color(i),
                                   dashed=True, markers=False))
    return plots.line_plot(series, title=f"{title}: pose against time (dashed: the goal)", xlabel="time (s)",
                           ylabel="m from the start (yaw: rad)", size=(640, 320), legend="lower right")
