"""Flax networks of the HL agent: SERL's ResNet-10 trunk, its trainable heads, actor and critics.

The trunk follows SERL's ``resnet_v1.py`` (stages 1-1-1-1, GroupNorm with 4 groups, no conv
biases, ImageNet input normalisation) and uses the same parameter names (``conv_init``,
``norm_init``, ``ResNetBlock_i/{Conv_0,MyGroupNorm_0,Conv_1,MyGroupNorm_1,conv_proj,norm_proj}``)
so that SERL's pickled ImageNet parameters drop straight into it (``encoder.load_serl_params``).
An optional 1x1 ``reduce`` convolution after the last stage is part of the *frozen* trunk: it
shrinks the 512-channel map so that cached features are small and the heads are cheap on a CPU.

Everything trainable works on trunk feature maps, never on pixels: ``ImageHead`` is SERL's
head (learned spatial embeddings, 8 per channel -> dropout 0.1 -> Dense -> LayerNorm -> tanh),
``Encoder`` joins a camera head, a sonar head and SERL's proprioception layer (Dense 64 ->
LayerNorm -> tanh), ``QEnsemble`` is the critic ensemble (``nn.vmap`` over critics that see the
same encoding), ``Actor`` the tanh-Gaussian policy head.
"""

from __future__ import annotations

from typing import Callable, Sequence

import flax.linen as nn
import jax
import jax.numpy as jnp
import numpy as np

IMAGENET_MEAN = np.array([0.485, 0.456, 0.406], np.float32)
IMAGENET_STD = np.array([0.229, 0.224, 0.225], np.float32)
LOG_STD_MIN, LOG_STD_MAX = float(np.log(1e-5)), float(np.log(5.0))  # SERL's std_min / std_max


def activation(name: str) -> Callable[[jnp.ndarray], jnp.ndarray]:
    """A Flax activation by name (SERL's image agents use tanh in the MLPs)."""
    if not hasattr(nn, name):
        raise ValueError(f"activation {name!r} is not a flax.linen function (try 'tanh', 'relu', 'swish')")
    return getattr(nn, name)


def image_to_unit(image: jnp.ndarray) -> jnp.ndarray:
    """uint8 [0, 255] camera or float [0, 1] sonar -> float32 in [0, 1]."""
    if jnp.issubdtype(image.dtype, jnp.integer):
        return image.astype(jnp.float32) / 255.0
    return image.astype(jnp.float32)


class ResNetBlock(nn.Module):
    """A basic residual block; submodule names match SERL's ``ResNetBlock``."""

    filters: int
    strides: tuple[int, int] = (1, 1)

    @nn.compact
    def __call__(self, x):
        conv = lambda f, k, s=(1, 1), name=None: nn.Conv(  # noqa: E731
            f, k, s, use_bias=False, kernel_init=nn.initializers.kaiming_normal(), name=name)
        norm = lambda name: nn.GroupNorm(num_groups=4, epsilon=1e-5, name=name)  # noqa: E731
        y = conv(self.filters, (3, 3), self.strides, "Conv_0")(x)
        y = nn.relu(norm("MyGroupNorm_0")(y))
        y = conv(self.filters, (3, 3), name="Conv_1")(y)
        y = norm("MyGroupNorm_1")(y)
        residual = x
        if residual.shape != y.shape:
            residual = conv(self.filters, (1, 1), self.strides, "conv_proj")(residual)
            residual = norm("norm_proj")(residual)
        return nn.relu(residual + y)


class ResNetTrunk(nn.Module):
    """SERL's ResNet-10 up to the last stage (``pre_pooling=True``), plus an optional reduction.

    Input: (..., H, W, 3) images, uint8 or float in [0, 1]; output (..., h, w, C) with
    C = 512 or ``reduce_channels``. 84x84 -> 3x3, 100x100 -> 4x4.
    """

    stage_sizes: Sequence[int] = (1, 1, 1, 1)
    num_filters: int = 64
    reduce_channels: int = 0

    @nn.compact
    def __call__(self, images):
        x = (image_to_unit(images) - IMAGENET_MEAN) / IMAGENET_STD
        x = nn.Conv(self.num_filters, (7, 7), (2, 2), padding=[(3, 3), (3, 3)], use_bias=False,
                    kernel_init=nn.initializers.kaiming_normal(), name="conv_init")(x)
        x = nn.relu(nn.GroupNorm(num_groups=4, epsilon=1e-5, name="norm_init")(x))
        x = nn.max_pool(x, (3, 3), strides=(2, 2), padding="SAME")
        block = 0
        for stage, size in enumerate(self.stage_sizes):
            for j in range(size):
                strides = (2, 2) if stage > 0 and j == 0 else (1, 1)
                x = ResNetBlock(self.num_filters * 2**stage, strides, name=f"ResNetBlock_{block}")(x)
                block += 1
        if self.reduce_channels:
            # A fixed linear projection (trained only in pretraining): keeps the cache small.
            x = nn.Conv(self.reduce_channels, (1, 1), use_bias=False,
                        kernel_init=nn.initializers.orthogonal(), name="reduce")(x)
        return x


def trunk_output_shape(image_shape: Sequence[int], stage_sizes: Sequence[int], reduce_channels: int,
                       num_filters: int = 64) -> tuple[int, int, int]:
    """The feature-map shape the trunk makes from an (H, W, C) image, without running it."""
    h, w = image_shape[:2]
    down = lambda n: -(-n // 2)  # noqa: E731 - SAME-padded stride-2 size
    h, w = down(h), down(w)  # conv_init, stride 2, padding 3
    h, w = down(h), down(w)  # max pool
    for _ in range(len(stage_sizes) - 1):
        h, w = down(h), down(w)
    channels = reduce_channels or num_filters * 2 ** (len(stage_sizes) - 1)
    return int(h), int(w), int(channels)


class SpatialLearnedEmbeddings(nn.Module):
    """SERL's pooling: ``num_features`` learned (h, w) weightings per channel."""

    num_features: int = 8

    @nn.compact
    def __call__(self, features):
        h, w, c = features.shape[-3:]
        kernel = self.param("kernel", nn.initializers.lecun_normal(), (h, w, c, self.num_features))
        out = jnp.einsum("...hwc,hwcf->...cf", features, kernel)
        return out.reshape(*features.shape[:-3], c * self.num_features)


class ByteDropout(nn.Module):
    """Dropout whose keep mask comes from random *bytes*, four per 32-bit random word.

    XLA's CPU random-number generator costs ~20 ns per 32-bit word, so ``nn.Dropout`` on the
    heads' 256-4096 features per image was a fifth of a CPU update. Comparing bytes with
    ``round(256 (1 - rate))`` needs a quarter of the words; the realised rate is quantised to
    1/256 (0.1 -> 0.1016). Kept units are scaled by 1 / keep probability, as in ``nn.Dropout``.
    """

    rate: float = 0.1

    @nn.compact
    def __call__(self, x, deterministic: bool = True):
        if deterministic or self.rate == 0.0:
            return x
        threshold = int(round(256 * (1.0 - self.rate)))
        size = int(np.prod(x.shape))
        words = jax.random.bits(self.make_rng("dropout"), (-(-size // 4),), jnp.uint32)
        random_bytes = jax.lax.bitcast_convert_type(words, jnp.uint8).reshape(-1)[:size].reshape(x.shape)
        keep = random_bytes < threshold
        return jnp.where(keep, x * (256.0 / threshold), 0.0).astype(x.dtype)


class ImageHead(nn.Module):
    """SERL's trainable head over a frozen feature map: embeddings -> dropout -> Dense -> LN -> tanh."""

    bottleneck: int = 256
    num_features: int = 8
    dropout: float = 0.1

    @nn.compact
    def __call__(self, features, train: bool = False):
        x = SpatialLearnedEmbeddings(self.num_features)(features.astype(jnp.float32))
        x = ByteDropout(self.dropout)(x, deterministic=not train)
        x = nn.Dense(self.bottleneck)(x)
        return nn.tanh(nn.LayerNorm()(x))


class Encoder(nn.Module):
    """Camera head, sonar head and proprioception layer, concatenated (SERL's EncodingWrapper)."""

    bottleneck: int = 256
    num_features: int = 8
    dropout: float = 0.1
    proprio_dim: int = 64

    @nn.compact
    def __call__(self, features: dict, train: bool = False):
        camera = ImageHead(self.bottleneck, self.num_features, self.dropout, name="camera")(features["camera"], train)
        sonar = ImageHead(self.bottleneck, self.num_features, self.dropout, name="sonar")(features["sonar"], train)
        state = nn.Dense(self.proprio_dim, kernel_init=nn.initializers.xavier_uniform(), name="proprio")(
            features["state"].astype(jnp.float32))
        state = nn.tanh(nn.LayerNorm(name="proprio_norm")(state))
        return jnp.concatenate([camera, sonar, state], axis=-1)


class MLP(nn.Module):
    """Dense -> LayerNorm -> activation per hidden layer (SERL's MLP with use_layer_norm)."""

    hidden_dims: Sequence[int]
    activation: str = "tanh"

    @nn.compact
    def __call__(self, x):
        act = activation(self.activation)
        for size in self.hidden_dims:
            x = act(nn.LayerNorm()(nn.Dense(size, kernel_init=nn.initializers.xavier_uniform())(x)))
        return x


class QValue(nn.Module):
    """One critic: MLP over [encoding, action] -> scalar Q."""

    hidden_dims: Sequence[int]
    activation: str = "tanh"

    @nn.compact
    def __call__(self, encoding, actions):
        x = MLP(self.hidden_dims, self.activation)(jnp.concatenate([encoding, actions], axis=-1))
        return nn.Dense(1, kernel_init=nn.initializers.xavier_uniform())(x)[..., 0]


class QEnsemble(nn.Module):
    """``size`` independent critics on the same inputs (``nn.vmap`` over their parameters).

    Output (size, batch). Parameters have a leading axis of length ``size``, so a subset of
    critics is a gather on that axis, evaluated with a ``QEnsemble`` of the subset's size.
    """

    size: int
    hidden_dims: Sequence[int]
    activation: str = "tanh"

    @nn.compact
    def __call__(self, encoding, actions):
        ensemble = nn.vmap(QValue, variable_axes={"params": 0}, split_rngs={"params": True},
                           in_axes=None, out_axes=0, axis_size=self.size)
        return ensemble(self.hidden_dims, self.activation, name="critics")(encoding, actions)


class Actor(nn.Module):
    """Tanh-Gaussian policy head: MLP -> (mean, log std), SERL's "exp" std clipped to [1e-5, 5]."""

    hidden_dims: Sequence[int]
    action_dim: int
    activation: str = "tanh"

    @nn.compact
    def __call__(self, encoding):
        x = MLP(self.hidden_dims, self.activation)(encoding)
        mean = nn.Dense(self.action_dim, kernel_init=nn.initializers.xavier_uniform(), name="mean")(x)
        log_std = nn.Dense(self.action_dim, kernel_init=nn.initializers.xavier_uniform(), name="log_std")(x)
        return mean, jnp.clip(log_std, LOG_STD_MIN, LOG_STD_MAX)


def tanh_gaussian_sample(key, mean, log_std):
    """A reparameterised sample in (-1, 1)^A and its log-probability (tanh change of variables)."""
    noise = jax.random.normal(key, mean.shape, mean.dtype)
    pre_tanh = mean + jnp.exp(log_std) * noise
    action = jnp.tanh(pre_tanh)
    log_prob = jnp.sum(-0.5 * noise**2 - log_std - 0.5 * jnp.log(2.0 * jnp.pi), axis=-1)
    # log |d tanh(u)/du| = 2 (log 2 - u - softplus(-2u)), numerically stable
    log_prob -= jnp.sum(2.0 * (jnp.log(2.0) - pre_tanh - jax.nn.softplus(-2.0 * pre_tanh)), axis=-1)
    return action, log_prob
