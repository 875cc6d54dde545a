"""RLPD as in SERL: SAC with a 10-critic ensemble, a random 2-critic target, LayerNorm, UTD.

The agent is an immutable pytree (``RLPDAgent``) built by ``RLPDAgent.create`` and advanced by
one jitted ``update(batch)``: ``utd`` critic steps on consecutive minibatches of the batch
(``lax.scan``), then one actor step and one temperature step on the last minibatch (RLPD's
choice; SERL uses the whole batch for the actor, which costs ``utd`` times more here).

What an update sees. On the cached path (the CPU default) observations are the frozen trunk's
feature maps, computed once per transition and stored in the buffers, so an update runs only
the trainable heads and MLPs. On the end-to-end path (``config.end_to_end``, for a GPU)
observations are images: each update applies DrQ's random shift separately to observations
and next observations, then the frozen trunk (``stop_gradient``), then the same heads.

Choices, after SERL's DrQ/RLPD image agent (``serl_launcher``) unless said otherwise:
  * critic encoder (camera head, sonar head, proprio layer) shared by the critics and trained by
    the critic loss; the actor reads it through ``stop_gradient`` (DrQ);
  * the target critic (encoder included) is a Polyak average with rate ``tau``;
  * target = min over ``critic_subset`` critics drawn *without* replacement (SERL draws with
    replacement, which sometimes picks one critic twice); no entropy backup (SERL);
  * temperature learned in log space from ``init_temperature``, target entropy -|A|/2;
  * Adam for everything; dropout 0.1 in the image heads is active in every loss (SERL).

Beyond SERL, off by default (``config.smoothness = 0``): CAPS' temporal smoothness term in the
actor's loss (Mysore et al. 2021, "Regularizing action policies for smooth control"), the squared
change of the deterministic action tanh(mu) from each observation to the next. Why: under the
paper's reward the value of a far goal hardly depends on the heading subgoal of one step, so the
critic is flat in it and nothing stops the actor's mean heading change from flipping sign from
one step to the next, and the vehicle weaves (issue 13). The term pulls consecutive subgoals
together where the critic has no preference; the critic and its loss are untouched.
"""

from __future__ import annotations

import functools
from typing import Any, NamedTuple

import flax.struct as struct
import jax
import jax.numpy as jnp
import numpy as np
import optax

from paper_repro.agents.high_level import augment, cpu_prng
from paper_repro.agents.high_level.networks import (Actor, Encoder, QEnsemble, ResNetTrunk,
                                                    tanh_gaussian_sample)
from paper_repro.config import RLPDConfig

IMAGE_KEYS = ("camera", "sonar")
cpu_prng.use_unrolled_threefry()  # same bits; the update's wall clock on a shared CPU (cpu_prng.py)


class Modules(NamedTuple):
    """The Flax module definitions of one agent configuration (stateless, cached per config)."""

    encoder: Encoder
    ensemble: QEnsemble
    target_ensemble: QEnsemble  # the subset's size: evaluates gathered critic parameters
    actor: Actor
    trunk: ResNetTrunk


@functools.lru_cache(maxsize=None)
def build_modules(config: RLPDConfig, action_dim: int) -> Modules:
    """Module definitions for ``config`` (cached: the same config gives the same objects)."""
    encoder = Encoder(config.image_bottleneck, config.spatial_features, config.head_dropout, config.proprio_dim)
    ensemble = QEnsemble(config.num_critics, tuple(config.critic_hidden), config.activation)
    target_ensemble = QEnsemble(config.critic_subset, tuple(config.critic_hidden), config.activation)
    actor = Actor(tuple(config.actor_hidden), action_dim, config.activation)
    trunk = ResNetTrunk(tuple(config.trunk.stage_sizes), config.trunk.num_filters, config.trunk.reduce_channels)
    return Modules(encoder, ensemble, target_ensemble, actor, trunk)


class Optimised(struct.PyTreeNode):
    """Parameters with their Adam state."""

    params: Any
    opt_state: Any


def subset_indices(key: jax.Array, num_critics: int, subset: int) -> jax.Array:
    """``subset`` distinct critic indices, uniformly without replacement."""
    return jax.random.permutation(key, num_critics)[:subset]


def gather_critics(ensemble_params: Any, indices: jax.Array) -> Any:
    """The parameters of the chosen critics (leading ensemble axis gathered)."""
    return jax.tree_util.tree_map(lambda leaf: leaf[indices], ensemble_params)


class RLPDAgent(struct.PyTreeNode):
    """Immutable SAC/RLPD state. ``create`` builds it; ``update`` returns a new one."""

    critic: Optimised  # params {"encoder", "ensemble"}
    target_critic: Any  # params {"encoder", "ensemble"}
    actor: Optimised
    log_temperature: Optimised
    rng: jax.Array
    steps: jax.Array  # completed update() calls
    trunk_params: Any  # frozen trunk, used only on the end-to-end path (None otherwise)
    config: RLPDConfig = struct.field(pytree_node=False)
    action_dim: int = struct.field(pytree_node=False)

    # ------------------------------------------------------------------ construction

    @classmethod
    def create(cls, config: RLPDConfig, example_observation: dict, action_dim: int = 4, seed: int = 0,
               trunk_params: Any = None) -> "RLPDAgent":
        """A fresh agent. ``example_observation`` is one unbatched observation of the kind the
        updates will see: trunk feature maps (cached path) or images (end-to-end path)."""
        modules = build_modules(config, action_dim)
        if config.end_to_end and trunk_params is None:
            raise ValueError("RLPDConfig.end_to_end=True needs trunk_params (the frozen ResNet-10 parameters)")
        features = {k: jnp.asarray(v)[None] for k, v in example_observation.items()}
        if config.end_to_end:
            features = jax.jit(functools.partial(_trunk_features, modules.trunk))(trunk_params, features)
        rng, critic_params, actor_params = _init_params(config, action_dim, jax.random.PRNGKey(seed), features)
        log_temp = jnp.asarray(np.log(config.init_temperature), jnp.float32)
        return cls(
            critic=Optimised(critic_params, _adam(config.critic_lr).init(critic_params)),
            target_critic=jax.tree_util.tree_map(jnp.array, critic_params),
            actor=Optimised(actor_params, _adam(config.actor_lr).init(actor_params)),
            log_temperature=Optimised(log_temp, _adam(config.temperature_lr).init(log_temp)),
            rng=rng,
            steps=jnp.zeros((), jnp.int32),
            trunk_params=trunk_params,
            config=config,
            action_dim=action_dim,
        )

    @property
    def modules(self) -> Modules:
        return build_modules(self.config, self.action_dim)

    @property
    def target_entropy(self) -> float:
        te = self.config.target_entropy
        return -self.action_dim / 2.0 if te is None else float(te)

    @property
    def temperature(self) -> jax.Array:
        return jnp.exp(self.log_temperature.params)

    # ------------------------------------------------------------------ acting

    def sample_actions(self, observations: dict, key: jax.Array) -> jax.Array:
        """Stochastic actions in [-1, 1]^A for a batch of (feature) observations."""
        return _sample_actions(self, observations, key)

    def eval_actions(self, observations: dict) -> jax.Array:
        """Deterministic actions tanh(mean) for a batch of (feature) observations."""
        return _eval_actions(self, observations)

    # ------------------------------------------------------------------ learning

    def update(self, batch: dict) -> tuple["RLPDAgent", dict]:
        """``utd`` critic steps on the batch's consecutive minibatches, then actor + temperature.

        ``batch`` holds ``utd * batch_size`` rows: ``observations`` / ``next_observations``
        dicts, ``actions`` in [-1, 1]^A, ``rewards``, ``masks`` (0 where the episode
        terminated, 1 otherwise, including time-limit truncation).
        """
        rows = int(np.shape(batch["rewards"])[0])
        expected = self.config.utd * self.config.batch_size
        if rows != expected:
            raise ValueError(f"update batch has {rows} rows; expected utd * batch_size = "
                             f"{self.config.utd} * {self.config.batch_size} = {expected}")
        return _update(self, batch)

    def update_many(self, batches: dict) -> tuple["RLPDAgent", dict]:
        """``k`` consecutive :meth:`update` calls in one compiled call (``lax.scan``), as SERL fuses
        its UTD steps: the same numbers as ``k`` calls in a row (up to float reassociation), one
        dispatch instead of ``k``. Every array of ``batches`` has a leading axis ``k`` over an
        update's batch; the infos come back stacked (leading axis ``k``)."""
        shape = np.shape(batches["rewards"])
        expected = self.config.utd * self.config.batch_size
        if len(shape) != 2 or shape[1] != expected:
            raise ValueError(f"update_many batches have rewards of shape {shape}; expected (k, utd * batch_size) "
                             f"= (k, {expected})")
        return _update_many(self, batches)

    def target_values(self, batch: dict, key: jax.Array) -> tuple[jax.Array, jax.Array]:
        """The TD target of one minibatch and the critic indices it used (for tests)."""
        return jax.jit(_target_values)(self, batch, key)


# ---------------------------------------------------------------------- pure functions


@functools.partial(jax.jit, static_argnums=(0, 1))
def _init_params(config: RLPDConfig, action_dim: int, rng: jax.Array, features: dict):
    """Initial critic (encoder + ensemble) and actor parameters, in one compiled call."""
    modules = build_modules(config, action_dim)
    rng, k_enc, k_q, k_actor = jax.random.split(rng, 4)
    encoder_params = modules.encoder.init(k_enc, features)["params"]
    encoding = modules.encoder.apply({"params": encoder_params}, features)
    action = jnp.zeros((1, action_dim), jnp.float32)
    ensemble_params = modules.ensemble.init(k_q, encoding, action)["params"]
    actor_params = modules.actor.init(k_actor, encoding)["params"]
    return rng, {"encoder": encoder_params, "ensemble": ensemble_params}, actor_params



def _adam(learning_rate: float) -> optax.GradientTransformation:
    return optax.adam(learning_rate)


def _trunk_features(trunk: ResNetTrunk, trunk_params: Any, images: dict) -> dict:
    """Frozen trunk over each image key (``stop_gradient``), other keys passed through."""
    out = dict(images)
    for key in IMAGE_KEYS:
        params = trunk_params[key] if key in trunk_params else trunk_params
        out[key] = jax.lax.stop_gradient(trunk.apply({"params": params}, images[key]))
    return out


def _prepare(agent: RLPDAgent, batch: dict, key: jax.Array) -> dict:
    """End-to-end path: DrQ shift (separately for obs and next obs), then the trunk."""
    if not agent.config.end_to_end:
        return batch
    k_obs, k_next = jax.random.split(key)
    batch = dict(batch)
    for name, k in (("observations", k_obs), ("next_observations", k_next)):
        obs = dict(batch[name])
        for image_key, kk in zip(IMAGE_KEYS, jax.random.split(k, len(IMAGE_KEYS))):
            obs[image_key] = augment.drq_shift(kk, obs[image_key], agent.config.drq_pad)
        batch[name] = _trunk_features(agent.modules.trunk, agent.trunk_params, obs)
    return batch


def encode(agent: RLPDAgent, encoder_params: Any, observations: dict, key: jax.Array | None) -> jax.Array:
    """The shared encoder's output for a batch (``key``: dropout on, training; None: off)."""
    rngs = {"dropout": key} if key is not None else {}
    return agent.modules.encoder.apply({"params": encoder_params}, observations, train=key is not None, rngs=rngs)


def actor_distribution(agent: RLPDAgent, actor_params: Any, encoding: jax.Array):
    """The actor's Gaussian (mean, log std) before the tanh squashing, for an encoding."""
    return agent.modules.actor.apply({"params": actor_params}, encoding)


@jax.jit
def _sample_actions(agent: RLPDAgent, observations: dict, key: jax.Array) -> jax.Array:
    observations = _prepare_acting(agent, observations)
    encoding = encode(agent, agent.critic.params["encoder"], observations, None)
    mean, log_std = actor_distribution(agent, agent.actor.params, encoding)
    return tanh_gaussian_sample(key, mean, log_std)[0]


@jax.jit
def _eval_actions(agent: RLPDAgent, observations: dict) -> jax.Array:
    observations = _prepare_acting(agent, observations)
    encoding = encode(agent, agent.critic.params["encoder"], observations, None)
    return jnp.tanh(actor_distribution(agent, agent.actor.params, encoding)[0])


def _prepare_acting(agent: RLPDAgent, observations: dict) -> dict:
    if agent.config.end_to_end:
        return _trunk_features(agent.modules.trunk, agent.trunk_params, observations)
    return observations


def _target_values(agent: RLPDAgent, batch: dict, key: jax.Array) -> tuple[jax.Array, jax.Array]:
    """r + discount * mask * min over a random critic subset of Q_target(s', a'), a' ~ pi(s')."""
    k_drop_actor, k_sample, k_subset, k_drop_target = jax.random.split(key, 4)
    next_obs = batch["next_observations"]
    # The actor reads the online encoder through stop_gradient (DrQ).
    actor_encoding = jax.lax.stop_gradient(encode(agent, agent.critic.params["encoder"], next_obs, k_drop_actor))
    mean, log_std = actor_distribution(agent, agent.actor.params, actor_encoding)
    next_actions, next_log_probs = tanh_gaussian_sample(k_sample, mean, log_std)
    indices = subset_indices(k_subset, agent.config.num_critics, agent.config.critic_subset)
    target_encoding = encode(agent, agent.target_critic["encoder"], next_obs, k_drop_target)
    subset_params = gather_critics(agent.target_critic["ensemble"], indices)
    next_qs = agent.modules.target_ensemble.apply({"params": subset_params}, target_encoding, next_actions)
    next_q = jnp.min(next_qs, axis=0)
    if agent.config.backup_entropy:
        next_q = next_q - agent.temperature * next_log_probs
    target = batch["rewards"] + agent.config.discount * batch["masks"] * next_q
    return jax.lax.stop_gradient(target), indices


def critic_loss(params: Any, agent: RLPDAgent, minibatch: dict, target: jax.Array,
                key: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(Mean squared error of every critic against ``target``, the critics' Q values), for ``params``
    of the critic (encoder + ensemble): what the critic step differentiates."""
    encoding = encode(agent, params["encoder"], minibatch["observations"], key)
    qs = agent.modules.ensemble.apply({"params": params["ensemble"]}, encoding, minibatch["actions"])
    return jnp.mean((qs - target[None]) ** 2), qs


def apply_critic_gradients(agent: RLPDAgent, grads: Any) -> tuple[Optimised, Any]:
    """One Adam step of the critic and the Polyak-averaged target that follows it."""
    updates, opt_state = _adam(agent.config.critic_lr).update(grads, agent.critic.opt_state, agent.critic.params)
    params = optax.apply_updates(agent.critic.params, updates)
    return Optimised(params, opt_state), optax.incremental_update(params, agent.target_critic, agent.config.tau)


def critic_step(agent: RLPDAgent, minibatch: dict) -> tuple[RLPDAgent, dict]:
    rng, k_target, k_drop = jax.random.split(agent.rng, 3)
    target, _ = _target_values(agent, minibatch, k_target)
    (loss, qs), grads = jax.value_and_grad(critic_loss, has_aux=True)(agent.critic.params, agent, minibatch,
                                                                      target, k_drop)
    critic, target_params = apply_critic_gradients(agent, grads)
    agent = agent.replace(critic=critic, target_critic=target_params, rng=rng)
    return agent, {"critic_loss": loss, "q": jnp.mean(qs), "target_q": jnp.mean(target)}


def actor_temperature_step(agent: RLPDAgent, minibatch: dict) -> tuple[RLPDAgent, dict]:
    rng, k_drop, k_sample, k_drop_q = jax.random.split(agent.rng, 4)
    obs = minibatch["observations"]
    encoding = jax.lax.stop_gradient(encode(agent, agent.critic.params["encoder"], obs, k_drop))
    temperature = agent.temperature

    smoothness = agent.config.smoothness
    if smoothness:  # the next observations' encoding, as the actor reads it (fold_in: the keys above stay)
        next_encoding = jax.lax.stop_gradient(encode(agent, agent.critic.params["encoder"],
                                                     minibatch["next_observations"], jax.random.fold_in(k_drop, 1)))

    def actor_loss_fn(actor_params):
        mean, log_std = actor_distribution(agent, actor_params, encoding)
        actions, log_probs = tanh_gaussian_sample(k_sample, mean, log_std)
        q_encoding = encode(agent, agent.critic.params["encoder"], obs, k_drop_q)
        qs = agent.modules.ensemble.apply({"params": agent.critic.params["ensemble"]}, q_encoding, actions)
        loss = jnp.mean(temperature * log_probs - jnp.mean(qs, axis=0))
        if smoothness:
            next_mean, _ = actor_distribution(agent, actor_params, next_encoding)
            loss = loss + smoothness * jnp.mean(jnp.sum((jnp.tanh(mean) - jnp.tanh(next_mean)) ** 2, axis=-1))
        return loss, -jnp.mean(log_probs)

    (actor_loss, entropy), grads = jax.value_and_grad(actor_loss_fn, has_aux=True)(agent.actor.params)
    updates, opt_state = _adam(agent.config.actor_lr).update(grads, agent.actor.opt_state, agent.actor.params)
    actor = Optimised(optax.apply_updates(agent.actor.params, updates), opt_state)

    entropy = jax.lax.stop_gradient(entropy)
    temp_loss_fn = lambda log_t: jnp.exp(log_t) * (entropy - agent.target_entropy)  # noqa: E731
    temp_loss, temp_grad = jax.value_and_grad(temp_loss_fn)(agent.log_temperature.params)
    t_updates, t_state = _adam(agent.config.temperature_lr).update(
        temp_grad, agent.log_temperature.opt_state, agent.log_temperature.params)
    log_temperature = Optimised(optax.apply_updates(agent.log_temperature.params, t_updates), t_state)
    agent = agent.replace(actor=actor, log_temperature=log_temperature, rng=rng)
    return agent, {"actor_loss": actor_loss, "entropy": entropy, "temperature_loss": temp_loss,
                   "temperature": jnp.exp(log_temperature.params)}


@jax.jit
def _update(agent: RLPDAgent, batch: dict) -> tuple[RLPDAgent, dict]:
    rng, k_prepare = jax.random.split(agent.rng)
    agent = agent.replace(rng=rng)
    batch = _prepare(agent, batch, k_prepare)
    utd, size = agent.config.utd, agent.config.batch_size
    minibatches = jax.tree_util.tree_map(lambda x: x.reshape((utd, size) + x.shape[1:]), batch)

    def body(carry, minibatch):
        return critic_step(carry, minibatch)

    agent, critic_info = jax.lax.scan(body, agent, minibatches)
    last = jax.tree_util.tree_map(lambda x: x[-1], minibatches)
    agent, actor_info = actor_temperature_step(agent, last)
    info = {k: jnp.mean(v) for k, v in critic_info.items()} | actor_info
    return agent.replace(steps=agent.steps + 1), info


@jax.jit
def _update_many(agent: RLPDAgent, batches: dict) -> tuple[RLPDAgent, dict]:
    return jax.lax.scan(_update, agent, batches)
