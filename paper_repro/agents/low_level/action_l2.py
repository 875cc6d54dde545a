"""SAC with an action-magnitude penalty in the actor's loss, as in OpenAI Baselines' HER.

Why. Under the paper's sparse reward a far goal's value hardly depends on the heading in
transit, so the critic is flat in the yaw command there and nothing pins the actor's mean
yaw thrust: the policy turns on the way and, re-issued a body-frame subgoal every 0.5 s by
the HL, it spins (``agents/low_level/tracking.py``). The reference HER implementation
(Plappert et al. 2018, "Multi-goal reinforcement learning", OpenAI Baselines ``her``) adds
``action_l2 x mean((a / a_max)^2)`` to its DDPG actor's loss (``action_l2 = 1``) for the same
reason: where the critic has no preference the cheapest action is no action. The reward and
the critic are untouched; only the actor is pulled towards zero thrust where the critic is flat.

For SAC we penalise the deterministic action tanh(mu) (the one evaluation and the shipped
controller use), through its own forward pass, so the temperature's update still sees the
plain log-probabilities. Everything else is Stable-Baselines3's SAC update (its ``train``),
restated here with the one extra term: soft Bellman targets from the target critics, the
clipped double-Q minimum, the learned temperature, Polyak averaging.

Costs SB3 pays that change nothing here are skipped; the training numbers stay bit for bit
SB3's (``tests/test_action_l2.py``):

* with ``action_l2 = 0`` the penalty's extra actor pass is not computed (its gradient would be
  exactly zero);
* the policy's training mode is switched only when it changes. SB3 sets it before every gradient
  phase and again in every ``predict`` (each env step), and each switch walks every submodule
  (about 30 per switch here): 8 % of a training step, for networks without dropout or batch norm,
  whose output does not depend on the mode;
* the actor's loss is backpropagated through a frozen critic. SB3 also computes the critic's
  weight gradients there, which its next critic step throws away (``zero_grad``); the actor's
  gradient goes through the same input-gradient products either way. The learner is matrix
  products for the most part, and these were a sixth of them;
* the Polyak average is two vectorised (``foreach``) operations over the critic's tensors instead
  of two per tensor, the same arithmetic.
"""

from __future__ import annotations

import contextlib

import numpy as np
import torch as th
import torch.nn.functional as F
from stable_baselines3 import SAC


class ActionL2SAC(SAC):
    """SB3 SAC whose actor loss adds ``action_l2 * mean(tanh(mu)^2)`` (0 gives plain SAC)."""

    def __init__(self, *args, action_l2: float = 1.0, **kwargs):
        if not (isinstance(action_l2, (int, float)) and 0.0 <= action_l2 <= 100.0):
            raise ValueError(f"action_l2 = {action_l2!r} is not allowed: a number in [0, 100]")
        self.action_l2 = float(action_l2)
        super().__init__(*args, **kwargs)

    def _setup_model(self) -> None:
        super()._setup_model()
        self.policy.set_training_mode = _switch_only_on_change(self.policy.set_training_mode)

    def _temperature(self, log_prob: th.Tensor) -> tuple[th.Tensor, float | None]:
        """The entropy coefficient for this step; with a learned one, also take its gradient step."""
        if self.ent_coef_optimizer is None or self.log_ent_coef is None:
            return self.ent_coef_tensor, None
        alpha = th.exp(self.log_ent_coef.detach())
        loss = -(self.log_ent_coef * (log_prob + self.target_entropy).detach()).mean()
        self.ent_coef_optimizer.zero_grad()
        loss.backward()
        self.ent_coef_optimizer.step()
        return alpha, loss.item()

    def _critic_step(self, batch, alpha: th.Tensor) -> float:
        discount = batch.discounts if getattr(batch, "discounts", None) is not None else self.gamma
        with th.no_grad():
            next_action, next_log_prob = self.actor.action_log_prob(batch.next_observations)
            next_q = th.min(th.cat(self.critic_target(batch.next_observations, next_action), dim=1), dim=1,
                            keepdim=True).values
            soft_next = next_q - alpha * next_log_prob.reshape(-1, 1)
            target = batch.rewards + (1.0 - batch.dones) * discount * soft_next
        loss = 0.5 * sum(F.mse_loss(q, target) for q in self.critic(batch.observations, batch.actions))
        self.critic.optimizer.zero_grad()
        loss.backward()
        self.critic.optimizer.step()
        return loss.item()

    def _actor_step(self, batch, action: th.Tensor, log_prob: th.Tensor, alpha: th.Tensor) -> tuple[float, float]:
        with _frozen(self.critic):
            q = th.min(th.cat(self.critic(batch.observations, action), dim=1), dim=1, keepdim=True).values
        loss = (alpha * log_prob - q).mean()
        penalty = th.zeros(())
        if self.action_l2:
            penalty = (self.actor(batch.observations, deterministic=True) ** 2).mean()
            loss = loss + self.action_l2 * penalty
        self.actor.optimizer.zero_grad()
        loss.backward()
        self.actor.optimizer.step()
        return loss.item(), penalty.item()

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        self.policy.set_training_mode(True)
        optimizers = [self.actor.optimizer, self.critic.optimizer]
        if self.ent_coef_optimizer is not None:
            optimizers.append(self.ent_coef_optimizer)
        self._update_learning_rate(optimizers)
        log: dict[str, list[float]] = {"ent_coef": [], "ent_coef_loss": [], "critic_loss": [], "actor_loss": [],
                                       "action_l2": []}
        for step in range(gradient_steps):
            batch = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
            if self.use_sde:
                self.actor.reset_noise()
            action, log_prob = self.actor.action_log_prob(batch.observations)
            log_prob = log_prob.reshape(-1, 1)
            alpha, alpha_loss = self._temperature(log_prob)
            log["ent_coef"].append(alpha.item())
            if alpha_loss is not None:
                log["ent_coef_loss"].append(alpha_loss)
            log["critic_loss"].append(self._critic_step(batch, alpha))
            actor_loss, penalty = self._actor_step(batch, action, log_prob, alpha)
            log["actor_loss"].append(actor_loss)
            log["action_l2"].append(penalty)
            if step % self.target_update_interval == 0:
                _polyak(list(self.critic.parameters()), list(self.critic_target.parameters()), self.tau)
                _polyak(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        for key, values in log.items():
            if values:
                self.logger.record(f"train/{key}", float(np.mean(values)))


def _switch_only_on_change(set_training_mode):
    """``policy.set_training_mode`` that does nothing when the mode is already the one asked for."""
    current = {"mode": None}

    def switch(mode: bool) -> None:
        if current["mode"] is not mode:
            set_training_mode(mode)
            current["mode"] = mode

    return switch


@contextlib.contextmanager
def _frozen(module: th.nn.Module):
    """``module``'s parameters take no gradient inside (gradients still flow through it to its inputs)."""
    parameters = [p for p in module.parameters() if p.requires_grad]
    for parameter in parameters:
        parameter.requires_grad_(False)
    try:
        yield
    finally:
        for parameter in parameters:
            parameter.requires_grad_(True)


def _polyak(params: list[th.Tensor], target_params: list[th.Tensor], tau: float) -> None:
    """SB3's ``polyak_update`` (target = (1 - tau) target + tau param, in place), vectorised."""
    if len(params) != len(target_params):
        raise ValueError(f"{len(params)} parameters against {len(target_params)} target parameters")
    if not params:
        return
    with th.no_grad():
        th._foreach_mul_(target_params, 1.0 - tau)
        th._foreach_add_(target_params, params, alpha=tau)
