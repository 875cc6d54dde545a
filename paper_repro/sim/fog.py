"""Underwater fog: per-pixel Beer-Lambert attenuation with backscatter.

    I = J exp(-beta d) + B (1 - exp(-beta d))

J is the clear image, d the distance along each pixel's ray (from the depth buffer),
beta the fog density per metre and B the water colour (what an infinitely distant pixel
shows). The same model is used by uuv_simulator and OceanSim; HoloOcean's fog formula
is hidden in an Unreal material, only its density (0.03 in training, 0.1 in tests) is
known, which we take as beta.
"""

from __future__ import annotations

import numpy as np


def transmission(distance: np.ndarray, density: float) -> np.ndarray:
    """Fraction of the object's light that survives ``distance`` metres of water."""
    return np.exp(-density * np.asarray(distance, dtype=np.float64))


def apply_fog(rgb: np.ndarray, distance: np.ndarray, density: float,
              fog_rgb: tuple[float, float, float]) -> np.ndarray:
    """Fog a uint8 (H, W, 3) image given per-pixel distances (H, W) in metres (inf = no hit)."""
    if density < 0:
        raise ValueError(f"fog density must be >= 0, got {density}")
    if density == 0:
        return rgb
    t = transmission(distance, density)[..., None]
    fogged = rgb.astype(np.float64) * t + 255.0 * np.asarray(fog_rgb) * (1.0 - t)
    return np.clip(np.rint(fogged), 0, 255).astype(np.uint8)


def ray_length_factor(height: int, width: int, fovy_deg: float) -> np.ndarray:
    """Per-pixel factor turning depth-buffer z (along the optical axis) into ray length."""
    focal = 0.5 * height / np.tan(np.deg2rad(fovy_deg) / 2.0)
    v, u = np.mgrid[0:height, 0:width]
    x = (u + 0.5 - width / 2.0) / focal
    y = (v + 0.5 - height / 2.0) / focal
    return np.sqrt(1.0 + x**2 + y**2)
