"""Sensor noise as dm_control observable corruptors.

A corruptor is ``f(value, random_state) -> value``; dm_control applies it whenever the
observable is read, drawing from the environment's random state (so a seeded reset gives
the same noise). Proprioceptive sensors get Gaussian white noise; the sonar gets
HoloOcean's model: a range shift (always farther, exponential), a multiplicative factor
(1 + N(0, sigma)) on bins with a return, and additive Rayleigh speckle on every bin.
"""

from __future__ import annotations

from typing import Callable, Optional

import numpy as np

Corruptor = Callable[..., np.ndarray]


class GaussianNoise:
    """Additive zero-mean Gaussian noise with per-component standard deviations."""

    def __init__(self, sigma: float | np.ndarray):
        self.sigma = np.asarray(sigma, dtype=np.float64)

    def __call__(self, value: np.ndarray, random_state: np.random.RandomState) -> np.ndarray:
        value = np.asarray(value, dtype=np.float64)
        return value + random_state.normal(0.0, 1.0, size=value.shape) * self.sigma


def gaussian_corruptor(sigma: float | np.ndarray) -> Optional[GaussianNoise]:
    """A Gaussian corruptor, or None when every sigma is zero (no noise, no RNG draws)."""
    return GaussianNoise(sigma) if np.any(np.asarray(sigma) > 0) else None


class SonarNoise:
    """HoloOcean-style imaging-sonar noise on a (range bins, azimuth bins) image in [0, 1]."""

    def __init__(self, add_sigma: float, mult_sigma: float, range_sigma: float, range_resolution: float):
        self.add_sigma = float(add_sigma)
        self.mult_sigma = float(mult_sigma)
        self.range_sigma = float(range_sigma)
        self.range_resolution = float(range_resolution)

    def __call__(self, image: np.ndarray, random_state: np.random.RandomState) -> np.ndarray:
        out = np.array(image, dtype=np.float32, copy=True)
        rows, cols = np.nonzero(out)
        if self.range_sigma > 0 and rows.size:
            values = out[rows, cols]
            shift = np.floor(random_state.exponential(self.range_sigma, rows.size) / self.range_resolution + 0.5)
            new_rows = rows + shift.astype(np.int64)
            keep = new_rows < out.shape[0]  # shifted past max range: lost
            out[rows, cols] = 0.0
            np.maximum.at(out, (new_rows[keep], cols[keep]), values[keep])
            rows, cols = np.nonzero(out)
        if self.mult_sigma > 0 and rows.size:
            factor = 1.0 + random_state.normal(0.0, self.mult_sigma, rows.size)
            out[rows, cols] *= np.maximum(factor, 0.0).astype(np.float32)
        if self.add_sigma > 0:
            out += random_state.rayleigh(self.add_sigma, out.shape).astype(np.float32)
        return np.clip(out, 0.0, 1.0)


def sonar_corruptor(noise, range_resolution: float) -> Optional[SonarNoise]:
    """The sonar corruptor for a NoiseConfig, or None when it has no sonar noise."""
    if not noise.has_sonar_noise:
        return None
    return SonarNoise(noise.sonar_add, noise.sonar_mult, noise.sonar_range, range_resolution)
