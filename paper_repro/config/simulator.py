"""Simulator configs: camera and fog, imaging sonar, sensor noise (with its presets), the world."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from paper_repro.config.checks import DYNAMICS_PRESETS, check_choice, check_number, check_shape, reject
from paper_repro.config.scale import ConfigError


@dataclasses.dataclass(frozen=True)
class CameraConfig:
    """Forward RGB camera. Fog is per-pixel Beer-Lambert with backscatter (``sim/fog.py``)."""

    width: int = 84
    height: int = 84
    fovy_deg: float = 90.0  # vertical field of view; HoloOcean's 90 deg horizontal on a square image
    fog_density: float = 0.03  # beta per metre (green); paper: 0.03 training, 0.1 test; 0 = clear
    fog_rgb: tuple[float, float, float] = (0.05, 0.28, 0.36)  # water colour B_inf (0..1)
    # Per-channel attenuation relative to green: red fastest, blue slowest (sim/fog.py says why).
    fog_channel_weights: tuple[float, float, float] = (2.0, 1.0, 0.8)

    def __post_init__(self) -> None:
        check_number(self, "width", low=8, high=1024, integer=True)
        check_number(self, "height", low=8, high=1024, integer=True)
        check_number(self, "fovy_deg", low=1.0, high=170.0)
        check_number(self, "fog_density", low=0.0, high=10.0)
        check_shape(self, "fog_rgb", 3)
        check_shape(self, "fog_channel_weights", 3)
        if any(w < 0 for w in self.fog_channel_weights):
            reject(self, "fog_channel_weights", "must be 3 non-negative weights (red, green, blue)")

    @property
    def horizontal_fov_deg(self) -> float:
        """The horizontal field of view that ``fovy_deg`` gives at this aspect ratio."""
        half = math.radians(self.fovy_deg) / 2.0
        return math.degrees(2.0 * math.atan(math.tan(half) * self.width / self.height))


SONAR_MODELS = ("holoocean", "kit")  # sim/sonar.py
# Per-model intensity settings (SonarConfig.for_model). "holoocean": its ImagingSonar as coded, R^2 of
# its default material (0.94) and landscape (0.66), no range attenuation. "kit": the kit's first model,
# OceanSim-style absorption exp(-0.05 r) and reflectivities 1.0 / 0.6.
SONAR_MODEL_DEFAULTS = {
    "holoocean": {"attenuation_per_m": 0.0, "obstacle_reflectivity": 0.94, "seafloor_reflectivity": 0.66},
    "kit": {"attenuation_per_m": 0.05, "obstacle_reflectivity": 1.0, "seafloor_reflectivity": 0.6},
}


@dataclasses.dataclass(frozen=True)
class SonarConfig:
    """Forward-looking imaging sonar: a fan of rays binned into range x azimuth.

    Defaults follow HoloOcean's ImagingSonar (azimuth 120 deg, elevation 20 deg,
    range 0.1-10 m, its intensity and noise model) at the paper's 100 x 100 image size.
    ``tilt_deg`` pitches the fan down so that the seafloor is in view, as a real FLS is
    mounted. ``SonarConfig.for_model("kit")`` is the kit's first model (sim/sonar.py).
    """

    model: str = "holoocean"
    n_range_bins: int = 100
    n_azimuth_bins: int = 100
    azimuth_deg: float = 120.0
    elevation_deg: float = 20.0
    min_range: float = 0.1
    max_range: float = 10.0
    tilt_deg: float = 10.0
    rays_per_azimuth_bin: int = 1
    elevation_rays: int = 8
    attenuation_per_m: float = 0.0  # intensity *= exp(-a * r) (HoloOcean: none; "kit": 0.05)
    seafloor_reflectivity: float = 0.66  # R^2 of the seafloor (HoloOcean's landscape)
    obstacle_reflectivity: float = 0.94  # R^2 of everything else (HoloOcean's default material)
    scale_noise: bool = True  # HoloOcean's ScaleNoise (C++ default): speckle grows as (r / Rmax)^2
    azimuth_streaks: int = 0  # HoloOcean's AzimuthStreaks: -1 remove, 0 off, 1 add

    def __post_init__(self) -> None:
        check_choice(self, "model", SONAR_MODELS)
        check_number(self, "n_range_bins", low=2, high=2048, integer=True)
        check_number(self, "n_azimuth_bins", low=2, high=2048, integer=True)
        check_number(self, "azimuth_deg", low=1.0, high=180.0)
        check_number(self, "elevation_deg", low=0.0, high=90.0)
        check_number(self, "min_range", low=0.0)
        check_number(self, "max_range", low=self.min_range, low_open=True)
        check_number(self, "tilt_deg", low=-45.0, high=45.0)
        check_number(self, "rays_per_azimuth_bin", low=1, high=16, integer=True)
        check_number(self, "elevation_rays", low=1, high=256, integer=True)
        check_number(self, "attenuation_per_m", low=0.0)
        check_number(self, "seafloor_reflectivity", low=0.0, high=1.0)
        check_number(self, "obstacle_reflectivity", low=0.0, high=1.0)
        if not isinstance(self.scale_noise, bool):
            reject(self, "scale_noise", "must be True or False")
        check_choice(self, "azimuth_streaks", (-1, 0, 1))

    @classmethod
    def for_model(cls, model: str, **overrides: Any) -> "SonarConfig":
        """The sonar with a model's intensity settings (``SONAR_MODEL_DEFAULTS``), then ``overrides``."""
        if model not in SONAR_MODEL_DEFAULTS:
            raise ConfigError(f"sonar model {model!r} is unknown; allowed: {', '.join(SONAR_MODELS)}")
        return cls(**{"model": model, **SONAR_MODEL_DEFAULTS[model], **overrides})

    @property
    def range_resolution(self) -> float:
        return (self.max_range - self.min_range) / self.n_range_bins


@dataclasses.dataclass(frozen=True)
class NoiseConfig:
    """Sensor noise standard deviations (Gaussian, except the sonar's HoloOcean-style model).

    Presets: ``NoiseConfig.preset("none")`` (training) and ``NoiseConfig.preset("paper")``
    (the paper's sensor-noise table); every value can be overridden by keyword.
    """

    position: float = 0.0  # m, pose sensor
    rotation: float = 0.0  # rad, pose sensor
    linear_acceleration: float = 0.0  # m/s^2, IMU
    angular_velocity: float = 0.0  # rad/s, IMU gyro
    velocity: float = 0.0  # m/s, DVL
    sonar_add: float = 0.0  # Rayleigh scale of additive speckle
    sonar_mult: float = 0.0  # std of the multiplicative factor (HoloOcean: 0.5 + N(0, s); the kit model: 1 + N(0, s))
    sonar_range: float = 0.0  # m, mean of the exponential range shift (always farther)

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            check_number(self, field.name, low=0.0)

    @classmethod
    def preset(cls, name: str, **overrides: float) -> "NoiseConfig":
        if name not in NOISE_PRESETS:
            raise ConfigError(f"noise preset {name!r} is unknown; allowed: {', '.join(NOISE_PRESETS)}")
        return dataclasses.replace(NOISE_PRESETS[name], **overrides)

    @property
    def has_sonar_noise(self) -> bool:
        return self.sonar_add > 0 or self.sonar_mult > 0 or self.sonar_range > 0


NOISE_PRESETS: dict[str, NoiseConfig] = {
    "none": NoiseConfig(),
    # The paper's Table "AUV Sensor Configuration and Noise Parameters".
    "paper": NoiseConfig(
        position=0.1,
        rotation=1e-4,
        linear_acceleration=0.012,
        angular_velocity=1e-4,
        velocity=0.05,
        sonar_add=0.05,
        sonar_mult=0.1,
        sonar_range=0.025,
    ),
}
# The paper's fog test: noise on all sensors but the sonar.
NOISE_PRESETS["paper_no_sonar"] = dataclasses.replace(
    NOISE_PRESETS["paper"], sonar_add=0.0, sonar_mult=0.0, sonar_range=0.0
)


MAX_CURRENT = 3.0  # m/s: strong tidal streams reach 2-3 m/s


@dataclasses.dataclass(frozen=True)
class SimConfig:
    """The composer world: timing, sensors and noise."""

    physics_timestep: float = 0.02  # s; 5 substeps per 10 Hz control step
    control_timestep: float = 0.1  # s; the LL rate (10 Hz)
    camera: CameraConfig = CameraConfig()
    sonar: SonarConfig = SonarConfig()
    noise: NoiseConfig = NoiseConfig()
    dynamics: str = "fossen"  # "fossen" (ours, a real vehicle's damping) or "holoocean" (its code's); sim/vehicle.py
    current: tuple[float, float, float] = (0.0, 0.0, 0.0)  # steady water current, world frame (m/s)

    def __post_init__(self) -> None:
        check_choice(self, "dynamics", DYNAMICS_PRESETS)
        check_shape(self, "current", 3)
        if any(not math.isfinite(c) or abs(c) > MAX_CURRENT for c in self.current):
            reject(self, "current", f"must be 3 finite speeds (u, v, w) in m/s, each within +-{MAX_CURRENT}")
        check_number(self, "physics_timestep", low=1e-4, high=0.05)
        check_number(self, "control_timestep", low=self.physics_timestep)
        ratio = self.control_timestep / self.physics_timestep
        if abs(ratio - round(ratio)) > 1e-6:
            reject(self, "control_timestep", f"must be a whole multiple of physics_timestep={self.physics_timestep}")
