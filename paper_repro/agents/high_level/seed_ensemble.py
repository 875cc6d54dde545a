"""Several RLPD seeds of one HL pipeline flown as one policy: each proposes a subgoal, the medoid flies.

Seeds of one randomised pipeline, trained on the same demos, trunk and budget, miss different goal
areas (``table-colours``' seed table): one flies into the capsule, another clips the cube beside a
near goal. A seed ensemble asks whether what they agree on is the policy. At each HL step every
member proposes its deterministic subgoal (tanh of its actor's mean, as :class:`HLPolicy` acts) and
the ensemble flies one of them:

* ``"medoid"`` (the default): the proposal with the least summed distance to the others, a vote
  that always flies a subgoal some member chose, so two members that pass an obstacle on opposite
  sides are never averaged into it;
* ``"mean"``: the proposals' average (the yaw as a circular mean).

Distances are taken in the policy's normalised action space ([-1, 1]^4: the position box's 1.9 m and
the yaw's pi map to 1), the yaw component wrapped. Ties go to the lower member. Members that share a
trunk share its features: one trunk pass per HL step, whatever the ensemble's size (the trunk is
most of an HL step's compute on a CPU).
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any, Mapping, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from paper_repro.agents.high_level import checkpoint, policy as policy_lib
from paper_repro.agents.high_level.rlpd import build_modules
from paper_repro.config import ConfigError, HighLevelEnvConfig, RLPDConfig

RULES = ("medoid", "mean")
YAW = 3  # the subgoal's yaw component, the one that wraps


def check_rule(rule: Any) -> str:
    if rule not in RULES:
        raise ValueError(f"ensemble rule = {rule!r} is not allowed; choose one of {', '.join(RULES)}")
    return rule


def differences(proposals: np.ndarray) -> np.ndarray:
    """Pairwise differences (K, K, 4) of normalised subgoals, the yaw wrapped into [-1, 1)."""
    diff = proposals[:, None, :] - proposals[None, :, :]
    diff[..., YAW] = (diff[..., YAW] + 1.0) % 2.0 - 1.0
    return diff


def medoid_index(proposals: np.ndarray) -> int:
    """The member whose proposal has the least summed distance to the others' (the lowest on a tie)."""
    proposals = np.asarray(proposals, np.float64)
    summed = np.linalg.norm(differences(proposals), axis=-1).sum(axis=1)
    return int(np.flatnonzero(summed <= summed.min() + 1e-12)[0])


def mean_proposal(proposals: np.ndarray) -> np.ndarray:
    """The proposals' average, the yaw a circular mean (normalised, so pi maps to 1)."""
    proposals = np.asarray(proposals, np.float64)
    out = proposals.mean(axis=0)
    angles = proposals[:, YAW] * np.pi
    out[YAW] = np.arctan2(np.sin(angles).mean(), np.cos(angles).mean()) / np.pi
    return out.astype(np.float32)


@functools.partial(jax.jit, static_argnums=0)
def _means(config: RLPDConfig, stacked: Any, features: dict) -> jax.Array:
    """tanh(mean) of every member of one group (params stacked on a leading axis) on one batch of features."""
    modules = build_modules(config, 4)

    def one(params: Any) -> jax.Array:
        encoding = modules.encoder.apply({"params": params["encoder"]}, features)
        mean, _ = modules.actor.apply({"params": params["actor"]}, encoding)
        return jnp.tanh(mean)[0]

    return jax.vmap(one)(stacked)


class SeedEnsemble:
    """HL policies of one pipeline -> one subgoal per observation (``act(obs, info)``, as the evaluators call it)."""

    def __init__(self, members: Sequence[policy_lib.HLPolicy], rule: str = "medoid"):
        self.rule = check_rule(rule)
        if not members:
            raise ValueError("a seed ensemble needs at least one member policy; got none")
        references = sorted({m.subgoal_reference for m in members})
        if len(references) > 1:
            raise ConfigError(f"the members act in different subgoal frames {references}; an ensemble's members "
                              "must share one (HighLevelEnvConfig.subgoal_reference)")
        self.members = list(members)
        self.groups: dict[tuple, list[int]] = {}  # members sharing a trunk and a config: one feature pass, one vmap
        for index, member in enumerate(self.members):
            key = (member.metadata.get("trunk_weights_sha", id(member.extractor)), member.config)
            self.groups.setdefault(key, []).append(index)
        self._stacked = {key: jax.tree_util.tree_map(lambda *leaves: jnp.stack(leaves),
                                                     *[self.members[i].params for i in group])
                         for key, group in self.groups.items()}
        self.flown = np.zeros(len(self.members), int)  # HL steps on which each member's subgoal was flown (medoid)

    def proposals(self, observation: Mapping[str, np.ndarray]) -> np.ndarray:
        """Every member's normalised subgoal (K, 4), in member order."""
        out = np.zeros((len(self.members), 4), np.float32)
        for key, group in self.groups.items():
            features = self.members[group[0]].features(observation)
            out[group] = np.asarray(_means(key[1], self._stacked[key], features))
        return out

    def act_normalised(self, observation: Mapping[str, np.ndarray]) -> np.ndarray:
        proposals = self.proposals(observation)
        if self.rule == "mean":
            return mean_proposal(proposals)
        chosen = medoid_index(proposals)
        self.flown[chosen] += 1
        return proposals[chosen]

    def act(self, observation: Mapping[str, np.ndarray], info: Any = None) -> np.ndarray:
        """The subgoal [dx, dy, dz, dpsi] for one HL observation."""
        return policy_lib.to_env_action(self.act_normalised(observation))

    def reset(self, *args: Any) -> None:
        """Each episode counts its own flown steps; the members keep no memory."""
        self.flown[:] = 0

    @property
    def subgoal_reference(self) -> str:
        return self.members[0].subgoal_reference

    def env_config(self, config: HighLevelEnvConfig = HighLevelEnvConfig()) -> HighLevelEnvConfig:
        """``config`` in the members' subgoal frame: every evaluation builds its env so."""
        return self.members[0].env_config(config)


def load_ensemble(folders: Sequence[str | Path], rule: str = "medoid") -> SeedEnsemble:
    """The policies in ``folders`` (each as :func:`policy.load_policy` loads it) as one ensemble."""
    check_rule(rule)
    if not folders:
        raise ValueError("a seed ensemble needs at least one policy folder; got none")
    missing = [str(f) for f in folders if not (Path(f) / checkpoint.POLICY_FILE).exists()]
    if missing:
        raise FileNotFoundError(f"no trained HL policy (policy.npz) in {missing}; train each member first "
                                "(make train-hl-randomised ARGS=\"... --seed K\")")
    return SeedEnsemble([policy_lib.load_policy(f) for f in folders], rule)
