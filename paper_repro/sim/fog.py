"""Underwater fog: per-pixel, per-channel Beer-Lambert attenuation with backscatter.

    I_c = J_c exp(-beta_c d) + B_c (1 - exp(-beta_c d)),   beta_c = density x w_c

J is the clear image, d the distance along each pixel's ray (from the depth buffer), B the
water colour (what an infinitely distant pixel shows: backscatter pulls everything towards
it) and w the channel weights, red fastest (``CameraConfig.fog_channel_weights``, (2.0, 1.0,
0.8) for red, green, blue: water absorbs red several times faster than green, and turbidity
scatters all colours about alike; a choice in that spirit, not a measured water type). The
same model, with one beta, is used by uuv_simulator and OceanSim. Pixels that hit nothing are
open water: the arena renders them in the water colour B (``sim/arena.py``), which is what
infinitely deep water shows at any density, so the image changes smoothly from density 0 on
(no jump from a clear sky to the water colour at the first trace of fog).

HoloOcean's density. Its ``set_fog_density(d)`` sets Unreal's ExponentialHeightFog density.
Unreal divides that by 1000 and integrates it along the ray in centimetres, and its shader takes
exp2 of the integral. With no height falloff, that leaves an extinction of order d / 10 per metre
(between about 0.05 d and 0.1 d, depending on how exp2 and the line-integral factor combine). HoloOcean's levels then add their height falloff (denser
below the fog actor), a maximum opacity and the water's post-process material. Its code does not
show those, so we cannot compute the fog a HoloOcean image has. We take the paper's density as beta
per metre for green. Taken literally, Unreal's mapping would make the paper's 0.1 some 10 to 20 times
thinner than ours: our fog is the harder test.
"""

from __future__ import annotations

import numpy as np


def apply_fog(rgb: np.ndarray, distance: np.ndarray, density: float, fog_rgb: tuple[float, float, float],
              channel_weights: tuple[float, float, float] = (1.0, 1.0, 1.0)) -> np.ndarray:
    """Fog a uint8 (H, W, 3) image given per-pixel distances (H, W) in metres (inf = no hit: the water
    colour); ``channel_weights`` scale the density per channel (R, G, B)."""
    if density < 0:
        raise ValueError(f"fog density must be >= 0, got {density}")
    if density == 0:
        return rgb
    d = np.asarray(distance, dtype=np.float64)[..., None]
    t = np.exp(-density * np.asarray(channel_weights, dtype=np.float64) * d)
    fogged = rgb.astype(np.float64) * t + 255.0 * np.asarray(fog_rgb) * (1.0 - t)
    return np.clip(np.rint(fogged), 0, 255).astype(np.uint8)


def apply_camera_fog(rgb: np.ndarray, distance: np.ndarray, density: float, camera) -> np.ndarray:
    """:func:`apply_fog` with a ``CameraConfig``'s water colour and channel weights."""
    return apply_fog(rgb, distance, density, camera.fog_rgb, camera.fog_channel_weights)


def ray_length_factor(height: int, width: int, fovy_deg: float) -> np.ndarray:
    """Per-pixel factor turning depth-buffer z (along the optical axis) into ray length."""
    focal = 0.5 * height / np.tan(np.deg2rad(fovy_deg) / 2.0)
    v, u = np.mgrid[0:height, 0:width]
    x = (u + 0.5 - width / 2.0) / focal
    y = (v + 0.5 - height / 2.0) / focal
    return np.sqrt(1.0 + x**2 + y**2)
