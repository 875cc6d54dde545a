"""Forward-looking imaging sonar from a fan of MuJoCo rays.

One ``mj_multiRay`` call casts a fan of rays (azimuth x elevation) from the sonar's site
and returns, per ray, the distance and surface normal of the nearest hit: occlusion comes
for free (nothing behind the first surface is seen, HoloOcean's shadowing) and nothing
beyond ``max_range`` returns. Each ray stands for one of HoloOcean's surface leaves: its
return lands in a (range bin, azimuth bin), spread over the range its beam footprint covers.

Two intensity models (``SonarConfig.model``):

* ``"holoocean"`` (default), HoloOcean's ImagingSonar as its engine computes it: per return
  R^2 x cos(incidence) (R^2 0.94 for obstacles, 0.66 for the seafloor), no range attenuation;
  with noise, each return is first pushed farther by X ~ Exp(RangeSigma) and dimmed by
  exp(-X / RangeSigma), returns pushed past the end land in the last bin; each bin's mean is
  multiplied by (0.5 + N(0, MultSigma)), so a clean bin holds 0.5 x mean(R^2 cos); then every
  bin gets Rayleigh(AddSigma) speckle, scaled by (r / Rmax)^2 (1 + 0.5 exp(-az^2 / (Az / 64)))
  when ``scale_noise`` (az, Az in degrees); optional azimuth streaks. The noise formulas live
  in ``sim/noise.HoloOceanSonarNoise``. Columns in HoloOcean's order: column 0 is -Az/2,
  the starboard (right) edge.
* ``"kit"``, the kit's first model: per bin the mean of reflectivity x cos(incidence) x
  exp(-a r) (OceanSim's absorption), noise on the finished image (``sim/noise.SonarNoise``),
  values in [0, 1]; column 0 is the port (left) edge, so the image reads like the camera's.

Image layout: ``image[range_bin, azimuth_bin]``, float32; range bin 0 is the nearest
(``min_range``). Seafloor returns are included.
"""

from __future__ import annotations

import mujoco
import numpy as np

from paper_repro.config import SonarConfig

_MAX_HALF_SPAN = 1.5  # m: caps the footprint of rays that graze a surface
_PERFECT_COS = np.cos(np.deg2rad(8.0))  # HoloOcean's "perfect normal" for azimuth streaks


class ImagingSonar:
    """Casts the ray fan and bins it. Stateless between frames apart from scratch buffers."""

    def __init__(self, config: SonarConfig):
        self.config = config
        self.starboard_first = config.model == "holoocean"
        n_az = config.n_azimuth_bins * config.rays_per_azimuth_bin
        half_az = np.deg2rad(config.azimuth_deg) / 2.0
        # Ray azimuths (positive to port) at sub-bin centres, in column order.
        edges = np.linspace(-half_az, half_az, n_az + 1) if self.starboard_first else \
            np.linspace(half_az, -half_az, n_az + 1)
        azimuths = 0.5 * (edges[:-1] + edges[1:])
        half_el = np.deg2rad(config.elevation_deg) / 2.0
        el_edges = np.linspace(-half_el, half_el, config.elevation_rays + 1)
        elevations = 0.5 * (el_edges[:-1] + el_edges[1:]) - np.deg2rad(config.tilt_deg)
        az, el = np.meshgrid(azimuths, elevations, indexing="ij")
        self.directions = np.stack(
            [np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=-1
        ).reshape(-1, 3)  # sonar frame: x forward, y left, z up
        self._elevation_step = np.deg2rad(config.elevation_deg) / config.elevation_rays
        self.azimuth_bin = np.repeat(np.arange(n_az) // config.rays_per_azimuth_bin, config.elevation_rays)
        self.n_rays = len(self.directions)
        self._dist = np.empty(self.n_rays)
        self._geom = np.empty(self.n_rays, dtype=np.int32)
        self._normal = np.empty((self.n_rays, 3))
        self.noise_scale = speckle_scale(config)

    def cast(self, model: mujoco.MjModel, data: mujoco.MjData, origin: np.ndarray,
             rotation: np.ndarray, exclude_body: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Cast the fan from ``origin`` with sonar-to-world ``rotation``.

        Returns (distance, geom id, unit normal, world direction) per ray; distance is -1
        where nothing was hit within ``max_range``.
        """
        world_dirs = self.directions @ rotation.T
        mujoco.mj_multiRay(
            model, data, np.asarray(origin, dtype=np.float64), world_dirs.reshape(-1), None, True,
            int(exclude_body), self._geom, self._dist, self._normal.reshape(-1), self.n_rays,
            self.config.max_range,
        )
        return self._dist, self._geom, self._normal, world_dirs

    def image_from_returns(self, distance: np.ndarray, geom: np.ndarray, normal: np.ndarray,
                           world_dirs: np.ndarray, reflectivity: np.ndarray, noise=None,
                           random_state: np.random.RandomState | None = None) -> np.ndarray:
        """Bin per-ray returns into the (range, azimuth) intensity image, with ``noise`` if given
        (a ``sim/noise`` sonar model matching ``config.model``, drawing from ``random_state``)."""
        cfg = self.config
        hit = (distance >= cfg.min_range) & (distance < cfg.max_range)
        d = distance[hit]
        cos_incidence = np.clip(-np.einsum("ij,ij->i", normal, world_dirs)[hit], 1e-3, 1.0)
        value = reflectivity[geom[hit]] * cos_incidence * np.exp(-cfg.attenuation_per_m * d)
        az = self.azimuth_bin[hit]
        # Each ray stands for a beam one elevation step wide; where it meets a surface at incidence
        # theta, its footprint spans about r * d_elevation * tan(theta) in range. Spreading the return
        # over that span makes the seafloor a continuous band instead of one arc per elevation ray;
        # a surface facing the sonar stays in one bin.
        tan_incidence = np.sqrt(1.0 - cos_incidence**2) / cos_incidence
        half_span = np.minimum(0.5 * d * self._elevation_step * tan_incidence, _MAX_HALF_SPAN)
        if cfg.model == "kit":
            image = self._bin_mean(d, value, half_span, az)[0]
            return image if noise is None else noise(image, random_state)
        if noise is not None:
            d, value = noise.shift_returns(d, value, random_state)
        mean, count = self._bin_mean(d, value, half_span, az)
        image = 0.5 * mean if noise is None else noise.perturb_bins(mean, count > 0, self.noise_scale, random_state)
        if cfg.azimuth_streaks:
            image = self._streaks(image, d, az, cos_incidence)
        return image.astype(np.float32)

    def _bin_mean(self, d: np.ndarray, value: np.ndarray, half_span: np.ndarray,
                  az: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per-bin mean of the returns covering it and how many do (footprints clamped to the image:
        HoloOcean puts returns pushed past the last bin into it)."""
        cfg = self.config
        n_r, n_a = cfg.n_range_bins, cfg.n_azimuth_bins
        if d.size == 0:
            return np.zeros((n_r, n_a), dtype=np.float32), np.zeros((n_r, n_a))
        first = np.clip(((d - half_span - cfg.min_range) / cfg.range_resolution).astype(np.int64), 0, n_r - 1)
        last = np.clip(((d + half_span - cfg.min_range) / cfg.range_resolution).astype(np.int64), 0, n_r - 1)
        # Difference arrays over range (one spare row), then a cumulative sum per column.
        size = (n_r + 1) * n_a
        edges = np.concatenate([first * n_a + az, (last + 1) * n_a + az])
        total = np.bincount(edges, np.concatenate([value, -value]), size)
        count = np.bincount(edges, np.repeat([1.0, -1.0], len(d)), size)
        total = np.cumsum(total.reshape(n_r + 1, n_a), axis=0)[:n_r]
        count = np.rint(np.cumsum(count.reshape(n_r + 1, n_a), axis=0)[:n_r])
        mean = np.divide(total, count, out=np.zeros((n_r, n_a)), where=count > 0.5)
        return mean.astype(np.float32), count

    def _streaks(self, image: np.ndarray, d: np.ndarray, az: np.ndarray, cos_incidence: np.ndarray) -> np.ndarray:
        """HoloOcean's azimuth streaks: a range row where >= 8 % of the returns hit a surface within 8 deg
        of head-on is squared (streaks -1: removed) or brightened as 1 - (1 - x)^2 (streaks 1: added)."""
        cfg = self.config
        rows = np.clip(((d - cfg.min_range) / cfg.range_resolution).astype(np.int64), 0, cfg.n_range_bins - 1)
        total = np.bincount(rows, minlength=cfg.n_range_bins)
        perfect = np.bincount(rows, weights=(cos_incidence > _PERFECT_COS).astype(float), minlength=cfg.n_range_bins)
        banded = perfect >= 0.08 * np.maximum(total, 1)
        banded &= total > 0
        out = image.copy()
        band = out[banded]
        out[banded] = band * band if cfg.azimuth_streaks == -1 else 1.0 - (1.0 - band) ** 2
        return out

    def render(self, model: mujoco.MjModel, data: mujoco.MjData, origin: np.ndarray,
               rotation: np.ndarray, exclude_body: int, reflectivity: np.ndarray, noise=None,
               random_state: np.random.RandomState | None = None) -> np.ndarray:
        """One sonar frame (noise-free unless ``noise`` is given)."""
        returns = self.cast(model, data, origin, rotation, exclude_body)
        return self.image_from_returns(*returns, reflectivity, noise=noise, random_state=random_state)

    def bin_center_range(self, range_bin: int) -> float:
        """Range (m) at the centre of a range bin."""
        return self.config.min_range + (range_bin + 0.5) * self.config.range_resolution

    def azimuth_bin_of(self, azimuth_rad: float) -> int:
        """Azimuth bin holding an azimuth angle (rad, positive to port, the left)."""
        half = np.deg2rad(self.config.azimuth_deg) / 2.0
        fraction = (azimuth_rad + half) / (2.0 * half) if self.starboard_first else (half - azimuth_rad) / (2.0 * half)
        return int(np.clip(np.floor(fraction * self.config.n_azimuth_bins), 0, self.config.n_azimuth_bins - 1))


def speckle_scale(config: SonarConfig) -> np.ndarray:
    """HoloOcean's scale on the additive speckle per (range, azimuth) bin, as its loop computes it
    (its model only): (i * RangeRes / RangeMax)^2 x (1 + 0.5 exp(-az^2 / (Az / 64))), az = j * AzRes
    - Az / 2 in degrees (its column order); ones when ``scale_noise`` is off."""
    shape = (config.n_range_bins, config.n_azimuth_bins)
    if not config.scale_noise:
        return np.ones(shape)
    rows = np.arange(config.n_range_bins) * config.range_resolution / config.max_range
    az = np.arange(config.n_azimuth_bins) * (config.azimuth_deg / config.n_azimuth_bins) - config.azimuth_deg / 2.0
    lobe = 1.0 + 0.5 * np.exp(-az**2 / (config.azimuth_deg / 64.0))
    return np.outer(rows**2, lobe)
