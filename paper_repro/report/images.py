"""Turning sensor arrays into pictures (OpenCV, BGR uint8): sonar colour maps, fans, tiles."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import cv2
import numpy as np

from paper_repro import atomic
from paper_repro.config import SonarConfig


def rgb_to_bgr(image: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_RGB2BGR)


def sonar_to_bgr(frame: np.ndarray, size: int = 300) -> np.ndarray:
    """A (range, azimuth) sonar frame as a colour image, far range at the top."""
    image = np.clip(np.asarray(frame, dtype=np.float32), 0.0, 1.0)[::-1]
    coloured = cv2.applyColorMap((image * 255).astype(np.uint8), cv2.COLORMAP_INFERNO)
    return cv2.resize(coloured, (size, size), interpolation=cv2.INTER_NEAREST)


def sonar_fan(frame: np.ndarray, config: SonarConfig = SonarConfig(), size: int = 400,
              vmax: float | None = None) -> np.ndarray:
    """The sonar frame in its true geometry: a fan with the sensor at the bottom centre, port on the
    left whatever the model's column order; ``vmax`` (default: the model's brightest clean value,
    0.5 for HoloOcean's, 1 for the kit's) maps to the top of the colour map."""
    n_r, n_a = frame.shape
    half = np.deg2rad(config.azimuth_deg) / 2.0
    v, u = np.mgrid[0:size, 0:size]
    x = (size - 1 - v) / (size - 1) * config.max_range  # forward
    y = (size / 2.0 - u) / (size / 2.0) * config.max_range * np.sin(half)  # left
    rng, az = np.hypot(x, y), np.arctan2(y, x)
    r_bin = ((rng - config.min_range) / config.range_resolution).astype(int)
    fraction = (az + half) / (2 * half) if config.model == "holoocean" else (half - az) / (2 * half)
    a_bin = (fraction * n_a).astype(int)
    inside = (r_bin >= 0) & (r_bin < n_r) & (a_bin >= 0) & (a_bin < n_a)
    values = np.zeros((size, size), np.float32)
    values[inside] = np.asarray(frame)[r_bin[inside], a_bin[inside]]
    vmax = vmax if vmax is not None else (0.5 if config.model == "holoocean" else 1.0)
    coloured = cv2.applyColorMap((np.clip(values / vmax, 0, 1) * 255).astype(np.uint8), cv2.COLORMAP_INFERNO)
    coloured[~inside] = (40, 40, 40)
    return coloured


def label(image: np.ndarray, text: str) -> np.ndarray:
    """A copy of ``image`` with a caption bar on top."""
    bar = np.full((28, image.shape[1], 3), 255, np.uint8)
    cv2.putText(bar, text, (6, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
    return np.vstack([bar, image])


def tile(images: Sequence[np.ndarray], pad: int = 6) -> np.ndarray:
    """Images side by side (same height after resizing), white gaps between them."""
    height = max(im.shape[0] for im in images)
    resized = [cv2.resize(im, (int(im.shape[1] * height / im.shape[0]), height)) for im in images]
    gap = np.full((height, pad, 3), 255, np.uint8)
    parts = []
    for im in resized:
        parts += [im, gap]
    return np.hstack(parts[:-1])


def stack(images: Sequence[np.ndarray], pad: int = 6) -> np.ndarray:
    """Images one above the other (same width after resizing), white gaps between them."""
    width = max(im.shape[1] for im in images)
    resized = [cv2.resize(im, (width, int(im.shape[0] * width / im.shape[1]))) for im in images]
    gap = np.full((pad, width, 3), 255, np.uint8)
    parts = []
    for im in resized:
        parts += [im, gap]
    return np.vstack(parts[:-1])


def enlarge(image: np.ndarray, factor: int = 4) -> np.ndarray:
    """Nearest-neighbour upscaling, so 84x84 pixels stay visible."""
    return cv2.resize(image, (image.shape[1] * factor, image.shape[0] * factor), interpolation=cv2.INTER_NEAREST)


def save_png(image_bgr: np.ndarray, path: Path) -> Path:
    """Write a BGR image as PNG, atomically (``atomic.write_png``)."""
    return atomic.write_png(path, image_bgr)
