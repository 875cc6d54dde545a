"""The HL agent: RLPD pieces, buffers, augmentation, trunk I/O, checkpoints, a tiny training run.

Most tests use a narrow trunk (8 filters) so that they compile and run in seconds; the
architecture is the same ResNet-10 code the CPU and SERL presets use.
"""

from __future__ import annotations

import copy
import csv
import dataclasses
import pickle
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import paper_repro  # noqa: F401 - headless GL before MuJoCo
from paper_repro.agents.high_level import augment, buffers, checkpoint, encoder, networks
from paper_repro.agents.high_level import policy as policy_lib
from paper_repro.agents.high_level import train as train_lib
from paper_repro.agents.high_level.rlpd import RLPDAgent
from paper_repro.config import ConfigError, HighLevelEnvConfig, HLTrainConfig, RLPDConfig, TrunkConfig
from paper_repro.report.stats import wilson_interval
from paper_repro.validate import DataError

TINY_TRUNK = TrunkConfig(num_filters=8, reduce_channels=4)
TINY = RLPDConfig.preset("cpu", batch_size=8, utd=3, critic_hidden=(16, 16), actor_hidden=(16, 16),
                         image_bottleneck=8, proprio_dim=8, trunk=TINY_TRUNK)
SHAPES = encoder.feature_shapes(TINY_TRUNK)


def example_features() -> dict:
    return {"camera": np.zeros(SHAPES["camera"], np.float16), "sonar": np.zeros(SHAPES["sonar"], np.float16),
            "state": np.zeros(21, np.float32)}


def random_batch(rows: int, seed: int = 0) -> dict:
    r = np.random.default_rng(seed)
    obs = lambda: {"camera": r.standard_normal((rows, *SHAPES["camera"])).astype(np.float16),  # noqa: E731
                   "sonar": r.standard_normal((rows, *SHAPES["sonar"])).astype(np.float16),
                   "state": r.standard_normal((rows, 21)).astype(np.float32)}
    return {"observations": obs(), "next_observations": obs(),
            "actions": r.uniform(-1, 1, (rows, 4)).astype(np.float32),
            "rewards": r.standard_normal(rows).astype(np.float32),
            "masks": (r.random(rows) > 0.2).astype(np.float32)}


@pytest.fixture(scope="module")
def agent() -> RLPDAgent:
    return RLPDAgent.create(TINY, example_features(), seed=0)


def leaves_equal(a, b) -> bool:
    return all(np.array_equal(np.asarray(x), np.asarray(y)) for x, y in
               zip(jax.tree_util.tree_leaves(a), jax.tree_util.tree_leaves(b)))


# ---------------------------------------------------------------------- networks


def test_serl_resnet10_trunk_shapes_and_size():
    trunk = networks.ResNetTrunk(reduce_channels=0)
    params = jax.eval_shape(lambda: trunk.init(jax.random.PRNGKey(0), jnp.zeros((1, 84, 84, 3), jnp.uint8)))
    assert sum(int(np.prod(x.shape)) for x in jax.tree_util.tree_leaves(params)) == 4_905_792  # SERL: ~4.9M
    for shape, expected in (((84, 84, 3), (3, 3, 512)), ((100, 100, 3), (4, 4, 512))):
        out = jax.eval_shape(lambda p, x: trunk.apply(p, x), params, jnp.zeros((2, *shape), jnp.float32))
        assert out.shape == (2, *expected)
        assert networks.trunk_output_shape(shape, (1, 1, 1, 1), 0) == expected
    assert networks.trunk_output_shape((84, 84, 3), (1, 1, 1, 1), 32) == (3, 3, 32)


def test_heads_ensemble_and_actor_output_shapes(agent):
    batch = random_batch(5)
    modules = agent.modules
    encoding = modules.encoder.apply({"params": agent.critic.params["encoder"]}, batch["observations"])
    assert encoding.shape == (5, 2 * TINY.image_bottleneck + TINY.proprio_dim)
    assert np.all(np.abs(np.asarray(encoding)) <= 1.0)  # tanh after LayerNorm
    qs = modules.ensemble.apply({"params": agent.critic.params["ensemble"]}, encoding, batch["actions"])
    assert qs.shape == (TINY.num_critics, 5)
    assert len({float(q) for q in np.asarray(qs)[:, 0]}) == TINY.num_critics  # independent critics
    actions = agent.sample_actions(batch["observations"], jax.random.PRNGKey(1))
    assert actions.shape == (5, 4) and np.all(np.abs(np.asarray(actions)) < 1.0)
    mean, log_std = modules.actor.apply({"params": agent.actor.params}, encoding)
    sample, log_prob = networks.tanh_gaussian_sample(jax.random.PRNGKey(2), mean, log_std)
    assert log_prob.shape == (5,) and np.all(np.isfinite(np.asarray(log_prob)))


def test_byte_dropout_rate_and_scaling():
    layer = networks.ByteDropout(0.1)
    x = jnp.ones((400, 250))
    y = np.asarray(layer.apply({}, x, deterministic=False, rngs={"dropout": jax.random.PRNGKey(0)}))
    dropped = np.mean(y == 0)
    assert 0.09 < dropped < 0.113
    assert np.allclose(y[y != 0], 256 / 230)
    assert np.array_equal(np.asarray(layer.apply({}, x, deterministic=True)), np.asarray(x))


# ---------------------------------------------------------------------- RLPD


def test_target_uses_exactly_two_distinct_critics(agent):
    batch = jax.tree_util.tree_map(jnp.asarray, random_batch(TINY.batch_size))
    seen_pairs = set()
    for k in range(20):
        target, indices = agent.target_values(batch, jax.random.PRNGKey(k))
        indices = np.asarray(indices)
        assert indices.shape == (2,) and indices[0] != indices[1]
        seen_pairs.add(tuple(sorted(indices.tolist())))
    assert len(seen_pairs) > 5  # random subsets, not always the same two
    # The target is r + gamma * mask * min over exactly those critics (recomputed by hand).
    key = jax.random.PRNGKey(3)
    target, indices = agent.target_values(batch, key)
    from paper_repro.agents.high_level import rlpd

    k_drop_actor, k_sample, _, k_drop_target = jax.random.split(key, 4)
    enc = rlpd.encode(agent, agent.critic.params["encoder"], batch["next_observations"], k_drop_actor)
    mean, log_std = rlpd.actor_distribution(agent, agent.actor.params, enc)
    next_actions, _ = networks.tanh_gaussian_sample(k_sample, mean, log_std)
    target_enc = rlpd.encode(agent, agent.target_critic["encoder"], batch["next_observations"], k_drop_target)
    all_qs = agent.modules.ensemble.apply({"params": agent.target_critic["ensemble"]}, target_enc, next_actions)
    chosen = np.min(np.asarray(all_qs)[np.asarray(indices)], axis=0)
    expected = np.asarray(batch["rewards"]) + TINY.discount * np.asarray(batch["masks"]) * chosen
    assert np.allclose(np.asarray(target), expected, atol=1e-5)
    assert sorted(np.asarray(rlpd.subset_indices(jax.random.PRNGKey(0), 10, 10)).tolist()) == list(range(10))


def test_update_changes_parameters_and_is_deterministic():
    batch = random_batch(TINY.utd * TINY.batch_size)
    first = RLPDAgent.create(TINY, example_features(), seed=4)
    second = RLPDAgent.create(TINY, example_features(), seed=4)
    assert leaves_equal(first, second)
    a, info_a = first.update(batch)
    b, info_b = second.update(batch)
    assert leaves_equal(a.critic.params, b.critic.params) and leaves_equal(a.actor.params, b.actor.params)
    assert float(info_a["critic_loss"]) == float(info_b["critic_loss"])
    assert not leaves_equal(a.critic.params["ensemble"], first.critic.params["ensemble"])
    assert not leaves_equal(a.critic.params["encoder"], first.critic.params["encoder"])
    assert not leaves_equal(a.actor.params, first.actor.params)
    assert float(a.temperature) != float(first.temperature)
    # The target moved towards the online critic by tau, not onto it.
    assert not leaves_equal(a.target_critic, first.target_critic)
    assert not leaves_equal(a.target_critic, a.critic.params)
    other = RLPDAgent.create(TINY, example_features(), seed=5).update(batch)[0]
    assert not leaves_equal(other.critic.params, a.critic.params)


def _mean_action_jump(agent: RLPDAgent, batch: dict) -> float:
    """Mean squared change of the deterministic action tanh(mu) from each observation to the next."""
    from paper_repro.agents.high_level import rlpd

    means = [rlpd.actor_distribution(agent, agent.actor.params,
                                     rlpd.encode(agent, agent.critic.params["encoder"], batch[key], None))[0]
             for key in ("observations", "next_observations")]
    return float(jnp.mean(jnp.sum((jnp.tanh(means[0]) - jnp.tanh(means[1])) ** 2, axis=-1)))


def test_the_smoothness_term_pulls_consecutive_actions_together_and_is_off_by_default():
    batch = random_batch(TINY.utd * TINY.batch_size, seed=3)
    assert TINY.smoothness == 0.0
    trained = {}
    for weight in (0.0, 10.0):  # a faster actor, so that 20 updates show it
        agent = RLPDAgent.create(dataclasses.replace(TINY, smoothness=weight, actor_lr=3e-3), example_features(), seed=2)
        for _ in range(20):
            agent, _ = agent.update(batch)
        trained[weight] = agent
    plain, smooth = (_mean_action_jump(trained[w], batch) for w in (0.0, 10.0))
    assert smooth < 0.75 * plain, (plain, smooth)
    # the critic's update does not see the term: the first update's critic is the same either way
    once = [RLPDAgent.create(dataclasses.replace(TINY, smoothness=w), example_features(), seed=2).update(batch)[0]
            for w in (0.0, 10.0)]
    assert leaves_equal(once[0].critic.params, once[1].critic.params)
    assert not leaves_equal(once[0].actor.params, once[1].actor.params)
    with pytest.raises(ConfigError, match="smoothness"):
        dataclasses.replace(TINY, smoothness=-1.0)


def test_the_smoothness_field_is_left_out_of_hashes_at_its_default():
    # runs and checkpoints written before the field existed keep their hashes (they resume and load)
    from paper_repro.config import describe, from_dict

    assert "smoothness" not in describe(TINY)
    assert describe(dataclasses.replace(TINY, smoothness=0.5))["smoothness"] == 0.5
    assert encoder.config_hash(dataclasses.replace(TINY, smoothness=0.5)) != encoder.config_hash(TINY)
    assert from_dict(RLPDConfig, describe(TINY)) == TINY
    assert from_dict(RLPDConfig, describe(dataclasses.replace(TINY, smoothness=0.5))).smoothness == 0.5


def test_utd_loop_counts_critic_and_actor_steps(agent):
    batch = random_batch(TINY.utd * TINY.batch_size)
    new, _ = agent.update(batch)
    new, _ = new.update(batch)
    critic_steps = int(new.critic.opt_state[0].count)
    actor_steps = int(new.actor.opt_state[0].count)
    assert (critic_steps, actor_steps, int(new.steps)) == (2 * TINY.utd, 2, 2)
    assert int(new.log_temperature.opt_state[0].count) == 2
    with pytest.raises(ValueError, match="utd \\* batch_size"):
        agent.update(random_batch(TINY.batch_size))


def test_fused_updates_equal_sequential_updates(agent):
    batches = [random_batch(TINY.utd * TINY.batch_size, seed=s) for s in range(3)]
    sequential, infos = agent, []
    for batch in batches:
        sequential, info = sequential.update(batch)
        infos.append(info)
    stacked = jax.tree_util.tree_map(lambda *rows: np.stack(rows), *batches)
    fused, fused_info = agent.update_many(stacked)
    assert int(fused.steps) == int(sequential.steps) == 3
    for x, y in zip(jax.tree_util.tree_leaves(fused), jax.tree_util.tree_leaves(sequential)):
        np.testing.assert_allclose(np.asarray(x), np.asarray(y), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(np.asarray(fused_info["critic_loss"]), [float(i["critic_loss"]) for i in infos],
                               rtol=1e-5)
    with pytest.raises(ValueError, match="k, utd \\* batch_size"):
        agent.update_many(batches[0])


UNROLLED_PROBE = """
import sys, jax, numpy as np
if sys.argv[1] == "unrolled":
    from paper_repro.agents.high_level import cpu_prng
    assert cpu_prng.use_unrolled_threefry()
    assert "while" not in jax.jit(lambda k: jax.random.bits(k, (64,))).lower(jax.random.PRNGKey(0)).compile().as_text()
key = jax.random.PRNGKey(7)
a, b = jax.random.split(key)
out = [jax.random.bits(a, (1000,), np.uint32), jax.random.normal(b, (5, 7)), jax.random.permutation(a, 10),
       jax.jit(lambda k: jax.random.bits(jax.random.fold_in(k, 3), (257,), np.uint32))(b)]
np.savez(sys.argv[2], *[np.asarray(x) for x in out])
"""


def test_unrolled_threefry_draws_the_same_bits(tmp_path):
    import subprocess
    import sys

    files = {}
    for mode in ("rolled", "unrolled"):
        files[mode] = tmp_path / f"{mode}.npz"
        subprocess.run([sys.executable, "-c", UNROLLED_PROBE, mode, str(files[mode])], check=True)
    rolled, unrolled = np.load(files["rolled"]), np.load(files["unrolled"])
    assert len(rolled.files) == 4
    for name in rolled.files:
        np.testing.assert_array_equal(rolled[name], unrolled[name])


def test_end_to_end_path_shifts_images_and_updates():
    cfg = dataclasses.replace(TINY, end_to_end=True, utd=1, batch_size=2)
    trunk = encoder.init_trunk_params(TINY_TRUNK)
    # Small images keep the test quick; the trunk is the same code at any image size.
    example = {"camera": np.zeros((24, 24, 3), np.uint8), "sonar": np.zeros((28, 28, 3), np.float32),
               "state": np.zeros(21, np.float32)}
    with pytest.raises(ValueError, match="trunk_params"):
        RLPDAgent.create(cfg, example)
    agent = RLPDAgent.create(cfg, example, trunk_params=trunk)
    r = np.random.default_rng(0)
    obs = lambda: {"camera": r.integers(0, 255, (2, 24, 24, 3), dtype=np.uint8),  # noqa: E731
                   "sonar": r.random((2, 28, 28, 3), dtype=np.float32), "state": r.standard_normal((2, 21)).astype(np.float32)}
    batch = {"observations": obs(), "next_observations": obs(), "actions": np.zeros((2, 4), np.float32),
             "rewards": np.ones(2, np.float32), "masks": np.ones(2, np.float32)}
    new, info = agent.update(batch)
    assert np.isfinite(float(info["critic_loss"]))
    assert leaves_equal(new.trunk_params, agent.trunk_params)  # frozen
    assert not leaves_equal(new.critic.params, agent.critic.params)


# ---------------------------------------------------------------------- augmentation


def test_drq_shift_keeps_shape_and_shifts():
    r = np.random.default_rng(0)
    images = jnp.asarray(r.integers(0, 255, (6, 84, 84, 3), dtype=np.uint8))
    shifted = augment.drq_shift(jax.random.PRNGKey(0), images, 4)
    assert shifted.shape == images.shape and shifted.dtype == images.dtype
    assert not np.array_equal(np.asarray(shifted), np.asarray(images))
    same = augment.shift(images, jnp.full((6, 2), 4), 4)
    assert np.array_equal(np.asarray(same), np.asarray(images))  # offset (pad, pad) is the identity
    moved = np.asarray(augment.shift(images, jnp.zeros((6, 2), jnp.int32), 4))
    assert np.array_equal(moved[:, 4:, 4:], np.asarray(images)[:, :-4, :-4])  # content moves down-right by 4
    assert np.array_equal(moved[:, :4, 4:], np.repeat(np.asarray(images)[:, :1, :-4], 4, axis=1))  # edge mode
    offsets = np.asarray(augment.random_offsets(jax.random.PRNGKey(1), 1000, 4))
    assert offsets.min() == 0 and offsets.max() == 8  # uniform over [0, 2 pad]
    separate = [np.asarray(augment.drq_shift(k, images, 4)) for k in jax.random.split(jax.random.PRNGKey(2))]
    assert not np.array_equal(*separate)  # obs and next obs get their own shifts


def test_cached_views_are_shifted_trunk_features_and_sampled_per_row():
    params = encoder.init_trunk_params(TINY_TRUNK)
    views3 = encoder.FeatureExtractor(TINY_TRUNK, params, views=3, pad=4, seed=0)
    plain = encoder.FeatureExtractor(TINY_TRUNK, params, views=1, pad=4, seed=0)
    r = np.random.default_rng(0)
    images = {"camera": r.integers(0, 255, (2, 84, 84, 3), dtype=np.uint8),
              "sonar": r.random((2, 100, 100, 3), dtype=np.float32)}
    feats, base = views3(images), plain(images)
    assert feats["camera"].shape == (2, 3, *SHAPES["camera"]) and feats["camera"].dtype == np.float16
    assert np.array_equal(feats["camera"][:, 0], base["camera"][:, 0])  # view 0: unshifted
    assert not np.array_equal(feats["camera"][:, 1], feats["camera"][:, 0])
    assert not np.array_equal(feats["sonar"][:, 2], feats["sonar"][:, 0])
    # The buffer draws one view per row, separately for observation and next observation.
    buffer = buffers.FeatureBuffer(4, SHAPES, views=3)
    tagged = lambda v: np.stack([np.full(SHAPES["camera"], k, np.float16) for k in range(3)])[None]  # noqa: E731
    obs = {"camera": tagged(0), "sonar": np.zeros((1, 3, *SHAPES["sonar"]), np.float16), "state": np.zeros((1, 21))}
    buffer.add_batch(obs, np.zeros((1, 4)), np.zeros(1), np.zeros(1, bool), obs)
    batch = buffer.gather(np.zeros(300, np.int64), np.random.default_rng(0))
    obs_views = batch["observations"]["camera"][:, 0, 0, 0]
    next_views = batch["next_observations"]["camera"][:, 0, 0, 0]
    assert set(obs_views.tolist()) == {0, 1, 2} and not np.array_equal(obs_views, next_views)


def test_trunks_side_by_side_give_the_features_of_each_trunk_in_turn():
    # The extractor runs the camera's and the sonar's trunk in two threads; the features must be
    # those of one trunk after the other, with the views' offsets drawn camera first from its rng.
    params = encoder.init_trunk_params(TINY_TRUNK)
    extractor = encoder.FeatureExtractor(TINY_TRUNK, params, views=2, pad=4, seed=5)
    r = np.random.default_rng(1)
    images = {"camera": r.integers(0, 255, (3, 84, 84, 3), dtype=np.uint8),
              "sonar": r.random((3, 100, 100, 3), dtype=np.float32)}
    for _ in range(3):  # the rng moves on, so each call draws new offsets, as in turn
        rng_before = copy.deepcopy(extractor.rng)
        feats = extractor(images)
        for key in encoder.IMAGE_KEYS:
            offsets = np.stack([augment.view_offsets(rng_before, 2, 4) for _ in range(3)])
            expected = encoder._trunk_views(TINY_TRUNK, 4, extractor.params[key], jnp.asarray(images[key]),
                                            jnp.asarray(offsets))
            assert np.array_equal(feats[key], np.asarray(expected)), key
        assert extractor.rng.bit_generator.state == rng_before.bit_generator.state  # the same draws, no more


# ---------------------------------------------------------------------- buffers


def filled_buffer(rows: int, reward: float, name: str, capacity: int | None = None) -> buffers.FeatureBuffer:
    buffer = buffers.FeatureBuffer(capacity or rows, SHAPES, views=1, name=name)
    feats = {"camera": np.zeros((rows, 1, *SHAPES["camera"]), np.float16),
             "sonar": np.zeros((rows, 1, *SHAPES["sonar"]), np.float16), "state": np.zeros((rows, 21), np.float32)}
    buffer.add_batch(feats, np.zeros((rows, 4)), np.full(rows, reward), np.zeros(rows, bool), feats)
    return buffer


def test_symmetric_sampling_interleaves_demo_and_online_rows():
    demos, online = filled_buffer(30, 1.0, "demos"), filled_buffer(50, -1.0, "online")
    batch = buffers.symmetric_batch(demos, online, np.random.default_rng(0), TINY.utd * TINY.batch_size)
    rewards = batch["rewards"]
    assert np.all(rewards[0::2] == 1.0) and np.all(rewards[1::2] == -1.0)
    for minibatch in rewards.reshape(TINY.utd, TINY.batch_size):  # every UTD split stays half and half
        assert np.sum(minibatch == 1.0) == TINY.batch_size // 2
    with pytest.raises(buffers.BufferError, match="even"):
        buffers.symmetric_batch(demos, online, np.random.default_rng(0), 7)


def test_buffer_rejects_wrong_shapes_and_saves_in_chunks(tmp_path):
    buffer = filled_buffer(10, 0.5, "online", capacity=15)
    wrong = {"camera": np.zeros((1, 1, 3, 3, 99), np.float16), "sonar": np.zeros((1, 1, *SHAPES["sonar"]), np.float16),
             "state": np.zeros((1, 21))}
    with pytest.raises(buffers.BufferError, match="camera.*expected"):
        buffer.add_batch(wrong, np.zeros((1, 4)), np.zeros(1), np.zeros(1, bool), wrong)
    buffer.save(tmp_path / "b")
    loaded = buffers.FeatureBuffer.load(tmp_path / "b", capacity=20)
    assert len(loaded) == 10 and loaded.capacity == 20
    assert np.array_equal(loaded.arrays["rewards"][:10], buffer.arrays["rewards"][:10])
    full = filled_buffer(10, 0.5, "full")
    full.save(tmp_path / "full")
    with pytest.raises(buffers.BufferError, match="full ring buffer"):
        buffers.FeatureBuffer.load(tmp_path / "full", capacity=20)
    with pytest.raises(buffers.BufferError, match="empty"):
        buffers.FeatureBuffer(3, SHAPES, 1).sample(np.random.default_rng(0), 2)


# ---------------------------------------------------------------------- trunk weights and checkpoints


def test_serl_imagenet_file_loads_into_the_trunk(tmp_path):
    full = TrunkConfig()  # SERL's ResNet-10, 512 channels
    reference = encoder.init_trunk_params(full, seed=3)["camera"]
    serl_like = {k: {kk: dict(vv) if isinstance(vv, dict) else vv for kk, vv in v.items()}
                 for k, v in jax.tree_util.tree_map(np.asarray, reference).items()}
    path = tmp_path / "resnet10_params.pkl"
    path.write_bytes(pickle.dumps(serl_like))
    params = encoder.load_serl_params(path, full)
    assert set(params) == {"camera", "sonar"}
    assert leaves_equal(params["camera"], reference) and leaves_equal(params["sonar"], reference)
    reduced = encoder.load_serl_params(path, TrunkConfig(reduce_channels=32))
    assert reduced["camera"]["reduce"]["kernel"].shape == (1, 1, 512, 32)
    wrapped = tmp_path / "wrapped.pkl"
    wrapped.write_bytes(pickle.dumps({"params": serl_like}))
    assert leaves_equal(encoder.load_serl_params(wrapped, full)["camera"], reference)
    broken = dict(serl_like)
    broken.pop("ResNetBlock_2")
    (tmp_path / "broken.pkl").write_bytes(pickle.dumps(broken))
    with pytest.raises(encoder.EncoderError, match="ResNetBlock_2"):
        encoder.load_serl_params(tmp_path / "broken.pkl", full)
    with pytest.raises(encoder.EncoderError, match="stages"):
        encoder.load_serl_params(path, TINY_TRUNK)


def test_trunk_file_round_trip_and_mismatch(tmp_path):
    params = encoder.init_trunk_params(TINY_TRUNK)
    encoder.save_trunk(tmp_path / "enc.npz", params, TINY_TRUNK)
    loaded, meta = encoder.load_trunk(tmp_path / "enc.npz", TINY_TRUNK)
    assert np.allclose(loaded["camera"]["conv_init"]["kernel"], params["camera"]["conv_init"]["kernel"], atol=1e-2)
    with pytest.raises(encoder.EncoderError, match="trunk"):
        encoder.load_trunk(tmp_path / "enc.npz", TrunkConfig(num_filters=8, reduce_channels=16))


def test_mismatched_observation_shapes_are_refused():
    extractor = encoder.FeatureExtractor(TINY_TRUNK, encoder.init_trunk_params(TINY_TRUNK))
    with pytest.raises(encoder.EncoderError, match=r"camera.*\(N, 84, 84, 3\)"):
        extractor({"camera": np.zeros((1, 64, 64, 3), np.uint8), "sonar": np.zeros((1, 100, 100, 3), np.float32)})
    with pytest.raises(ValueError, match="state"):
        policy_lib.check_state({"state": np.zeros(15)})


def test_agent_checkpoint_round_trip_and_config_mismatch(tmp_path, agent):
    trained, _ = agent.update(random_batch(TINY.utd * TINY.batch_size))
    checkpoint.save_agent(tmp_path / "agent.npz", trained, SHAPES)
    restored = checkpoint.load_agent(tmp_path / "agent.npz", RLPDAgent.create(TINY, example_features(), seed=9), SHAPES)
    assert leaves_equal(restored, trained)
    assert jax.tree_util.tree_structure(restored) == jax.tree_util.tree_structure(trained)
    other = RLPDAgent.create(dataclasses.replace(TINY, critic_hidden=(16, 32)), example_features())
    with pytest.raises(checkpoint.CheckpointError, match="critic_hidden"):
        checkpoint.load_agent(tmp_path / "agent.npz", other, SHAPES)
    with pytest.raises(checkpoint.CheckpointError, match="features"):
        checkpoint.load_agent(tmp_path / "agent.npz", agent, {"camera": (3, 3, 5), "sonar": (4, 4, 4)})
    checkpoint.save_policy(tmp_path / "policy.npz", trained, SHAPES)
    with pytest.raises(checkpoint.CheckpointError, match="not a full agent"):
        checkpoint.load_agent(tmp_path / "policy.npz", agent, SHAPES)


def test_action_scaling_round_trip():
    normalised = np.array([-1.0, 0.0, 0.5, 1.0], np.float32)
    env_action = policy_lib.to_env_action(normalised)
    assert np.allclose(env_action, [-1.9, 0.0, 0.95, np.pi])
    assert np.allclose(policy_lib.to_normalised(env_action), normalised)


def test_wilson_interval():
    assert wilson_interval(20, 20) == pytest.approx((0.8389, 1.0), abs=1e-4)
    assert wilson_interval(0, 20)[0] == 0.0
    low, high = wilson_interval(10, 20)
    assert low < 0.5 < high and high - 0.5 == pytest.approx(0.5 - low)
    with pytest.raises(ValueError, match="successes"):
        wilson_interval(21, 20)


# ---------------------------------------------------------------------- training


def write_demos(folder, episodes: int = 2, steps: int = 3) -> None:
    from paper_repro.demos import dataset

    r = np.random.default_rng(0)
    made = []
    for k in range(episodes):
        obs = {"camera": r.integers(0, 255, (steps + 1, 84, 84, 3), dtype=np.uint8),
               "sonar": r.random((steps + 1, 100, 100, 3), dtype=np.float32),
               "state": r.standard_normal((steps + 1, 21)).astype(np.float32)}
        made.append(dataset.Episode(obs, r.uniform(-1.9, 1.9, (steps, 4)).astype(np.float32),
                                    -np.ones(steps, np.float32), np.eye(steps, dtype=bool)[-1], np.zeros(steps, bool),
                                    {"success": True, "ll_controller": "pd", "subgoal_reference": "held"}))
    dataset.save_dataset(folder, made)


def tiny_train_config(**overrides) -> HLTrainConfig:
    """A training run of a few env steps on the tiny agent, with an evaluation and a checkpoint."""
    env_config = dataclasses.replace(HighLevelEnvConfig(), max_episode_steps=3)
    return HLTrainConfig(**{"agent": dataclasses.replace(TINY, utd=2, batch_size=4), "env": env_config,
                            "controller": "pd", "total_env_steps": 6, "learning_starts": 2, "buffer_capacity": 100,
                            "eval_every": 3, "eval_episodes_per_area": 1, "checkpoint_every": 3, "demo_batch": 4,
                            **overrides})


def test_empty_demo_set_is_refused(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(train_lib.DemoError, match="empty"):
        train_lib.load_demos(tmp_path / "empty")
    extractor = encoder.FeatureExtractor(TINY_TRUNK, encoder.init_trunk_params(TINY_TRUNK))
    with pytest.raises(train_lib.DemoError, match="empty"):
        train_lib.demo_buffer([], extractor, 1, 4)


def test_tiny_training_run_writes_progress_checkpoint_and_resumes(tmp_path):
    from paper_repro.envs.high_level import HighLevelEnv

    write_demos(tmp_path / "demos")
    config = tiny_train_config(run_name="hl_test")
    env = HighLevelEnv(config.env, controller="pd")
    first = train_lib.train(config, demo_path=tmp_path / "demos", fresh=True, progress=False,
                            allow_random_trunk=True, env=env)
    run = Path(first["run"])
    assert first["env_steps"] >= 6 and first["updates"] >= 1 and first["stop_reason"] == "total_env_steps"
    for name in ("progress.csv", "encoder.npz", "demo_buffer/buffer.json", "summary.json", "checkpoint/agent.npz",
                 "checkpoint/state.json", "checkpoint/policy.npz", "checkpoint/encoder.npz",
                 "checkpoint/online_buffer/buffer.json", "checkpoint/progress.csv", "checkpoint/manifest.json"):
        assert (run / name).exists(), name
    with open(run / "progress.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert rows and {"env_steps", "wall_clock_s", "updates", "eval_success_rate", "eval_return_mean"} <= set(rows[0])
    # Resume with a bigger budget: continues from the checkpoint, keeps its buffer and rows.
    # Resume with a bigger budget (and rerun recordings of the evaluation episodes): continues from
    # the checkpoint, keeps its buffer and rows.
    from paper_repro import paths

    resumed = train_lib.train(dataclasses.replace(config, total_env_steps=9, record_eval=True),
                              demo_path=tmp_path / "demos", progress=False, env=env)
    assert resumed["env_steps"] >= 9 and resumed["updates"] > first["updates"]
    recordings = sorted(paths.recordings_dir().glob("hl_train_eval*_near_cube.rrd"))
    assert recordings and recordings[-1].stat().st_size > 1000
    with open(run / "progress.csv") as handle:
        assert len(list(csv.DictReader(handle))) > len(rows)
    # Another configuration into the same run is refused with the differing field named.
    with pytest.raises(ConfigError, match="learning_starts"):
        train_lib.train(dataclasses.replace(config, learning_starts=3), demo_path=tmp_path / "demos",
                        progress=False, env=env)
    # The saved policy acts in the env's bounds.
    header, params = checkpoint.load_policy_arrays(run / "checkpoint" / "policy.npz")
    trunk, _ = encoder.load_trunk(run / "encoder.npz", TINY_TRUNK)
    extractor = encoder.FeatureExtractor(TINY_TRUNK, trunk)
    pol = policy_lib.HLPolicy(policy_lib.rlpd_config_from(header), extractor, params)
    obs, _ = env.reset(seed=0)
    action = pol.act(obs)
    assert action.shape == (4,) and np.all(np.abs(action[:3]) <= 1.9) and abs(action[3]) <= np.pi
    # policy.npz + encoder.npz of the run's checkpoint, a policy folder verified by its manifest
    assert np.array_equal(policy_lib.load_policy(run / "checkpoint").act(obs), action)
    # A policy beside a trunk it was not trained on (e.g. re-pretrained) is refused.
    import shutil

    shutil.copytree(run / "checkpoint", tmp_path / "copy", ignore=shutil.ignore_patterns("*buffer*"))
    encoder.save_trunk(tmp_path / "copy" / "encoder.npz", encoder.init_trunk_params(TINY_TRUNK, seed=5), TINY_TRUNK)
    with pytest.raises(DataError, match=r"encoder\.npz: does not match the checkpoint's manifest"):
        policy_lib.load_policy(tmp_path / "copy")
    (tmp_path / "copy" / "manifest.json").unlink()
    with pytest.raises(checkpoint.CheckpointError, match="trunk weights"):
        policy_lib.load_policy(tmp_path / "copy")
    env.close()


def test_the_same_seed_trains_the_same_parameters_bit_for_bit(tmp_path):
    """Same seed, same machine: two fresh runs end with identical agents and identical progress rows
    (wall clock aside); another seed gives other parameters, so the comparison can fail."""
    from paper_repro.envs.high_level import HighLevelEnv

    write_demos(tmp_path / "demos")

    def trained(seed: int, run_name: str):
        config = tiny_train_config(seed=seed, run_name=run_name)
        env = HighLevelEnv(config.env, controller="pd")
        run = Path(train_lib.train(config, demo_path=tmp_path / "demos", fresh=True, progress=False,
                                   allow_random_trunk=True, env=env)["run"])
        env.close()
        _, arrays = checkpoint.load_policy_arrays(run / "checkpoint" / "policy.npz")
        with open(run / "progress.csv") as handle:
            rows = [{k: v for k, v in row.items() if k != "wall_clock_s"} for row in csv.DictReader(handle)]
        return jax.tree_util.tree_leaves(arrays), rows

    first, first_rows = trained(3, "hl_repeat_a")
    again, again_rows = trained(3, "hl_repeat_b")
    other, _ = trained(4, "hl_repeat_c")
    assert len(first) == len(again) and all(np.array_equal(a, b) for a, b in zip(first, again))
    assert first_rows == again_rows and first_rows
    assert not all(np.array_equal(a, b) for a, b in zip(first, other))


def test_success_table_and_trajectory_figure_from_records(tmp_path, monkeypatch):
    from paper_repro.experiments import paper_numbers, success_tables

    records = []
    for area in success_tables.SEEN + success_tables.UNSEEN:
        for i in range(4):
            records.append({"goal_area": area, "success": i < 3, "goal": [10.0, 0.0, 2.0],
                            "path": [[0.0, 0.0, 2.0], [5.0, float(i), 2.0], [9.0, 0.5, 2.0]]})
    rows = success_tables.success_rows(records, paper_numbers.TESTS)
    assert rows[0][:3] == ["Seen goals", "paper", "20/20 (84-100 %)"]
    assert rows[1][2] == "3/4 (30-95 %)" and rows[3][0] == "Unseen goals"
    written = success_tables.write_success_table("table_tests_check", records, paper_numbers.TESTS, "check")
    assert {p.suffix for p in written.values()} == {".md", ".csv", ".tex"}
    assert "19/20" in written["md"].read_text()
    image = success_tables.trajectory_figure(records, success_tables.UNSEEN, "Unseen", tmp_path / "t.png")
    import cv2

    picture = cv2.imread(str(image))
    assert picture is not None and picture.shape[0] > 100
    assert np.any(np.all(picture == success_tables.FAILURE_BGR, axis=-1))  # failed paths drawn in red


def test_the_trunk_source_is_recorded_relative_to_the_checkout():
    """Shipped trunk metadata must read the same in every clone (no absolute paths)."""
    from paper_repro.agents.high_level import encoder as encoder_lib
    from paper_repro.config import RLPD_PRESETS

    if not encoder_lib.shipped_encoder_path().exists():
        pytest.skip("no shipped trunk in this checkout")
    _, source = encoder_lib.resolve_trunk(RLPD_PRESETS["cpu"].trunk)
    assert source["source"] == "pretrained" and not Path(source["path"]).is_absolute(), source
