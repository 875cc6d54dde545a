"""Simple static figures drawn with OpenCV (the kit uses no matplotlib).

Images are ``uint8`` BGR arrays (OpenCV's order); :func:`save_png` writes them. The pieces:

* :class:`Axes`: a rectangle of an image with data limits, ticks, grid, labels and a legend;
  it maps data to pixels and draws lines, markers, arrows, circles and text in data units.
  ``equal=True`` keeps one metre the same length on both axes (top-down maps); ``ylog=True``
  gives a log y axis (errors spanning decades).
* :func:`line_plot`: one panel of labelled series, the common case (learning curves).
* :func:`stack`: panels side by side or one above the other, into one figure.

Example::

    image = line_plot([Series(steps, success, "success rate")], title="Learning curve",
                      xlabel="env steps", ylabel="success rate", ylim=(0, 1))
    save_png(image, paths.figures_dir() / "curve.png")
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Sequence

import cv2
import numpy as np

from paper_repro import atomic

FONT = cv2.FONT_HERSHEY_SIMPLEX
WHITE = (255, 255, 255)
BLACK = (0, 0, 0)
GREY = (150, 150, 150)
LIGHT_GREY = (228, 228, 228)
# A colour-blind-friendly cycle (Okabe-Ito), in BGR.
PALETTE = ((178, 114, 0), (0, 94, 213), (115, 158, 0), (167, 121, 204), (233, 180, 86), (66, 228, 240),
           (0, 159, 230), (0, 0, 0))
GREEN = (115, 158, 0)
RED = (0, 94, 213)
BLUE = (178, 114, 0)


def color(index: int) -> tuple[int, int, int]:
    """The ``index``-th colour of the palette (cycling)."""
    return PALETTE[index % len(PALETTE)]


def canvas(width: int, height: int, background: tuple[int, int, int] = WHITE) -> np.ndarray:
    """A blank BGR image."""
    if width < 16 or height < 16:
        raise ValueError(f"canvas {width}x{height} is too small: both sides must be >= 16 pixels")
    image = np.empty((height, width, 3), np.uint8)
    image[:] = background
    return image


def nice_ticks(low: float, high: float, target: int = 6) -> list[float]:
    """Round tick values (1, 2 or 5 times a power of ten) covering [low, high]."""
    if not (math.isfinite(low) and math.isfinite(high)) or high <= low:
        return [low]
    raw = (high - low) / max(target - 1, 1)
    power = 10 ** math.floor(math.log10(raw))

    def ticks_for(step: float) -> list[float]:
        first = math.ceil(low / step - 1e-9) * step
        count = int(math.floor((high - first) / step + 1e-9)) + 1
        return [round(first + i * step, 12) for i in range(count)]

    candidates = [ticks_for(m * power) for m in (1, 2, 2.5, 5, 10)]
    return min(candidates, key=lambda ticks: abs(len(ticks) - target))


def _tick_label(value: float, thousands: bool = False) -> str:
    """A tick's text; ``thousands`` writes 25000 as 25k (used when the axis reaches 10,000)."""
    if value == 0:
        return "0"
    if thousands and abs(value) >= 1000:
        return f"{value / 1000:g}k"
    return f"{value:g}"


def text_size(text: str, scale: float = 0.45, thickness: int = 1) -> tuple[int, int]:
    (width, height), _ = cv2.getTextSize(text, FONT, scale, thickness)
    return width, height


def put_text(image: np.ndarray, text: str, origin: tuple[int, int], *, scale: float = 0.45,
             color_: tuple[int, int, int] = BLACK, thickness: int = 1, anchor: str = "left") -> None:
    """Text with its baseline at ``origin``; ``anchor`` left | center | right."""
    width, _ = text_size(text, scale, thickness)
    x = origin[0] - {"left": 0, "center": width // 2, "right": width}[anchor]
    cv2.putText(image, text, (int(x), int(origin[1])), FONT, scale, color_, thickness, cv2.LINE_AA)


def put_vertical_text(image: np.ndarray, text: str, center: tuple[int, int], *, scale: float = 0.45,
                      color_: tuple[int, int, int] = BLACK) -> None:
    """Text rotated 90 degrees counter-clockwise (a y-axis label), centred at ``center``."""
    width, height = text_size(text, scale)
    patch = np.full((height + 8, width + 4, 3), 255, np.uint8)
    cv2.putText(patch, text, (2, height + 2), FONT, scale, color_, 1, cv2.LINE_AA)
    patch = cv2.rotate(patch, cv2.ROTATE_90_COUNTERCLOCKWISE)
    h, w = patch.shape[:2]
    y0, x0 = int(center[1] - h / 2), int(center[0] - w / 2)
    y0, x0 = max(y0, 0), max(x0, 0)
    region = image[y0:y0 + h, x0:x0 + w]
    patch = patch[:region.shape[0], :region.shape[1]]
    np.minimum(region, patch, out=region)  # dark text over the background


class Axes:
    """A plotting area inside ``image``: data limits mapped to the pixel box, with ticks and labels."""

    def __init__(self, image: np.ndarray, box: tuple[int, int, int, int], xlim: tuple[float, float],
                 ylim: tuple[float, float], *, title: str = "", xlabel: str = "", ylabel: str = "",
                 equal: bool = False, ylog: bool = False, grid: bool = True):
        self.image = image
        x0, y0, x1, y1 = box
        self.ylog = ylog
        if ylog and (ylim[0] <= 0 or ylim[1] <= 0):
            raise ValueError(f"ylim {ylim} must be positive for a log axis")
        if xlim[1] <= xlim[0] or ylim[1] <= ylim[0]:
            raise ValueError(f"axis limits must increase: xlim={xlim}, ylim={ylim}")
        self.xlim, self.ylim = (float(xlim[0]), float(xlim[1])), (float(ylim[0]), float(ylim[1]))
        # Margins for tick labels and axis labels.
        left, bottom, top = 58 if ylabel else 44, 40 if xlabel else 24, 26 if title else 10
        self.px = (x0 + left, y0 + top, x1 - 12, y1 - bottom)
        if equal:
            self._make_equal()
        self._frame(title, xlabel, ylabel, grid)

    def _make_equal(self) -> None:
        """Shrink the pixel box so that both axes have the same metres per pixel."""
        x0, y0, x1, y1 = self.px
        sx = (x1 - x0) / (self.xlim[1] - self.xlim[0])
        sy = (y1 - y0) / (self._ty(self.ylim[1]) - self._ty(self.ylim[0]))
        s = min(sx, sy)
        w, h = s * (self.xlim[1] - self.xlim[0]), s * (self.ylim[1] - self.ylim[0])
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        self.px = (int(cx - w / 2), int(cy - h / 2), int(cx + w / 2), int(cy + h / 2))

    def _ty(self, y):
        return np.log10(y) if self.ylog else y

    def to_px(self, x, y) -> np.ndarray:
        """(N, 2) int pixel coordinates of data points."""
        x, y = np.atleast_1d(np.asarray(x, float)), np.atleast_1d(np.asarray(y, float))
        if self.ylog:
            y = np.maximum(y, self.ylim[0] * 1e-3)
        x0, y0, x1, y1 = self.px
        u = x0 + (x - self.xlim[0]) / (self.xlim[1] - self.xlim[0]) * (x1 - x0)
        ty0, ty1 = self._ty(self.ylim[0]), self._ty(self.ylim[1])
        v = y1 - (self._ty(y) - ty0) / (ty1 - ty0) * (y1 - y0)
        return np.round(np.column_stack([u, v])).astype(np.int32)

    def _frame(self, title: str, xlabel: str, ylabel: str, grid: bool) -> None:
        x0, y0, x1, y1 = self.px
        if self.ylog:
            yticks = [10.0 ** k for k in range(math.floor(math.log10(self.ylim[0])),
                                               math.ceil(math.log10(self.ylim[1])) + 1)
                      if self.ylim[0] <= 10.0 ** k <= self.ylim[1] * (1 + 1e-9)]
        else:
            yticks = nice_ticks(*self.ylim)
        xticks = nice_ticks(*self.xlim)
        x_thousands = max(abs(v) for v in xticks) >= 10_000
        y_thousands = max(abs(v) for v in yticks) >= 10_000
        for value in xticks:
            u = int(self.to_px(value, self.ylim[0])[0, 0])
            if grid:
                cv2.line(self.image, (u, y0), (u, y1), LIGHT_GREY, 1)
            cv2.line(self.image, (u, y1), (u, y1 + 4), BLACK, 1)
            put_text(self.image, _tick_label(value, x_thousands), (u, y1 + 17), scale=0.4, anchor="center")
        for value in yticks:
            v = int(self.to_px(self.xlim[0], value)[0, 1])
            if grid:
                cv2.line(self.image, (x0, v), (x1, v), LIGHT_GREY, 1)
            cv2.line(self.image, (x0 - 4, v), (x0, v), BLACK, 1)
            put_text(self.image, _tick_label(value, y_thousands), (x0 - 7, v + 4), scale=0.4, anchor="right")
        cv2.rectangle(self.image, (x0, y0), (x1, y1), BLACK, 1)
        if title:
            put_text(self.image, title, ((x0 + x1) // 2, y0 - 9), scale=0.5, anchor="center", thickness=1)
        if xlabel:
            put_text(self.image, xlabel, ((x0 + x1) // 2, y1 + 34), anchor="center")
        if ylabel:
            put_vertical_text(self.image, ylabel, (x0 - 46, (y0 + y1) // 2))

    def _clip(self):
        x0, y0, x1, y1 = self.px
        return lambda img: img[y0:y1 + 1, x0:x1 + 1]

    def line(self, x, y, color_=BLUE, thickness: int = 2, dashed: bool = False) -> None:
        points = self.to_px(x, y)
        if len(points) < 2:
            return self.marker(x, y, color_)
        x0, y0, x1, y1 = self.px
        layer = self.image[y0:y1 + 1, x0:x1 + 1]  # draw clipped to the plotting area
        shifted = points - np.array([x0, y0])
        if dashed:
            for a, b in zip(shifted[:-1], shifted[1:]):
                length = max(int(np.hypot(*(b - a))), 1)
                for s in range(0, length, 12):
                    p = a + (b - a) * s / length
                    q = a + (b - a) * min(s + 6, length) / length
                    cv2.line(layer, tuple(int(c) for c in p), tuple(int(c) for c in q), color_, thickness, cv2.LINE_AA)
        else:
            cv2.polylines(layer, [shifted.reshape(-1, 1, 2)], False, color_, thickness, cv2.LINE_AA)

    def hline(self, y: float, color_=GREY, thickness: int = 1, dashed: bool = True) -> None:
        self.line([self.xlim[0], self.xlim[1]], [y, y], color_, thickness, dashed)

    def marker(self, x, y, color_=BLUE, size: int = 4, kind: str = "o") -> None:
        """Markers: 'o' filled disc, 's' square, 'x' cross, '+' plus, 'O' ring."""
        for u, v in self.to_px(x, y):
            if kind == "o":
                cv2.circle(self.image, (u, v), size, color_, -1, cv2.LINE_AA)
            elif kind == "O":
                cv2.circle(self.image, (u, v), size, color_, 2, cv2.LINE_AA)
            elif kind == "s":
                cv2.rectangle(self.image, (u - size, v - size), (u + size, v + size), color_, -1)
            elif kind in "x+":
                marker_type = cv2.MARKER_TILTED_CROSS if kind == "x" else cv2.MARKER_CROSS
                cv2.drawMarker(self.image, (u, v), color_, marker_type, 2 * size + 1, 2, cv2.LINE_AA)
            else:
                raise ValueError(f"marker kind {kind!r} is not allowed: use 'o', 'O', 's', 'x' or '+'")

    def circle(self, x: float, y: float, radius: float, color_=GREY, thickness: int = 1) -> None:
        """A circle of ``radius`` in x-axis data units (true circles need ``equal=True``)."""
        center = self.to_px(x, y)[0]
        edge = self.to_px(x + radius, y)[0]
        cv2.circle(self.image, tuple(int(c) for c in center), max(int(abs(edge[0] - center[0])), 1), color_,
                   thickness, cv2.LINE_AA)

    def arrow(self, x: float, y: float, dx: float, dy: float, color_=BLACK, thickness: int = 2) -> None:
        """An arrow from (x, y) to (x + dx, y + dy), in data units."""
        (u0, v0), (u1, v1) = self.to_px([x, x + dx], [y, y + dy])
        cv2.arrowedLine(self.image, (int(u0), int(v0)), (int(u1), int(v1)), color_, thickness, cv2.LINE_AA,
                        tipLength=0.3)

    def text(self, x: float, y: float, text: str, color_=BLACK, scale: float = 0.4) -> None:
        u, v = self.to_px(x, y)[0]
        put_text(self.image, text, (int(u) + 4, int(v) - 4), scale=scale, color_=color_)

    def legend(self, entries: Sequence[tuple[str, tuple[int, int, int]]], corner: str = "lower right") -> None:
        """A boxed legend of (label, colour) pairs in a corner of the plotting area."""
        if not entries:
            return
        x0, y0, x1, y1 = self.px
        width = max(text_size(label)[0] for label, _ in entries) + 36
        height = 18 * len(entries) + 8
        left = x1 - width - 6 if "right" in corner else x0 + 6
        top = y0 + 6 if "upper" in corner else y1 - height - 6
        cv2.rectangle(self.image, (left, top), (left + width, top + height), WHITE, -1)
        cv2.rectangle(self.image, (left, top), (left + width, top + height), GREY, 1)
        for i, (label, color_) in enumerate(entries):
            v = top + 16 + 18 * i
            cv2.line(self.image, (left + 6, v - 4), (left + 24, v - 4), color_, 2, cv2.LINE_AA)
            put_text(self.image, label, (left + 30, v))


@dataclasses.dataclass(frozen=True)
class Series:
    """One line of a plot: x and y values, a legend label, an optional colour and markers."""

    x: Sequence[float]
    y: Sequence[float]
    label: str = ""
    color: tuple[int, int, int] | None = None
    markers: bool = True
    dashed: bool = False


def _limits(values: np.ndarray, pad: float = 0.05, log: bool = False) -> tuple[float, float]:
    values = values[np.isfinite(values)]
    if log:
        values = values[values > 0]
    if values.size == 0:
        return (1.0, 10.0) if log else (0.0, 1.0)
    low, high = float(values.min()), float(values.max())
    if log:
        return 10 ** math.floor(math.log10(low)), 10 ** math.ceil(math.log10(high))
    if high == low:
        return low - 1.0, high + 1.0
    span = high - low
    return low - pad * span, high + pad * span


def line_plot(series: Sequence[Series], *, title: str = "", xlabel: str = "", ylabel: str = "",
              size: tuple[int, int] = (640, 360), xlim: tuple[float, float] | None = None,
              ylim: tuple[float, float] | None = None, ylog: bool = False,
              hlines: Sequence[tuple[float, str]] = (), legend: str = "lower right") -> np.ndarray:
    """One panel of series (lines with markers) and optional labelled horizontal reference lines."""
    if not series:
        raise ValueError("line_plot needs at least one series")
    xs = np.concatenate([np.asarray(s.x, float) for s in series])
    ys = np.concatenate([np.asarray(s.y, float) for s in series] + [np.array([v for v, _ in hlines], float)])
    image = canvas(*size)
    axes = Axes(image, (0, 0, size[0], size[1]), xlim or _limits(xs, 0.02), ylim or _limits(ys, log=ylog),
                title=title, xlabel=xlabel, ylabel=ylabel, ylog=ylog)
    for value, label in hlines:
        axes.hline(value)
        axes.text(axes.xlim[0], value, label, GREY)
    entries = []
    for i, s in enumerate(series):
        c = s.color or color(i)
        axes.line(s.x, s.y, c, dashed=s.dashed)
        if s.markers:
            axes.marker(s.x, s.y, c, size=3)
        if s.label:
            entries.append((s.label, c))
    axes.legend(entries, legend)
    return image


def stack(images: Sequence[np.ndarray], vertical: bool = True, gap: int = 0) -> np.ndarray:
    """Panels one above the other (or side by side), padded with white to a common size."""
    if not images:
        raise ValueError("stack needs at least one image")
    if vertical:
        width = max(img.shape[1] for img in images)
        padded = [cv2.copyMakeBorder(img, 0, gap, 0, width - img.shape[1], cv2.BORDER_CONSTANT, value=WHITE)
                  for img in images]
        return np.vstack(padded)
    height = max(img.shape[0] for img in images)
    padded = [cv2.copyMakeBorder(img, 0, height - img.shape[0], 0, gap, cv2.BORDER_CONSTANT, value=WHITE)
              for img in images]
    return np.hstack(padded)


def legend_band(entries: Sequence[tuple[str, tuple[int, int, int]]], width: int, height: int = 30,
                kinds: Sequence[str] | None = None) -> np.ndarray:
    """A one-row legend as its own image (stack it under a figure so it never hides data).

    ``kinds`` gives each entry's swatch: "line" (default) or a marker kind of :meth:`Axes.marker`."""
    band = canvas(width, height)
    widths = [text_size(label)[0] + 44 for label, _ in entries]
    x = max((width - sum(widths)) // 2, 4)
    v = height // 2 + 5
    for i, ((label, color_), w) in enumerate(zip(entries, widths)):
        kind = (kinds[i] if kinds else "line")
        if kind == "line":
            cv2.line(band, (x, v - 4), (x + 20, v - 4), color_, 2, cv2.LINE_AA)
        elif kind == "O":
            cv2.circle(band, (x + 10, v - 4), 7, color_, 1, cv2.LINE_AA)
        elif kind == "s":
            cv2.rectangle(band, (x + 5, v - 9), (x + 15, v + 1), color_, -1)
        else:
            cv2.circle(band, (x + 10, v - 4), 4, color_, -1, cv2.LINE_AA)
        put_text(band, label, (x + 26, v))
        x += w
    return band


def titled(image: np.ndarray, title: str, height: int = 34) -> np.ndarray:
    """The image with a centred title band on top."""
    band = canvas(image.shape[1], height)
    put_text(band, title, (image.shape[1] // 2, height - 11), scale=0.6, anchor="center")
    return np.vstack([band, image])


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write a BGR image as PNG (folders created); raise if OpenCV cannot write it."""
    return atomic.write_png(path, image)


def png_bytes(image: np.ndarray) -> bytes:
    """PNG-encoded bytes (for notebooks: ``IPython.display.Image(png_bytes(img))``)."""
    ok, data = cv2.imencode(".png", image)
    if not ok:
        raise ValueError("OpenCV could not encode the image as PNG")
    return data.tobytes()
