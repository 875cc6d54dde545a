"""Sensor noise as dm_control observable corruptors.

A corruptor is ``f(value, random_state) -> value``; dm_control applies it whenever the
observable is read, drawing from the environment's random state (so a seeded reset gives
the same noise). Proprioceptive sensors get Gaussian white noise.

The sonar's noise follows its intensity model (``sim/sonar.py``): ``HoloOceanSonarNoise`` is
HoloOcean's ImagingSonar noise in its order, acting on the returns before binning (range
shift) and on the binned means (multiplicative, then additive); ``SonarNoise`` is the kit's
first model, acting on a finished image in [0, 1]. ``sonar_noise`` picks the one that fits.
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


class HoloOceanSonarNoise:
    """HoloOcean's ImagingSonar noise (its engine's ``ImagingSonar.cpp``), drawn from ``random_state``.

    ``shift_returns``, per return: X ~ Exp(range_sigma) (mean range_sigma), range + X, value x
    exp(-X / range_sigma) (its ``exponentialScaledPDF``). ``perturb_bins``, per bin: a bin with
    returns holds mean x (0.5 + N(0, mult_sigma)), every bin then gets + Rayleigh(add_sigma) x
    scale. A sigma of 0 draws nothing (as HoloOcean's unset noise), and 0.5 stays. One deviation:
    the factor 0.5 + N(0, s) is floored at 0 (HoloOcean lets it go negative at 5 sigma), so that
    intensities are never negative.
    """

    def __init__(self, add_sigma: float, mult_sigma: float, range_sigma: float):
        self.add_sigma = float(add_sigma)
        self.mult_sigma = float(mult_sigma)
        self.range_sigma = float(range_sigma)

    def shift_returns(self, distance: np.ndarray, value: np.ndarray,
                      random_state: np.random.RandomState) -> tuple[np.ndarray, np.ndarray]:
        if self.range_sigma <= 0 or distance.size == 0:
            return distance, value
        shift = random_state.exponential(self.range_sigma, distance.size)
        return distance + shift, value * np.exp(-shift / self.range_sigma)

    def perturb_bins(self, mean: np.ndarray, has_return: np.ndarray, scale: np.ndarray,
                     random_state: np.random.RandomState) -> np.ndarray:
        out = np.zeros(mean.shape, dtype=np.float64)
        n = int(np.count_nonzero(has_return))
        factor = 0.5
        if self.mult_sigma > 0 and n:
            factor = np.maximum(0.5 + random_state.normal(0.0, self.mult_sigma, n), 0.0)
        out[has_return] = mean[has_return] * factor
        if self.add_sigma > 0:
            # Rayleigh(sigma) by its inverse CDF, sigma sqrt(-2 ln(1 - U)): the distribution of HoloOcean's
            # |N(0, sigma) + i N(0, sigma)|, and the very draws RandomState.rayleigh makes from the same
            # uniforms (its formula), vectorised: about 3x faster, the same numbers.
            uniform = random_state.random_sample(mean.shape)
            out += self.add_sigma * np.sqrt(-2.0 * np.log1p(-uniform)) * scale
        return out


class SonarNoise:
    """The kit's first sonar noise, on a finished (range bins, azimuth bins) image in [0, 1]: a range
    shift (always farther, exponential; lost past max range), a factor (1 + N(0, sigma)) on bins with a
    return, additive Rayleigh speckle on every bin, clipped to [0, 1]."""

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


def sonar_noise(noise, sonar) -> Optional[HoloOceanSonarNoise | SonarNoise]:
    """The sonar noise for a NoiseConfig and the SonarConfig's model, or None when it has no sonar noise."""
    if not noise.has_sonar_noise:
        return None
    if sonar.model == "holoocean":
        return HoloOceanSonarNoise(noise.sonar_add, noise.sonar_mult, noise.sonar_range)
    return SonarNoise(noise.sonar_add, noise.sonar_mult, noise.sonar_range, sonar.range_resolution)
