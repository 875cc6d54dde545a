"""``make bench``'s scaling curves as PNG: cost against work, one panel per :class:`Curve`.

Lives in ``report`` (OpenCV drawing) while ``Curve`` lives in the base ``benchmarks`` module, which
reaches this one by a "module:function" string, so the benchmark registry stays free of cv2.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from paper_repro.benchmarks import Curve
from paper_repro.report import plots


def curve_image(curve: Curve, size: tuple[int, int] = (640, 380)) -> np.ndarray:
    """One line plot of the curve's series (y from 0, so a flat curve reads as flat), its note below;
    a series whose label says "extrapolated" is drawn dashed, without markers (no measured points)."""
    series = [plots.Series(x, y, label, markers="extrapolated" not in label, dashed="extrapolated" in label)
              for label, x, y in curve.series]
    top = max((max(y) for _, _, y in curve.series if len(y)), default=1.0)
    _, _, first = curve.series[0]
    falling = len(first) > 1 and first[-1] < first[0]  # the legend goes where the first series is not
    image = plots.line_plot(series, title=curve.title, xlabel=curve.xlabel, ylabel=curve.ylabel, size=size,
                            ylim=(0.0, 1.15 * top if top > 0 else 1.0),
                            legend="lower left" if falling else "lower right")
    if not curve.note:
        return image
    words, lines = curve.note.split(), [""]
    for word in words:  # wrap the note to the panel's width
        candidate = f"{lines[-1]} {word}".strip()
        if plots.text_size(candidate, 0.4)[0] > size[0] - 20 and lines[-1]:
            lines.append(word)
        else:
            lines[-1] = candidate
    band = plots.canvas(size[0], 8 + 16 * len(lines))
    for i, line in enumerate(lines):
        plots.put_text(band, line, (10, 18 + 16 * i), scale=0.4, color_=plots.GREY)
    return np.vstack([image, band])


def save_curve(curve: Curve, path: str | Path) -> Path:
    """Draw the curve and write it as PNG at ``path``."""
    return plots.save_png(curve_image(curve), path)
