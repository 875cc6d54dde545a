"""The LL's SAC with Baselines-HER's action penalty: plain SAC at 0, smaller actions when it is on."""

import numpy as np
import pytest
import torch as th

from paper_repro.agents.low_level.action_l2 import ActionL2SAC

pytest.importorskip("stable_baselines3")


def _trained(cls, steps=160, **kwargs):
    from stable_baselines3 import SAC  # noqa: F401  (cls may be SAC itself)

    model = cls("MlpPolicy", "Pendulum-v1", seed=0, learning_starts=64, batch_size=32, device="cpu",
                policy_kwargs=dict(net_arch=[16, 16]), **kwargs)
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


def test_the_penalty_shrinks_the_deterministic_action():
    th.set_num_threads(1)
    observations = th.as_tensor(np.random.default_rng(0).uniform(-1, 1, (256, 3)), dtype=th.float32)
    plain = _trained(ActionL2SAC, steps=300, action_l2=0.0)
    penalised = _trained(ActionL2SAC, steps=300, action_l2=50.0)
    with th.no_grad():
        size = {name: m.actor(observations, deterministic=True).abs().mean().item()
                for name, m in (("plain", plain), ("penalised", penalised))}
    assert size["penalised"] < 0.5 * size["plain"]


def test_a_bad_penalty_is_refused_by_name():
    with pytest.raises(ValueError, match="action_l2 = -1"):
        ActionL2SAC("MlpPolicy", "Pendulum-v1", action_l2=-1, device="cpu")
