"""Low-level policy training config: SAC + HER (Stable-Baselines3) on ``paper_repro/LowLevel-v0``."""

from __future__ import annotations

import dataclasses

from paper_repro.config.checks import check_number, reject
from paper_repro.config.environments import START_VELOCITY_LIMITS_BY_DYNAMICS, LowLevelEnvConfig
from paper_repro.config.scale import ConfigError, by_scale


@dataclasses.dataclass(frozen=True)
class LowLevelTrainConfig:
    """SAC + ``HerReplayBuffer`` ("future" goals) on ``paper_repro/LowLevel-v0``.

    The paper fixes the algorithm, the MDP and a 150k-step budget; everything else is ours,
    tuned on this kit's 2-core CPU (``agents/low_level/train.py`` says why for each value).
    ``total_steps`` is a ceiling: training stops early after ``stop_after_perfect_evals``
    consecutive evaluations that reach every validation goal. Evaluation follows the paper's
    protocol: ``eval_episodes`` goals drawn from ``eval_seed``, success within
    ``success_distance_m`` and ``success_yaw_deg`` of the goal pose at the episode's end.
    Model selection and early stopping use a separate validation set (``validation_seed``),
    so the protocol's goals never choose the policy that is reported on them.
    """

    total_steps: int = 150_000  # env steps (10 Hz control steps); the paper's LL budget
    seed: int = 1
    net_arch: tuple[int, ...] = (128, 128)  # actor and critic hidden layers
    learning_rate: float = 1e-3
    batch_size: int = 256
    buffer_size: int = 200_000  # transitions; > total_steps, so nothing is ever dropped
    gamma: float = 0.95  # horizon ~20 steps (2 s) inside a 100-step episode
    tau: float = 0.05  # target-network Polyak rate
    train_freq: int = 2  # env steps between learner phases
    gradient_steps: int = 1  # gradient steps per learner phase (1 per 2 env steps: UTD 0.5)
    learning_starts: int = 1_000  # random-action steps first; must exceed one episode
    n_sampled_goal: int = 4  # HER: relabelled goals per real transition ("future")
    ent_coef: str = "auto"  # SAC temperature: "auto" (learned) or "auto_<init>"
    target_entropy: float | str = 0.0  # the learned temperature's target: "auto" (SB3: -|A|) or a number
    # Actor-loss penalty on the deterministic action, lambda x mean(tanh(mu)^2), as OpenAI Baselines' HER
    # (action_l2 = 1); 0 = plain SAC, the paper's. agents/low_level/action_l2.py says why; the pilot with 1
    # (agents/low_level/train.py) showed no gain by 60k steps, so the shipped policy is plain SAC.
    action_l2: float = 0.0
    eval_interval: int = 2_500  # env steps between evaluations
    eval_episodes: int = 20  # the paper's 20 test goals
    eval_seed: int = 20_260  # seed of the protocol's goals (fixed for every run)
    validation_seed: int = 7_777  # seed of the validation goals (model selection, early stop)
    checkpoint_interval: int = 5_000  # env steps between resumable checkpoints
    stop_after_perfect_evals: int = 3  # stop after this many consecutive all-success evals; 0 = never
    torch_threads: int = 1  # learner threads; 1 is fastest for small nets on 2 shared cores
    # Env processes stepped together (SB3 SubprocVecEnv; 1: in this process). train_freq and gradient_steps
    # keep counting transitions, so the updates per env step are the same for any n_envs (sb3_schedule).
    # 1: the learner sets the pace (agents/low_level/train.py), and 2 was no faster on the shared cores.
    n_envs: int = 1
    success_distance_m: float = 0.20  # evaluation: the paper's 20 cm
    success_yaw_deg: float = 11.0  # evaluation: the paper's 11 degrees
    # Training episodes as the HL uses the LL (agents/low_level/train.py says why): 70 % of the runs start
    # moving, half re-anchor the goal every 0.5 s (re-issued 50 %, held still 25 %, new 25 %), half the goals
    # are subgoal-like. Evaluation always uses ``env.from_rest()`` (the paper's protocol).
    env: LowLevelEnvConfig = LowLevelEnvConfig(moving_start_probability=0.7, reissue_probability=0.5,
                                               subgoal_probability=0.5, repeat_probability=0.5,
                                               hold_probability=0.25)
    tracking_validation_commands: int = 6  # random re-issued commands checked at every evaluation

    def sb3_schedule(self) -> tuple[int, int]:
        """SB3's (train_freq in vectorised steps, gradient_steps) for ``n_envs`` envs: one vectorised
        step is ``n_envs`` transitions, so ``gradient_steps / train_freq`` per transition is kept."""
        if self.train_freq % self.n_envs == 0:
            return self.train_freq // self.n_envs, self.gradient_steps
        return 1, self.gradient_steps * self.n_envs // self.train_freq

    def for_dynamics(self, dynamics: str) -> "LowLevelTrainConfig":
        """The same training on another vehicle preset, with that preset's start-velocity limits."""
        if dynamics not in START_VELOCITY_LIMITS_BY_DYNAMICS:
            raise ConfigError(f"dynamics {dynamics!r} is unknown; allowed: {', '.join(START_VELOCITY_LIMITS_BY_DYNAMICS)}")
        env = dataclasses.replace(self.env, sim=dataclasses.replace(self.env.sim, dynamics=dynamics),
                                  start_velocity_limits=START_VELOCITY_LIMITS_BY_DYNAMICS[dynamics])
        return dataclasses.replace(self, env=env)

    def __post_init__(self) -> None:
        check_number(self, "total_steps", low=1, integer=True)
        check_number(self, "seed", low=0, high=2**31 - 1, integer=True)
        if not self.net_arch or not all(isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= 4096
                                        for n in self.net_arch):
            reject(self, "net_arch", "must be a non-empty tuple of layer widths, integers in [1, 4096]")
        check_number(self, "learning_rate", low=0.0, low_open=True, high=1.0)
        check_number(self, "batch_size", low=1, integer=True)
        check_number(self, "buffer_size", low=self.env.max_episode_steps, integer=True)
        check_number(self, "gamma", low=0.0, low_open=True, high=1.0, high_open=True)
        check_number(self, "tau", low=0.0, low_open=True, high=1.0)
        check_number(self, "train_freq", low=1, integer=True)
        check_number(self, "gradient_steps", low=1, integer=True)
        check_number(self, "learning_starts", low=self.env.max_episode_steps, low_open=True, integer=True)
        check_number(self, "n_sampled_goal", low=0, high=64, integer=True)
        if not (self.ent_coef == "auto" or (isinstance(self.ent_coef, str) and self.ent_coef.startswith("auto_"))):
            reject(self, "ent_coef", "must be 'auto' or 'auto_<initial value>'")
        if self.target_entropy != "auto":
            check_number(self, "target_entropy", low=-100.0, high=100.0)
        check_number(self, "action_l2", low=0.0, high=100.0)
        check_number(self, "eval_interval", low=1, integer=True)
        check_number(self, "eval_episodes", low=1, high=1000, integer=True)
        check_number(self, "eval_seed", low=0, integer=True)
        check_number(self, "validation_seed", low=0, integer=True)
        if self.validation_seed == self.eval_seed:
            reject(self, "validation_seed", "must differ from eval_seed (the protocol's goals never select the model)")
        check_number(self, "checkpoint_interval", low=1, integer=True)
        check_number(self, "tracking_validation_commands", low=0, high=100, integer=True)
        check_number(self, "stop_after_perfect_evals", low=0, integer=True)
        check_number(self, "torch_threads", low=1, high=256, integer=True)
        check_number(self, "n_envs", low=1, high=64, integer=True)
        if self.n_envs > 1 and self.train_freq % self.n_envs and self.n_envs % self.train_freq:
            reject(self, "n_envs", f"must divide train_freq={self.train_freq} or be a multiple of it, so that "
                                   "each learner phase follows a whole number of vectorised steps")
        check_number(self, "success_distance_m", low=0.0, low_open=True)
        check_number(self, "success_yaw_deg", low=0.0, low_open=True, high=180.0)
        if not isinstance(self.env, LowLevelEnvConfig):
            reject(self, "env", "must be a LowLevelEnvConfig")

    @classmethod
    def for_scale(cls, dynamics: str | None = None, **overrides) -> "LowLevelTrainConfig":
        """The configuration for the current scale (smoke: a few hundred steps with a tiny net);
        ``dynamics`` trains on another vehicle preset (``for_dynamics``), then ``overrides`` apply."""
        base = by_scale(
            smoke=cls(total_steps=400, net_arch=(32, 32), batch_size=32, buffer_size=2_000,
                      learning_starts=150, eval_interval=200, eval_episodes=2,
                      checkpoint_interval=200, stop_after_perfect_evals=0,
                      tracking_validation_commands=1),
            paper=cls(),
        )
        if dynamics is not None:
            base = base.for_dynamics(dynamics)
        return dataclasses.replace(base, **overrides)
