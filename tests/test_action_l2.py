"""The LL's SAC with Baselines-HER's action penalty: plain SAC at 0, smaller actions when it is on."""

import numpy as np
import pytest
import torch as th

from paper_repro.agents.low_level.action_l2 import ActionL2SAC

pytest.importorskip("stable_baselines3")


def _trained(cls, steps=160, optimizer_kwargs=None, **kwargs):
    from stable_baselines3 import SAC  # noqa: F401  (cls may be SAC itself)

    model = cls("MlpPolicy", "Pendulum-v1", seed=0, learning_starts=64, batch_size=32, device="cpu",
                policy_kwargs=dict(net_arch=[16, 16], optimizer_kwargs=optimizer_kwargs or {}), **kwargs)
    model.learn(steps)
    return model


def test_without_the_penalty_it_is_stable_baselines3s_sac_update():
    from stable_baselines3 import SAC

    th.set_num_threads(1)
    ours = _trained(ActionL2SAC, action_l2=0.0)
    theirs = _trained(SAC)
    for a, b in zip(ours.policy.parameters(), theirs.policy.parameters()):
        assert th.allclose(a, b, atol=1e-6)
    assert ours.log_ent_coef.item() == pytest.approx(theirs.log_ent_coef.item(), abs=1e-6)


def test_the_kits_shortcuts_leave_sb3s_numbers_bit_for_bit():
    # What the LL training runs (agents/low_level/train.py: make_model): our restated update with
    # foreach Adam, against SB3's own SAC with its default (per-tensor) Adam: every weight and the
    # temperature the same, not merely close.
    from stable_baselines3 import SAC

    th.set_num_threads(1)
    ours = _trained(ActionL2SAC, action_l2=0.0, optimizer_kwargs=dict(foreach=True))
    theirs = _trained(SAC)
    assert ours.actor.optimizer.defaults["foreach"] is True
    for a, b in zip(ours.policy.parameters(), theirs.policy.parameters()):
        assert th.equal(a, b)
    assert ours.log_ent_coef.item() == theirs.log_ent_coef.item()


class _FlatCritic(th.nn.Module):
    """A critic that prefers nothing: q = 0 for every action (one q-network, as SB3's critics return)."""

    def forward(self, obs, action):
        return (0.0 * action.sum(dim=1, keepdim=True),)


def _actor_after_flat_critic_steps(action_l2: float, steps: int = 40):
    """The deterministic action after actor steps against a critic that prefers nothing (q = 0) and
    no entropy bonus, from an actor biased to thrust (mean head bias 1): only the penalty acts."""
    from types import SimpleNamespace

    th.manual_seed(0)
    model = ActionL2SAC("MlpPolicy", "Pendulum-v1", action_l2=action_l2, seed=0, device="cpu",
                        learning_rate=1e-2, policy_kwargs=dict(net_arch=[16, 16]))  # Adam: ~lr per step
    with th.no_grad():
        model.actor.mu.bias.fill_(1.0)
    model.critic = _FlatCritic()
    observations = th.as_tensor(np.random.default_rng(0).uniform(-1, 1, (64, 3)), dtype=th.float32)
    batch = SimpleNamespace(observations=observations)
    for _ in range(steps):
        action, log_prob = model.actor.action_log_prob(observations)
        model._actor_step(batch, action, log_prob.reshape(-1, 1), th.tensor(0.0))
    with th.no_grad():
        return model.actor(observations, deterministic=True).abs().mean().item()


def test_the_penalty_pulls_the_action_to_zero_where_the_critic_is_flat():
    th.set_num_threads(1)
    plain = _actor_after_flat_critic_steps(0.0)
    penalised = _actor_after_flat_critic_steps(1.0)
    assert plain == pytest.approx(np.tanh(1.0), abs=0.05)  # nothing moves it: the bias keeps thrusting
    assert penalised < 0.5 * plain


def test_a_bad_penalty_is_refused_by_name():
    with pytest.raises(ValueError, match="action_l2 = -1"):
        ActionL2SAC("MlpPolicy", "Pendulum-v1", action_l2=-1, device="cpu")


def test_the_policy_mode_is_switched_only_when_it_changes():
    model = ActionL2SAC("MlpPolicy", "Pendulum-v1", action_l2=0.0, device="cpu")
    model.policy.set_training_mode(False)
    assert not model.policy.actor.training and not model.policy.critic.training
    calls = []
    original = model.policy.actor.set_training_mode
    model.policy.actor.set_training_mode = lambda mode: (calls.append(mode), original(mode))
    for mode in (False, True, True, True, False, False):
        model.policy.set_training_mode(mode)
    assert calls == [True, False]  # the repeats cost nothing
    assert not model.policy.actor.training and not model.policy.critic.training
    model.policy.set_training_mode(True)
    assert model.policy.actor.training and model.policy.critic.training and model.policy.training
