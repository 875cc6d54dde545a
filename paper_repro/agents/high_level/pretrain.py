"""``make pretrain-encoder``: pretrain the two ResNet-10 trunks on simulator imagery.

No weights can be downloaded here, so the trunks learn from frames the kit renders itself,
with a pretext task whose labels the simulator provides (no outside labels): from random
poses in the training scenario and in open water, fog drawn per frame,

  * camera -> a coarse 6x6 map of the distance along each pixel's ray (clipped at 20 m) and
    a 6x6 map of the fraction of pixels that show an obstacle (MuJoCo's segmentation pass);
  * sonar stack (3 frames along a random short motion) -> the nearest obstacle's range in
    24 azimuth sectors across the sonar's 120 degrees (a ray fan that ignores the seafloor),
    the altitude, and the motion itself (surge, sway, yaw rate), which only the stack shows.

With ``PretrainConfig.scenes="randomised"`` the scene frames come from randomised layouts
(``scenario.random_layout``, training seeds only) instead of the paper's one scene, a new layout
every ``layout_block`` frames, so the trunks see the imagery the randomised HL policy trains on.

Both are what obstacle avoidance needs: where things are and how far, and how the vehicle is
moving. Each trunk (with its frozen ``reduce`` projection) feeds a small MLP head that reads
the whole reduced map, so the spatial layout must survive the projection; the heads are
thrown away afterwards. Frames are DrQ-shifted while training. The dataset is generated
once and cached; training checkpoints every epoch and resumes.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from pathlib import Path
from typing import Any

import flax.linen as nn
import jax
import jax.numpy as jnp
import numpy as np
import optax

from paper_repro import atomic, paths
from paper_repro.agents.high_level import augment, encoder
from paper_repro.config import PretrainConfig, SimConfig, describe

DEPTH_GRID = 6
SONAR_SECTORS = 24
MAX_DEPTH = 20.0
CAMERA_TARGETS = 2 * DEPTH_GRID * DEPTH_GRID
SONAR_TARGETS = SONAR_SECTORS + 1 + 3
# World x and y (m) the poses of randomised scenes are drawn from: the layouts' obstacles stand up
# to 14 m from a start within 2 m of the origin, in every direction, and their goals up to ~22 m.
RANDOMISED_POSE_RANGE = (-24.0, 24.0)


# ---------------------------------------------------------------------- the imagery


class PretextRenderer:
    """Puts the vehicle at a pose in a scenario and renders frames with their pretext labels."""

    def __init__(self, scenario_name, sim: SimConfig = SimConfig()):
        import mujoco

        from paper_repro import rendering
        from paper_repro.scenario import get_scenario
        from paper_repro.sim.task import CAMERA_NAME_IN_MODEL, make_environment

        rendering.configure_headless_gl()  # before MuJoCo renders (a no-op when the package already did)
        self.scenario = get_scenario(scenario_name) if isinstance(scenario_name, str) else scenario_name
        self.sim = sim
        self.env = make_environment(self.scenario, sim, seed=0)
        self.env.reset()
        self.task = self.env.task
        physics = self.env.physics
        model = physics.model.ptr
        self._mujoco = mujoco
        self._seg = mujoco.Renderer(model, sim.camera.height, sim.camera.width)
        self._seg.enable_segmentation_rendering()
        self._camera_name = CAMERA_NAME_IN_MODEL
        self.obstacle_geoms = np.array([int(physics.bind(p.geom).element_id) for p in self.task.props], np.int64)
        half = math.radians(sim.sonar.azimuth_deg) / 2.0
        azimuths = np.linspace(half, -half, SONAR_SECTORS * 4)  # 4 rays per sector, left to right
        elevations = np.radians([-8.0, 0.0, 8.0]) - math.radians(sim.sonar.tilt_deg)
        az, el = np.meshgrid(azimuths, elevations, indexing="ij")
        self._ray_dirs = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], -1).reshape(-1, 3)
        self._ray_sector = np.repeat(np.arange(SONAR_SECTORS), 4 * len(elevations))
        self._rays = len(self._ray_dirs)

    def close(self) -> None:
        """Free both renderers (GL contexts) and the physics."""
        self._seg.close()
        self.task.close_camera()
        self.env.close()

    def set_pose(self, pose: np.ndarray) -> None:
        from paper_repro import geometry

        physics = self.env.physics
        self.task.auv.set_pose(physics, position=pose[:3], quaternion=geometry.euler_to_quat(*pose[3:]))
        self.task.auv.set_velocity(physics, velocity=np.zeros(3), angular_velocity=np.zeros(3))
        physics.forward()

    def camera(self, fog_density: float) -> tuple[np.ndarray, np.ndarray]:
        """(fogged uint8 image, camera labels: coarse distance map and obstacle fraction map)."""
        from paper_repro.sim import fog

        physics = self.env.physics
        rgb, distance = self.task.clear_image(physics)
        image = fog.apply_camera_fog(rgb, distance, fog_density, self.sim.camera)
        self._seg.update_scene(physics.data.ptr, self._camera_name)
        seg = self._seg.render()
        obstacle = (seg[..., 1] == int(self._mujoco.mjtObj.mjOBJ_GEOM)) & np.isin(seg[..., 0], self.obstacle_geoms)
        depth = np.minimum(np.nan_to_num(distance, posinf=MAX_DEPTH), MAX_DEPTH) / MAX_DEPTH
        labels = np.concatenate([_pool(depth, DEPTH_GRID), _pool(obstacle.astype(np.float64), DEPTH_GRID)])
        return image, labels.astype(np.float32)

    def sonar_frame(self) -> np.ndarray:
        return self.task.read_sonar(self.env.physics, self.env.random_state)

    def sonar_labels(self, pose: np.ndarray, motion: np.ndarray) -> np.ndarray:
        """Nearest obstacle per azimuth sector (ray fan at the sonar's tilt, seafloor ignored) / max range,
        altitude / 5 m, and the motion (surge, sway, yaw rate) scaled to about [-1, 1]."""
        physics = self.env.physics
        rotation = self.task.auv.rotation(physics)
        dirs = self._ray_dirs @ rotation.T
        geom = np.empty(self._rays, np.int32)
        dist = np.empty(self._rays)
        max_range = self.sim.sonar.max_range
        self._mujoco.mj_multiRay(physics.model.ptr, physics.data.ptr, np.asarray(pose[:3], np.float64),
                                 dirs.reshape(-1), np.array([1, 0, 0, 0, 0, 0], np.uint8), 1, -1, geom, dist, None,
                                 self._rays, max_range)
        hit = np.isin(geom, self.obstacle_geoms) & (dist >= 0)
        ranges = np.where(hit, dist, max_range)
        sector = np.full(SONAR_SECTORS, max_range)
        np.minimum.at(sector, self._ray_sector, ranges)
        scaled_motion = motion / np.array([1.0, 0.5, 0.4])
        return np.concatenate([sector / max_range, [pose[2] / 5.0], scaled_motion]).astype(np.float32)


def _pool(image: np.ndarray, grid: int) -> np.ndarray:
    h, w = image.shape
    rows = np.array_split(np.arange(h), grid)
    cols = np.array_split(np.arange(w), grid)
    return np.array([image[np.ix_(r, c)].mean() for r in rows for c in cols])


def sample_pose(rng: np.random.Generator, scenario, config: PretrainConfig) -> np.ndarray:
    """A free pose clear of every obstacle by ``min_clearance``: half of them within sonar range of
    one obstacle, the rest anywhere in the box around the scene; facing an obstacle (+-1 rad)
    most of the time, so that obstacles are in view often enough to learn from."""
    near = bool(scenario.obstacles) and rng.random() < 0.5
    for _ in range(1000):
        if near:  # within sonar range of one obstacle (the sonar sees 10 m)
            obstacle = scenario.obstacles[rng.integers(len(scenario.obstacles))]
            angle, radius = rng.uniform(-math.pi, math.pi), max(obstacle.size[:2]) + rng.uniform(0.5, 8.0)
            x = obstacle.position[0] + radius * math.cos(angle)
            y = obstacle.position[1] + radius * math.sin(angle)
        else:
            x = rng.uniform(*config.x_range)
            y = rng.uniform(*config.y_range)
        z = rng.uniform(*config.z_range)
        if scenario.obstacles:
            tall = max(o.height for o in scenario.obstacles)
            if z < tall + config.min_clearance and scenario.clearance(np.array([[x, y]]))[0] < config.min_clearance:
                continue
        if near or (scenario.obstacles and rng.random() < 0.5):
            target = (obstacle if near else scenario.obstacles[rng.integers(len(scenario.obstacles))]).position
            yaw = math.atan2(target[1] - y, target[0] - x) + rng.uniform(-1.0, 1.0)
        else:
            yaw = rng.uniform(-math.pi, math.pi)
        roll, pitch = rng.normal(0.0, 0.03, size=2)
        return np.array([x, y, z, roll, pitch, yaw])
    raise RuntimeError("could not find a free pose in 1000 tries; widen PretrainConfig's ranges")


def _offset_pose(pose: np.ndarray, motion: np.ndarray, dt: float) -> np.ndarray:
    """The pose ``dt`` seconds earlier for a body-frame motion (surge, sway, yaw rate)."""
    yaw = pose[5]
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = motion[0] * dt, motion[1] * dt
    out = pose.copy()
    out[0] -= c * dx - s * dy
    out[1] -= s * dx + c * dy
    out[5] -= motion[2] * dt
    return out


def generate(config: PretrainConfig, progress: bool = True) -> dict[str, np.ndarray]:
    """``config.frames`` labelled frames (camera uint8, sonar uint8 stacks, labels), seeded."""
    from tqdm import tqdm

    rng = np.random.default_rng(config.seed)
    renderers = {name: PretextRenderer(name) for name in ("training", "open_water")} \
        if config.scenes == "training" else {"open_water": PretextRenderer("open_water")}
    n = config.frames
    out = {"camera": np.zeros((n, 84, 84, 3), np.uint8), "sonar": np.zeros((n, 100, 100, 3), np.uint8),
           "camera_labels": np.zeros((n, CAMERA_TARGETS), np.float32),
           "sonar_labels": np.zeros((n, SONAR_TARGETS), np.float32)}
    for i in tqdm(range(n), desc="pretext frames", unit="frame", disable=not progress):
        if config.scenes != "training" and i % config.layout_block == 0:
            if "training" in renderers:
                renderers.pop("training").close()
            renderers["training"] = PretextRenderer(block_layout(config, i // config.layout_block))
        renderer = renderers["open_water" if rng.random() < config.open_water_fraction else "training"]
        pose = sample_pose(rng, renderer.scenario, config)
        motion = rng.uniform([-0.3, -0.5, -0.4], [1.0, 0.5, 0.4])
        frames = []
        for back in (2, 1, 0):  # oldest first, one HL step (0.5 s) apart
            renderer.set_pose(_offset_pose(pose, motion, 0.5 * back))
            frames.append(renderer.sonar_frame())
        out["sonar"][i] = np.round(np.clip(np.stack(frames, -1), 0, 1) * 255).astype(np.uint8)
        out["camera"][i], out["camera_labels"][i] = renderer.camera(rng.uniform(*config.fog_range))
        out["sonar_labels"][i] = renderer.sonar_labels(pose, motion)
    for renderer in renderers.values():
        renderer.close()
    return out


def block_layout(config: PretrainConfig, block: int):
    """The randomised layout of frame block ``block``: seed ``block % N`` for ``randomised_<N>``, else
    a training seed drawn from ``(config.seed, block)``."""
    from paper_repro.scenario import HELD_OUT_LAYOUT_SEED, randomised_scenes

    family = randomised_scenes(config.scenes)
    if family.layouts:
        return family.layout(block % family.layouts)
    rng = np.random.default_rng(np.random.SeedSequence([config.seed, block]))
    return family.layout(int(rng.integers(HELD_OUT_LAYOUT_SEED)))


def dataset_path(config: PretrainConfig) -> Path:
    key = encoder.config_hash(dataclasses.replace(config, epochs=1, batch_size=2, learning_rate=1e-3).hashed())
    return paths.build_dir() / "pretext" / f"frames_{key}.npz"


def load_or_generate(config: PretrainConfig, progress: bool = True) -> dict[str, np.ndarray]:
    path = dataset_path(config)
    if path.exists():
        with np.load(path) as data:
            return {k: data[k] for k in data.files}
    data = generate(config, progress)
    with atomic.replacing(path) as temporary, open(temporary, "wb") as handle:
        np.savez(handle, **data)
    return data


# ---------------------------------------------------------------------- the model


class PretextHead(nn.Module):
    """Reads the whole reduced feature map: flatten -> Dense 256 -> relu -> Dense targets."""

    targets: int
    label_mean: tuple[float, ...] | None = None  # output bias at init: start at the mean predictor

    @nn.compact
    def __call__(self, features):
        x = nn.LayerNorm()(features.reshape(features.shape[0], -1))
        x = nn.relu(nn.Dense(256)(x))
        mean = np.zeros(self.targets, np.float32) if self.label_mean is None else np.asarray(self.label_mean, np.float32)
        return nn.Dense(self.targets, kernel_init=nn.initializers.zeros,
                        bias_init=lambda *_: jnp.asarray(mean))(x)


class PretextModel(nn.Module):
    trunk_config: Any
    camera_mean: tuple[float, ...] | None = None
    sonar_mean: tuple[float, ...] | None = None

    def setup(self):
        self.trunks = {k: encoder.make_trunk(self.trunk_config) for k in encoder.IMAGE_KEYS}
        self.heads = {"camera": PretextHead(CAMERA_TARGETS, self.camera_mean),
                      "sonar": PretextHead(SONAR_TARGETS, self.sonar_mean)}

    def __call__(self, camera, sonar):
        return (self.heads["camera"](self.trunks["camera"](camera)),
                self.heads["sonar"](self.trunks["sonar"](sonar)))


def _trunk_subtree(params: dict) -> dict:
    return {k: params["trunks_" + k] for k in encoder.IMAGE_KEYS}


def train(config: PretrainConfig | None = None, output: str | Path | None = None, progress: bool = True) -> dict:
    """Generate (or load) the pretext frames, train, write the float16 trunk file; returns metrics."""
    from tqdm import tqdm

    config = config or PretrainConfig.for_scale()
    trunk_config = config.trunk
    output = Path(output) if output else encoder.output_encoder_path()
    started = time.perf_counter()
    data = load_or_generate(config, progress)
    n = len(data["camera"])
    n_val = max(1, int(round(config.validation_fraction * n)))
    order = np.random.default_rng(config.seed).permutation(n)
    val_idx, train_idx = order[:n_val], order[n_val:]
    model = PretextModel(trunk_config, tuple(data["camera_labels"][train_idx].mean(0).tolist()),
                         tuple(data["sonar_labels"][train_idx].mean(0).tolist()))
    key = jax.random.PRNGKey(config.seed)
    params = model.init(key, jnp.zeros((1, 84, 84, 3), jnp.uint8), jnp.zeros((1, 100, 100, 3), jnp.float32))["params"]
    steps_per_epoch = max(1, len(train_idx) // config.batch_size)
    total = steps_per_epoch * config.epochs
    schedule = optax.cosine_decay_schedule(config.learning_rate, max(total, 1))
    tx = optax.adamw(schedule, weight_decay=1e-4)
    opt_state = tx.init(params)

    def loss_fn(params, camera, sonar, cam_y, son_y):
        cam_p, son_p = model.apply({"params": params}, camera, sonar)
        cam_loss, son_loss = jnp.mean((cam_p - cam_y) ** 2), jnp.mean((son_p - son_y) ** 2)
        return cam_loss + son_loss, (cam_loss, son_loss)

    @jax.jit
    def step(params, opt_state, camera, sonar, cam_y, son_y, key):
        k1, k2 = jax.random.split(key)
        camera = augment.drq_shift(k1, camera, 4)
        sonar = augment.drq_shift(k2, sonar, 4)
        (loss, parts), grads = jax.value_and_grad(loss_fn, has_aux=True)(params, camera, sonar, cam_y, son_y)
        updates, opt_state = tx.update(grads, opt_state, params)
        return optax.apply_updates(params, updates), opt_state, parts

    @jax.jit
    def evaluate(params, camera, sonar, cam_y, son_y):
        return loss_fn(params, camera, sonar, cam_y, son_y)[1]

    def batch(idx):
        return (data["camera"][idx], data["sonar"][idx].astype(np.float32) / 255.0,
                data["camera_labels"][idx], data["sonar_labels"][idx])

    def validation(params):
        parts = [evaluate(params, *batch(val_idx[i:i + config.batch_size]))
                 for i in range(0, len(val_idx) - config.batch_size + 1, config.batch_size)] or \
                [evaluate(params, *batch(val_idx))]
        cam, son = np.mean([float(p[0]) for p in parts]), np.mean([float(p[1]) for p in parts])
        return {"camera_mse": float(cam), "sonar_mse": float(son)}

    # Baseline: predicting each label's training mean (what a useless trunk reaches).
    baseline = {"camera_mse": float(np.mean((data["camera_labels"][val_idx] - data["camera_labels"][train_idx].mean(0)) ** 2)),
                "sonar_mse": float(np.mean((data["sonar_labels"][val_idx] - data["sonar_labels"][train_idx].mean(0)) ** 2))}
    state_path = output.with_name("pretrain_state.npz")
    history: list[dict] = []
    first_epoch = 0
    if state_path.exists():  # resume after the last finished epoch
        with np.load(state_path, allow_pickle=False) as saved:
            meta = json.loads(str(saved["__meta__"]))
            if meta["config_hash"] == encoder.config_hash(config.hashed()):
                flat = {k: saved[k] for k in saved.files if k != "__meta__"}
                restored = encoder.unflatten(flat)
                params = jax.tree_util.tree_map(jnp.asarray, restored["params"])
                opt_state = jax.tree_util.tree_unflatten(jax.tree_util.tree_structure(opt_state),
                                                         [jnp.asarray(restored["opt"][str(i)])
                                                          for i in range(len(jax.tree_util.tree_leaves(opt_state)))])
                first_epoch, history = meta["epoch"], meta["history"]
    rng = np.random.default_rng(config.seed + 1)
    for _ in range(first_epoch):
        rng.permutation(train_idx)
    for epoch in range(first_epoch, config.epochs):
        perm = rng.permutation(train_idx)
        bar = tqdm(range(steps_per_epoch), desc=f"pretrain epoch {epoch + 1}/{config.epochs}", unit="batch",
                   disable=not progress)
        cam_sum = son_sum = 0.0
        for s in bar:
            idx = np.sort(perm[s * config.batch_size:(s + 1) * config.batch_size])
            key, sub = jax.random.split(jax.random.fold_in(jax.random.PRNGKey(config.seed), epoch * steps_per_epoch + s))
            params, opt_state, (cam_loss, son_loss) = step(params, opt_state, *batch(idx), sub)
            cam_sum, son_sum = cam_sum + float(cam_loss), son_sum + float(son_loss)
            bar.set_postfix(camera=f"{cam_sum / (s + 1):.4f}", sonar=f"{son_sum / (s + 1):.4f}")
        bar.close()
        record = {"epoch": epoch + 1, "train_camera_mse": cam_sum / steps_per_epoch,
                  "train_sonar_mse": son_sum / steps_per_epoch, **validation(params),
                  "seconds": time.perf_counter() - started}
        history.append(record)
        flat = encoder.flatten({"params": jax.tree_util.tree_map(np.asarray, params),
                                "opt": {str(i): np.asarray(x) for i, x in enumerate(jax.tree_util.tree_leaves(opt_state))}})
        meta = {"config_hash": encoder.config_hash(config.hashed()), "epoch": epoch + 1, "history": history}
        output.parent.mkdir(parents=True, exist_ok=True)
        with atomic.replacing(state_path) as temporary, open(temporary, "wb") as handle:
            np.savez(handle, __meta__=np.array(json.dumps(meta)), **flat)
    metrics = {"frames": n, "validation_frames": int(n_val), "epochs": config.epochs, "history": history,
               "baseline_mean_predictor": baseline, "final": history[-1] if history else {},
               "seconds": time.perf_counter() - started, "config": describe(config)}
    encoder.save_trunk(output, _trunk_subtree(jax.tree_util.tree_map(np.asarray, params)), trunk_config,
                       source="pretrained", pretext=metrics)
    atomic.write_json(output.with_name("encoder.json"), metrics, indent=2)
    state_path.unlink(missing_ok=True)
    return metrics


def randomised_output_path(scenes: str) -> Path:
    """Where the trunk pretrained on randomised ``scenes`` goes: beside the paper's, never over it
    (``data/checkpoints/encoder_<scenes>/encoder.npz``)."""
    return paths.checkpoints_dir() / f"encoder_{scenes}" / encoder.ENCODER_FILE


def config_for_scenes(scenes: str = "training", **overrides: Any) -> PretrainConfig:
    """The scale's pretraining config on ``scenes``; randomised scenes draw poses over their layouts."""
    if scenes != "training":
        overrides.setdefault("x_range", RANDOMISED_POSE_RANGE)
        overrides.setdefault("y_range", RANDOMISED_POSE_RANGE)
    return PretrainConfig.for_scale(scenes=scenes, **overrides)


def main(frames: int | None = None, epochs: int | None = None, scenes: str = "training") -> None:
    """``pretrain-encoder`` command (``--scenes randomised``: on randomised layouts, written beside)."""
    overrides = {k: v for k, v in (("frames", frames), ("epochs", epochs)) if v is not None}
    try:
        config = config_for_scenes(scenes, **overrides)
        output = None if scenes == "training" else randomised_output_path(scenes)
        metrics = train(config, output=output)
    except (encoder.EncoderError, ValueError) as error:
        raise SystemExit(f"pretrain-encoder: {error}") from None
    final, base = metrics["final"], metrics["baseline_mean_predictor"]
    print(f"pretrained trunk: {output or encoder.output_encoder_path()} ({metrics['seconds']:.0f} s); validation MSE "
          f"camera {final.get('camera_mse', float('nan')):.4f} (mean predictor {base['camera_mse']:.4f}), "
          f"sonar {final.get('sonar_mse', float('nan')):.4f} (mean predictor {base['sonar_mse']:.4f})")
