"""Forward-looking imaging sonar from a fan of MuJoCo rays.

One ``mj_multiRay`` call casts a fan of rays (azimuth x elevation) from the sonar's site
and returns, per ray, the distance and surface normal of the nearest hit: occlusion comes
for free (nothing behind the first surface is seen) and nothing beyond ``max_range``
returns. Each return lands in a (range bin, azimuth bin); a bin's intensity is the mean
over its returns of reflectivity x cos(incidence) x exp(-a r), HoloOcean's per-bin mean of
the incidence cosine with the surface's reflectivity and OceanSim's absorption added.

Image layout: ``image[range_bin, azimuth_bin]``, float32 in [0, 1]; range bin 0 is the
nearest (``min_range``); azimuth bin 0 is the leftmost (+azimuth/2, port side), so the
image reads like the camera's view. Seafloor returns are included.
"""

from __future__ import annotations

import mujoco
import numpy as np

from paper_repro.config import SonarConfig

_MAX_HALF_SPAN = 1.5  # m: caps the footprint of rays that graze a surface


class ImagingSonar:
    """Casts the ray fan and bins it. Stateless between frames apart from scratch buffers."""

    def __init__(self, config: SonarConfig):
        self.config = config
        n_az = config.n_azimuth_bins * config.rays_per_azimuth_bin
        half_az = np.deg2rad(config.azimuth_deg) / 2.0
        # Ray azimuths at sub-bin centres, from +half (left) to -half (right).
        edges = np.linspace(half_az, -half_az, n_az + 1)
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
                           world_dirs: np.ndarray, reflectivity: np.ndarray) -> np.ndarray:
        """Bin per-ray returns into the (range, azimuth) intensity image.

        Each ray stands for a beam one elevation step wide; where it meets a surface at
        incidence theta, its footprint spans about r * d_elevation * tan(theta) in range.
        Spreading the return over that span is what makes the seafloor a continuous band
        instead of one arc per elevation ray; a surface facing the sonar stays in one bin.
        """
        cfg = self.config
        hit = (distance >= cfg.min_range) & (distance < cfg.max_range)
        n_r, n_a = cfg.n_range_bins, cfg.n_azimuth_bins
        if not np.any(hit):
            return np.zeros((n_r, n_a), dtype=np.float32)
        d = distance[hit]
        cos_incidence = np.clip(-np.einsum("ij,ij->i", normal, world_dirs)[hit], 1e-3, 1.0)
        intensity = reflectivity[geom[hit]] * cos_incidence * np.exp(-cfg.attenuation_per_m * d)
        tan_incidence = np.sqrt(1.0 - cos_incidence**2) / cos_incidence
        half_span = np.minimum(0.5 * d * self._elevation_step * tan_incidence, _MAX_HALF_SPAN)
        first = np.clip(((d - half_span - cfg.min_range) / cfg.range_resolution).astype(np.int64), 0, n_r - 1)
        last = np.clip(((d + half_span - cfg.min_range) / cfg.range_resolution).astype(np.int64), 0, n_r - 1)
        az = self.azimuth_bin[hit]
        # Difference arrays over range (one spare row), then a cumulative sum per column.
        size = (n_r + 1) * n_a
        starts, stops = first * n_a + az, (last + 1) * n_a + az
        edges = np.concatenate([starts, stops])
        total = np.bincount(edges, np.concatenate([intensity, -intensity]), size)
        count = np.bincount(edges, np.repeat([1.0, -1.0], len(d)), size)
        total = np.cumsum(total.reshape(n_r + 1, n_a), axis=0)[:n_r]
        count = np.cumsum(count.reshape(n_r + 1, n_a), axis=0)[:n_r]
        image = np.divide(total, count, out=np.zeros((n_r, n_a)), where=count > 0.5)
        return image.astype(np.float32)

    def render(self, model: mujoco.MjModel, data: mujoco.MjData, origin: np.ndarray,
               rotation: np.ndarray, exclude_body: int, reflectivity: np.ndarray) -> np.ndarray:
        """One noise-free sonar frame."""
        returns = self.cast(model, data, origin, rotation, exclude_body)
        return self.image_from_returns(*returns, reflectivity)

    def bin_center_range(self, range_bin: int) -> float:
        """Range (m) at the centre of a range bin."""
        return self.config.min_range + (range_bin + 0.5) * self.config.range_resolution

    def azimuth_bin_of(self, azimuth_rad: float) -> int:
        """Azimuth bin holding an azimuth angle (rad, positive to the left)."""
        half = np.deg2rad(self.config.azimuth_deg) / 2.0
        fraction = (half - azimuth_rad) / (2.0 * half)
        return int(np.clip(np.floor(fraction * self.config.n_azimuth_bins), 0, self.config.n_azimuth_bins - 1))
