"""The generic report helpers: tables in three formats and OpenCV line plots."""

from __future__ import annotations

import csv
import io

import cv2
import numpy as np
import pytest

from paper_repro.report import plots, tables

HEADER = ["Source", "Successes", "Error (cm)"]
ROWS = [["Paper", "20/20", None], ["Ours | kit", "19/20", 3.14159]]


def test_write_table_writes_markdown_csv_and_latex(tmp_path):
    written = tables.write_table("table_demo", HEADER, ROWS, caption="Demo 100% & more", notes=["a note"],
                                 folder=tmp_path)
    assert sorted(written) == ["csv", "md", "tex"]
    md = written["md"].read_text()
    assert "| Paper | 20/20 | — |" in md and "Ours \\| kit" in md and "3.14" in md and "a note" in md
    rows = list(csv.reader(io.StringIO(written["csv"].read_text())))
    assert rows[0] == HEADER and rows[1][2] == "" and rows[2][2] == "3.14"  # the precision the .md shows
    tex = written["tex"].read_text()
    assert r"\begin{tabular}{lrr}" in tex and r"100\% \& more" in tex and r"\toprule" in tex


def test_tables_reject_ragged_rows_and_bad_stems(tmp_path):
    with pytest.raises(ValueError, match="row 0 has 2 cells; the header has 3"):
        tables.to_markdown(HEADER, [["a", "b"]])
    with pytest.raises(ValueError, match="stem"):
        tables.write_table("../escape", HEADER, ROWS, folder=tmp_path)


def test_line_plot_draws_series_and_saves_png(tmp_path):
    x = np.arange(10)
    image = plots.line_plot([plots.Series(x, x ** 2, "square"), plots.Series(x, x, "line", dashed=True)],
                            title="t", xlabel="x", ylabel="y", size=(400, 300), hlines=[(20.0, "twenty")])
    assert image.shape == (300, 400, 3) and image.dtype == np.uint8
    assert (image != 255).any(axis=2).mean() > 0.02  # something was drawn
    assert (np.all(image == plots.color(0), axis=2)).sum() > 50  # the first series' colour is there
    path = plots.save_png(plots.stack([image, image]), tmp_path / "plot.png")
    assert cv2.imread(str(path)).shape == (600, 400, 3)
    with pytest.raises(ValueError, match="png"):
        plots.save_png(image, tmp_path / "plot.jpg")


def test_axes_map_data_to_pixels_with_equal_scale_and_log_axis():
    image = plots.canvas(400, 300)
    axes = plots.Axes(image, (0, 0, 400, 300), (-2, 2), (-2, 2), equal=True)
    (u0, v0), (u1, v1) = axes.to_px([-2, 2], [-2, 2])
    assert abs((u1 - u0) - (v0 - v1)) <= 1  # one metre is as long on both axes
    log = plots.Axes(plots.canvas(400, 300), (0, 0, 400, 300), (0, 1), (0.01, 10), ylog=True)
    v = log.to_px([0, 0, 0], [0.01, 0.1, 10])[:, 1]
    assert v[0] > v[1] > v[2] and abs((v[0] - v[1]) * 3 - (v[0] - v[2])) <= 2
    with pytest.raises(ValueError, match="positive"):
        plots.Axes(plots.canvas(100, 100), (0, 0, 100, 100), (0, 1), (0, 1), ylog=True)


def test_nice_ticks_are_round_and_cover_the_range():
    assert plots.nice_ticks(0, 150_000) == [0, 25_000, 50_000, 75_000, 100_000, 125_000, 150_000]
    ticks = plots.nice_ticks(-0.37, 1.2)
    assert ticks[0] >= -0.37 and ticks[-1] <= 1.2 and len(ticks) >= 4
