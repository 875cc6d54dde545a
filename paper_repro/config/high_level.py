"""High-level policy configs (``paper_repro/agents/high_level``): RLPD as in SERL, its frozen image
trunk and that trunk's pretraining, and the HL training run."""

from __future__ import annotations

import dataclasses
from typing import Any

from paper_repro.config.checks import LL_CONTROLLERS, check_choice, check_number, check_shape, is_run_name, reject
from paper_repro.config.environments import HighLevelEnvConfig
from paper_repro.config.scale import ConfigError, by_scale, is_smoke
from paper_repro.config.serialize import added_field


def _check_widths(obj: Any, name: str) -> None:
    value = getattr(obj, name)
    if not isinstance(value, tuple) or not value or not all(
            isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= 4096 for n in value):
        reject(obj, name, "must be a non-empty tuple of layer widths, integers in [1, 4096]")


@dataclasses.dataclass(frozen=True)
class TrunkConfig:
    """The frozen image trunk: SERL's ResNet-10 (stages 1-1-1-1, GroupNorm, 4.9M parameters).

    ``reduce_channels`` > 0 appends a 1x1 convolution (no bias) that projects the 512-channel
    map to fewer channels; it is part of the frozen trunk (trained only in pretraining), so
    cached features are small and the heads cheap. 0 keeps SERL's 512 channels.
    """

    stage_sizes: tuple[int, ...] = (1, 1, 1, 1)
    num_filters: int = 64
    reduce_channels: int = 0

    def __post_init__(self) -> None:
        _check_widths(self, "stage_sizes")
        check_number(self, "num_filters", low=4, high=512, integer=True)
        check_number(self, "reduce_channels", low=0, high=4096, integer=True)


@dataclasses.dataclass(frozen=True)
class RLPDConfig:
    """The HL agent: SERL's RLPD/DrQ image agent. Defaults are SERL's values (preset "serl").

    ``RLPDConfig.preset("cpu")`` keeps the algorithm (10 critics, subset 2, LayerNorm, UTD,
    symmetric sampling) with smaller heads and MLPs so an update is cheap on a 2-core CPU.
    """

    num_critics: int = 10
    critic_subset: int = 2  # critics in the min of the TD target, drawn without replacement
    critic_hidden: tuple[int, ...] = (256, 256)
    actor_hidden: tuple[int, ...] = (256, 256)
    activation: str = "tanh"  # SERL's image agents
    image_bottleneck: int = 256  # Dense width of each camera/sonar head
    spatial_features: int = 8  # learned spatial embeddings per channel
    proprio_dim: int = 64
    head_dropout: float = 0.1
    discount: float = 0.96  # SERL's image launcher
    tau: float = 0.005
    critic_lr: float = 3e-4
    actor_lr: float = 3e-4
    temperature_lr: float = 3e-4
    init_temperature: float = 0.01  # SERL (RLPD: 1.0)
    target_entropy: float | None = None  # None: -|A| / 2
    backup_entropy: bool = False  # SERL
    # Beyond SERL: CAPS' temporal smoothness (Mysore et al. 2021), smoothness x mean ||tanh(mu(s)) -
    # tanh(mu(s'))||^2 over the batch's consecutive observations, in the actor's loss; 0 = SERL's RLPD.
    # Why: the HL's heading subgoal flips sign step to step where the critic is flat in it (rlpd.py).
    smoothness: float = added_field(0.0)
    utd: int = 4  # critic steps per update() (SERL's critic-actor ratio)
    batch_size: int = 256  # rows per critic step; half demos, half online
    end_to_end: bool = False  # True: images in the batch, DrQ shift + frozen trunk in each update
    augment_views: int = 2  # cached path: trunk views stored per frame (1 = no augmentation)
    drq_pad: int = 4  # DrQ padding in pixels
    trunk: TrunkConfig = TrunkConfig()

    def __post_init__(self) -> None:
        check_number(self, "num_critics", low=1, high=100, integer=True)
        check_number(self, "critic_subset", low=1, high=self.num_critics, integer=True)
        _check_widths(self, "critic_hidden")
        _check_widths(self, "actor_hidden")
        check_choice(self, "activation", ("tanh", "relu", "swish", "elu", "gelu"))
        check_number(self, "image_bottleneck", low=1, high=4096, integer=True)
        check_number(self, "spatial_features", low=1, high=64, integer=True)
        check_number(self, "proprio_dim", low=1, high=4096, integer=True)
        check_number(self, "head_dropout", low=0.0, high=1.0, high_open=True)
        check_number(self, "discount", low=0.0, low_open=True, high=1.0, high_open=True)
        check_number(self, "tau", low=0.0, low_open=True, high=1.0)
        for name in ("critic_lr", "actor_lr", "temperature_lr"):
            check_number(self, name, low=0.0, low_open=True, high=1.0)
        check_number(self, "init_temperature", low=0.0, low_open=True)
        if self.target_entropy is not None:
            check_number(self, "target_entropy")
        check_choice(self, "backup_entropy", (True, False))
        check_number(self, "smoothness", low=0.0, high=100.0)
        check_number(self, "utd", low=1, high=1000, integer=True)
        check_number(self, "batch_size", low=2, high=65536, integer=True)
        if self.batch_size % 2:
            reject(self, "batch_size", "must be even (half demos, half online)")
        check_choice(self, "end_to_end", (True, False))
        check_number(self, "augment_views", low=1, high=64, integer=True)
        check_number(self, "drq_pad", low=0, high=32, integer=True)
        if not isinstance(self.trunk, TrunkConfig):
            reject(self, "trunk", "must be a TrunkConfig")

    @classmethod
    def preset(cls, name: str, **overrides: Any) -> "RLPDConfig":
        """``"serl"`` (SERL's sizes) or ``"cpu"`` (sized for a 2-core CPU), with overrides."""
        if name not in RLPD_PRESETS:
            raise ConfigError(f"RLPD preset {name!r} is unknown; allowed: {', '.join(RLPD_PRESETS)}")
        return dataclasses.replace(RLPD_PRESETS[name], **overrides)


RLPD_PRESETS: dict[str, RLPDConfig] = {
    "serl": RLPDConfig(),
    # Same algorithm, sized so that an update at batch 256 is cheap on 2 CPU cores
    # (`make bench` measures both): the trunk's 512 channels projected to 32 (frozen, learned
    # in pretraining), heads of 32, MLPs [64, 64]: 0.27 GFLOP per critic step against SERL's 9.7.
    "cpu": RLPDConfig(critic_hidden=(64, 64), actor_hidden=(64, 64), image_bottleneck=32,
                      proprio_dim=32, trunk=TrunkConfig(reduce_channels=32)),
}


@dataclasses.dataclass(frozen=True)
class PretrainConfig:
    """``make pretrain-encoder``: the trunks' pretext task on simulator imagery (``pretrain.py``).

    Frames come from random free poses in the training scenario and in open water, fog drawn
    uniformly in ``fog_range`` (training 0.03, test 0.1); ``frames * epochs`` samples are what
    fits in about 20 minutes on the 2-core CPU.
    """

    frames: int = 3000
    epochs: int = 3
    batch_size: int = 32
    learning_rate: float = 1e-3
    validation_fraction: float = 0.05
    open_water_fraction: float = 0.25
    fog_range: tuple[float, float] = (0.0, 0.12)
    x_range: tuple[float, float] = (-3.0, 28.0)  # m, world box the poses are drawn from
    y_range: tuple[float, float] = (-12.0, 14.0)
    z_range: tuple[float, float] = (0.6, 5.0)
    min_clearance: float = 0.8  # m from every obstacle footprint (below the tallest top)
    seed: int = 0
    trunk: TrunkConfig = RLPD_PRESETS["cpu"].trunk
    # The scenes the frames come from besides open water: the paper's "training" scene, or randomised
    # layouts ("randomised": any training layout, "randomised_<N>": the first N; scenario.py), a new
    # layout every `layout_block` frames; x_range/y_range should then cover the layouts
    # (pretrain.RANDOMISED_POSE_RANGE).
    scenes: str = "training"
    layout_block: int = 50

    def __post_init__(self) -> None:
        check_number(self, "frames", low=2, high=1_000_000, integer=True)
        check_number(self, "epochs", low=1, high=1000, integer=True)
        check_number(self, "batch_size", low=1, high=4096, integer=True)
        check_number(self, "learning_rate", low=0.0, low_open=True, high=1.0)
        check_number(self, "validation_fraction", low=0.0, high=0.5)
        check_number(self, "open_water_fraction", low=0.0, high=1.0)
        for name in ("fog_range", "x_range", "y_range", "z_range"):
            check_shape(self, name, 2)
            low, high = getattr(self, name)
            if not low <= high:
                reject(self, name, "must be (low, high) with low <= high")
        if self.fog_range[0] < 0:
            reject(self, "fog_range", "fog densities must be >= 0")
        check_number(self, "min_clearance", low=0.0)
        check_number(self, "seed", low=0, high=2**31 - 1, integer=True)
        if not isinstance(self.trunk, TrunkConfig):
            reject(self, "trunk", "must be a TrunkConfig")
        from paper_repro.scenario import randomised_scenes

        try:
            family = randomised_scenes(self.scenes)
        except ValueError as error:
            reject(self, "scenes", str(error))
        if self.scenes != "training" and (family is None or family.capsule):
            reject(self, "scenes", "allowed: 'training', 'randomised', 'randomised_<N>', 'randomised_boxes', 'randomised_colours' (the capsule "
                         "is held out)")
        check_number(self, "layout_block", low=1, integer=True)
        if self.frames * (1 - self.validation_fraction) < self.batch_size:
            reject(self, "batch_size", f"must fit in the training frames ({self.frames} x (1 - validation_fraction))")

    def hashed(self) -> dict[str, Any]:
        """The fields that name its frames and its resume state: the scene fields, added after the
        paper's trunk was trained, are left out at their defaults so its cache and state still match."""
        described = dataclasses.asdict(self)
        if self.scenes == "training":
            described.pop("scenes")
            described.pop("layout_block")
        return described

    @classmethod
    def for_scale(cls, **overrides: Any) -> "PretrainConfig":
        """Paper scale: 3000 frames x 3 epochs; smoke: 12 frames, 1 epoch, batch 4."""
        overrides.setdefault("frames", by_scale(smoke=12, paper=3000))
        overrides.setdefault("epochs", by_scale(smoke=1, paper=3))
        overrides.setdefault("batch_size", by_scale(smoke=4, paper=32))
        return cls(**overrides)


HL_TRAIN_MODES = ("sequential", "actor_learner")
CONCURRENT_FIELDS = ("mode", "param_push_interval", "actor_lead_limit")  # HLTrainConfig's actor/learner fields


@dataclasses.dataclass(frozen=True)
class HLTrainConfig:
    """``make train-hl``: RLPD from the demos in the training scenario (fog 0.03, no noise).

    Every env step: act (stochastic policy), cache the next frame's trunk features, then one
    ``update`` (``agent.utd`` critic steps + one actor step) once ``learning_starts`` online
    transitions exist. Evaluation (deterministic, ``eval_episodes_per_area`` per seen area) and
    checkpoints happen at the first episode end after every ``eval_every`` /
    ``checkpoint_every`` env steps. Training stops at ``total_env_steps``, at
    ``max_wall_clock_s`` (the issue's 2 hours), or after ``stop_after_target_evals``
    consecutive evaluations at ``success_target`` or better (0 = never stop early).

    ``mode``: ``"sequential"`` (the above: stepping and updating take turns in one process) or
    ``"actor_learner"`` (SERL's split, ``agents/high_level/actor_learner.py``: an actor process
    steps the env while this process updates, at most one ``update`` per env step; the actor
    receives the learner's policy every ``param_push_interval`` updates and waits when it is
    more than ``actor_lead_limit`` env steps ahead of the updates, 0 = never, as SERL's actor).
    The three fields enter a run's hash only in ``actor_learner`` mode, so sequential runs
    started before they existed still resume.
    """

    agent: RLPDConfig = RLPD_PRESETS["cpu"]
    env: HighLevelEnvConfig = HighLevelEnvConfig()
    controller: str = "default"  # the LL controller: the trained SAC+HER policy once shipped
    seed: int = 0
    # A fixed budget, no early stop: training on after the success target shortens the learned paths
    # (in the run that chose this budget, on the kit's first sensors: 95 % at 4k env steps; at 16k its
    # paths behind the cone came within 1 % of RRT* + PD, from 6 % for the best policy of the same run
    # stopped early, at 8k env steps, after 3 evaluations >= 95 %; the same seed gives the same run up
    # to there). The policy shipped on HoloOcean's sensors: table_trajectory_length.
    total_env_steps: int = 16_000
    max_wall_clock_s: float = 7200.0
    learning_starts: int = 500
    buffer_capacity: int = 100_000
    eval_every: int = 2_000
    eval_episodes_per_area: int = 8
    eval_seed: int = 50_000  # differs from the table's seed: the reported goals never pick the policy
    checkpoint_every: int = 2_000
    success_target: float = 0.95
    stop_after_target_evals: int = 0
    record_eval: bool = False  # rerun .rrd of the first evaluation episode per area, each evaluation
    demo_batch: int = 32  # frames per trunk call when caching demo features
    run_name: str = "hl_rlpd"
    mode: str = "sequential"
    param_push_interval: int = 10  # updates between policy pushes to the actor (SERL's steps_per_update)
    actor_lead_limit: int = 1000  # env steps the actor may be ahead of the updates (0: no limit)

    def __post_init__(self) -> None:
        if not isinstance(self.agent, RLPDConfig):
            reject(self, "agent", "must be an RLPDConfig")
        if not isinstance(self.env, HighLevelEnvConfig):
            reject(self, "env", "must be a HighLevelEnvConfig")
        check_choice(self, "controller", LL_CONTROLLERS)
        check_number(self, "seed", low=0, high=2**31 - 1, integer=True)
        check_number(self, "total_env_steps", low=1, integer=True)
        check_number(self, "max_wall_clock_s", low=0.0, low_open=True)
        check_number(self, "learning_starts", low=1, integer=True)
        check_number(self, "buffer_capacity", low=self.learning_starts, integer=True)
        check_number(self, "eval_every", low=1, integer=True)
        check_number(self, "eval_episodes_per_area", low=1, high=1000, integer=True)
        check_number(self, "eval_seed", low=0, integer=True)
        check_number(self, "checkpoint_every", low=1, integer=True)
        check_number(self, "success_target", low=0.0, high=1.0)
        check_number(self, "stop_after_target_evals", low=0, integer=True)
        check_choice(self, "record_eval", (True, False))
        check_number(self, "demo_batch", low=1, high=4096, integer=True)
        if not is_run_name(self.run_name):
            reject(self, "run_name", "must be a plain folder name (or plain folders joined by '/')")
        check_choice(self, "mode", HL_TRAIN_MODES)
        check_number(self, "param_push_interval", low=1, integer=True)
        check_number(self, "actor_lead_limit", low=0, integer=True)

    @classmethod
    def for_scale(cls, **overrides: Any) -> "HLTrainConfig":
        """Paper scale: the defaults. Smoke: a few env steps and updates of a tiny batch."""
        if is_smoke():
            overrides.setdefault("agent", RLPDConfig.preset("cpu", batch_size=8, utd=2))
            overrides.setdefault("env", dataclasses.replace(HighLevelEnvConfig(), max_episode_steps=6))
            for name, value in (("total_env_steps", 16), ("learning_starts", 4), ("buffer_capacity", 1000),
                                ("eval_every", 8), ("eval_episodes_per_area", 1), ("checkpoint_every", 8),
                                ("demo_batch", 8), ("run_name", "hl_rlpd_smoke")):
                overrides.setdefault(name, value)
        return cls(**overrides)
