"""`make notebooks`' real-browser check: headless Chromium opens an executed notebook's HTML page,
finds its images loaded and saves a screenshot; a page with a broken or no image fails, naming it."""

from __future__ import annotations

import base64

import cv2
import nbformat
import numpy as np
import pytest

from paper_repro import notebooks
from paper_repro.demos import browser

pytestmark = pytest.mark.skipif(browser.missing() is not None, reason=f"no headless Chromium: {browser.missing()}")


def _page(tmp_path, name, outputs, markdown="# A page\n\n$$E = mc^2$$"):
    """An 'executed' notebook with the given outputs, written as HTML the way `make notebooks` does."""
    cells = [nbformat.v4.new_markdown_cell(markdown),
             nbformat.v4.new_code_cell("show()", outputs=outputs, execution_count=1)]
    return notebooks.write_html(nbformat.v4.new_notebook(cells=cells), tmp_path / f"{name}.html")


def _png_output():
    image = np.zeros((40, 60, 3), np.uint8)
    image[:, :30] = (0, 0, 255)
    data = base64.b64encode(cv2.imencode(".png", image)[1].tobytes()).decode()
    return nbformat.v4.new_output("display_data", data={"image/png": data, "text/plain": "<Image>"})


def test_a_page_whose_images_loaded_passes_and_gets_a_screenshot(tmp_path):
    page = _page(tmp_path, "good", [_png_output(), _png_output()])
    (found,) = notebooks.check_pages([page], window=(800, 600)).values()
    assert found.images == 2 and found.screenshot == tmp_path / "good.png"
    assert found.screenshot.read_bytes()[:4] == b"\x89PNG"
    shot = cv2.imread(str(found.screenshot))
    assert shot.shape[1] == 800 and 0 < shot.shape[0] <= 600  # the viewport of the window


def test_a_broken_image_or_none_at_all_fails_with_the_page_named(tmp_path):
    broken = _page(tmp_path, "broken", [_png_output()], markdown="# A page\n\n![missing](../figures/nope.png)")
    with pytest.raises(notebooks.PageError, match=r"broken.html: 2 image\(s\), 1 not loaded"):
        notebooks.check_pages([broken], window=(800, 600))
    empty = _page(tmp_path, "empty", [])
    with pytest.raises(notebooks.PageError, match="empty.html: 0 image"):
        notebooks.check_pages([empty], window=(800, 600))
