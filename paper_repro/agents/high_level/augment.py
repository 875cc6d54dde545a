"""DrQ's random-shift augmentation, on images and as cached feature views.

On images (end-to-end path): pad each image by ``pad`` pixels in edge mode and crop back to
its size at a uniformly random offset in [0, 2 pad]^2, independently per image (DrQ, SERL's
``batched_random_crop`` with padding 4). The update draws separate shifts for observations and
next observations.

On the cached path the trunk never runs inside an update, so an image can't be shifted there.
The equivalent we use: when a frame's trunk features are computed (once, at the env step or
when the demos are loaded) we compute them for ``views`` versions of the frame, view 0
unshifted (the one the policy acts on) and views 1.. shifted by DrQ's random shift; the
buffer stores all of them and every sample picks one view per row, independently for the
observation and the next observation (``buffers.FeatureBuffer.sample``). With ``views=1``
the cached path has no augmentation. Shifting the 3x3 / 4x4 feature map itself by a cell was
rejected: one cell is ~28 pixels, a third of the field of view, which would move an obstacle
from left to centre, not the few pixels DrQ moves it.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np


def shift(images: jnp.ndarray, offsets: jnp.ndarray, pad: int) -> jnp.ndarray:
    """Crop each image of (B, H, W, C) from its edge-padded copy at ``offsets`` (B, 2) = (row, col).

    Offset (pad, pad) returns the image unchanged; (0, 0) moves content down-right by ``pad``.
    """
    if pad == 0:
        return images
    h, w, c = images.shape[-3:]
    padded = jnp.pad(images, ((0, 0), (pad, pad), (pad, pad), (0, 0)), mode="edge")

    def crop(image, offset):
        return jax.lax.dynamic_slice(image, (offset[0], offset[1], 0), (h, w, c))

    return jax.vmap(crop)(padded, offsets.astype(jnp.int32))


def random_offsets(key: jax.Array, batch: int, pad: int) -> jnp.ndarray:
    """DrQ's offsets: uniform integers in [0, 2 pad] for rows and columns, per image."""
    return jax.random.randint(key, (batch, 2), 0, 2 * pad + 1)


def drq_shift(key: jax.Array, images: jnp.ndarray, pad: int = 4) -> jnp.ndarray:
    """DrQ random shift of a batch of images (B, H, W, C); dtype and shape are kept."""
    if pad == 0:
        return images
    return shift(images, random_offsets(key, images.shape[0], pad), pad)


def view_offsets(rng: np.random.Generator, views: int, pad: int) -> np.ndarray:
    """Offsets for the cached views of one frame: view 0 unshifted, the rest DrQ-random."""
    offsets = np.full((views, 2), pad, np.int32)
    if views > 1:
        offsets[1:] = rng.integers(0, 2 * pad + 1, size=(views - 1, 2))
    return offsets
