"""Driving the served demonstration tool in a real headless Chromium (Selenium).

Used by the browser test, the latency benchmark and ``make teleop-screenshot``, so all three
click and type exactly as a person's browser does: mouse clicks at pixel offsets on the pad
image (ipyevents turns them into image pixel coordinates) and key presses while the mouse is
over the pad. Debian's ``chromium`` and ``chromium-driver`` packages are used as installed;
nothing is downloaded at run time.
"""

from __future__ import annotations

import contextlib
import re
import shutil
import time
from pathlib import Path
from typing import Iterable, Iterator, Sequence

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
WINDOW = (1280, 860)
INSTALL_HINT = "apt-get install -y chromium chromium-driver (what .ci/run installs)"

# A step of a scripted drive: ("click", (x, y)) in pad pixels, or ("key", "w").
Step = tuple[str, object]

# In the page: the time of every click (capturing listener) and of every camera frame shown
# (the camera <img> got a new picture, decoded, and the next animation frame ran).
_PROBE = """
if (!window.__teleop) {
  window.__teleop = {clicks: [], frames: []};
  document.addEventListener('click', () => window.__teleop.clicks.push(performance.now()), true);
  const cam = document.querySelector('img.teleop-camera');
  new MutationObserver(() => cam.decode().then(
      () => requestAnimationFrame(() => window.__teleop.frames.push(performance.now())),
      () => {})).observe(cam, {attributes: true, attributeFilter: ['src']});
}
"""


def missing() -> str | None:
    """Why a headless Chromium cannot be driven here (None when it can)."""
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (make setup installs the dev extra)"
    for path in (CHROMIUM, CHROMEDRIVER):
        if not (Path(path).is_file() or shutil.which(Path(path).name)):
            return f"{path} is not installed: {INSTALL_HINT}"
    return None


def chromium(window: tuple[int, int] = WINDOW):
    """A headless Chromium under Debian's chromedriver."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    reason = missing()
    if reason:
        raise RuntimeError(f"cannot start a headless Chromium: {reason}")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM if Path(CHROMIUM).is_file() else shutil.which("chromium")
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                 f"--window-size={window[0]},{window[1]}", "--hide-scrollbars"):
        options.add_argument(flag)
    driver_path = CHROMEDRIVER if Path(CHROMEDRIVER).is_file() else shutil.which("chromedriver")
    return webdriver.Chrome(options=options, service=Service(driver_path))


class TeleopPage:
    """The served tool in one browser tab: click the pad, press keys, read the status line."""

    def __init__(self, driver, url: str, timeout: float = 120.0):
        from selenium.webdriver.common.by import By
        from selenium.webdriver.support import expected_conditions as ec
        from selenium.webdriver.support.ui import WebDriverWait

        self.driver, self.timeout, self._by = driver, float(timeout), By
        driver.get(url)
        self.pad = WebDriverWait(driver, timeout).until(
            ec.visibility_of_element_located((By.CSS_SELECTOR, "img.teleop-pad")))
        self.wait_for(lambda: self.step_count() == 0 and self.pad.get_attribute("src"), "the first frame")
        self.driver.execute_script(_PROBE)

    def element(self, css: str):
        return self.driver.find_element(self._by.CSS_SELECTOR, css)

    def text(self, name: str) -> str:
        """The text of the ``teleop-<name>`` widget (``status``, ``message``)."""
        return self.element(f".teleop-{name}").text

    def step_count(self) -> int | None:
        match = re.search(r"step (\d+)", self.text("status"))
        return int(match.group(1)) if match else None

    def wait_for(self, condition, what: str):
        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            value = condition()
            if value:
                return value
            time.sleep(0.05)
        raise TimeoutError(f"the page did not show {what} within {self.timeout:.0f} s; status: "
                           f"{self.text('status')!r}, message: {self.text('message')!r}")

    def click_pad(self, x: float, y: float) -> None:
        """A mouse click at pad pixel ``(x, y)`` (origin top left); waits for the step it makes."""
        from selenium.webdriver.common.action_chains import ActionChains

        before = self.step_count()
        rect = self.pad.rect
        dx, dy = int(round(x - rect["width"] / 2)), int(round(y - rect["height"] / 2))
        ActionChains(self.driver).move_to_element_with_offset(self.pad, dx, dy).click().perform()
        self.wait_for(lambda: self.step_count() == before + 1, f"step {before + 1}")

    def press(self, key: str) -> None:
        """Press a key with the mouse over the pad (where the tool listens); waits for the redraw."""
        from selenium.webdriver.common.action_chains import ActionChains
        from selenium.webdriver.common.keys import Keys

        typed = {" ": Keys.SPACE, "ArrowUp": Keys.ARROW_UP, "ArrowDown": Keys.ARROW_DOWN,
                 "ArrowLeft": Keys.ARROW_LEFT, "ArrowRight": Keys.ARROW_RIGHT, "Enter": Keys.ENTER}.get(key, key)
        before_src, before_step = self.pad.get_attribute("src"), self.step_count()
        ActionChains(self.driver).move_to_element(self.pad).send_keys(typed).perform()
        if key in (" ", "Enter"):  # sends the pending depth / yaw: one step
            self.wait_for(lambda: self.step_count() == before_step + 1, f"step {before_step + 1}")
        else:  # the pad redraws its "next: dz .. dyaw .." line
            self.wait_for(lambda: self.pad.get_attribute("src") != before_src, f"the pad redrawn after {key!r}")

    def drive(self, script: Iterable[Step]) -> None:
        for kind, value in script:
            if kind == "click":
                self.click_pad(*value)
            elif kind == "key":
                self.press(str(value))
            else:
                raise ValueError(f"unknown drive step {kind!r}: use ('click', (x, y)) or ('key', name)")

    def wait_saved(self) -> str:
        """Wait for the tool's "saved <file>" note (it saves each episode as it ends); returns it."""
        return self.wait_for(lambda: (m := re.search(r"saved (\S+\.npz)", self.text("message"))) and m.group(1),
                             "the episode saved")

    def click_latencies(self, points: Sequence[tuple[float, float]]) -> list[float]:
        """Milliseconds from each pad click to the next camera frame shown, measured in the page."""
        latencies = []
        for x, y in points:
            clicks = len(self.driver.execute_script("return window.__teleop.clicks"))
            self.click_pad(x, y)
            probe = self.wait_for(lambda: self._frame_after(clicks), "a camera frame after the click")
            latencies.append(probe)
        return latencies

    def _frame_after(self, clicks_before: int) -> float | None:
        state = self.driver.execute_script("return window.__teleop")
        if len(state["clicks"]) <= clicks_before:
            return None
        clicked = state["clicks"][clicks_before]
        later = [t for t in state["frames"] if t > clicked]
        return (later[0] - clicked) if later else None

    def screenshot(self, path: str | Path) -> Path:
        """The browser window, grown to the whole page, as a PNG."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        height = self.driver.execute_script(
            "return Math.max(...[...document.querySelectorAll('.teleop-message, .teleop-status')]"
            ".map(e => e.getBoundingClientRect().bottom))")
        self.driver.set_window_size(WINDOW[0], max(int(height) + 140, 400))  # + the window's own chrome
        if not self.driver.save_screenshot(str(path)):
            raise RuntimeError(f"Chromium could not write the screenshot {path}")
        return path


@contextlib.contextmanager
def open_tool(options, timeout: float = 120.0, log: Path | None = None) -> Iterator[TeleopPage]:
    """Serve the tool with ``options`` (:class:`~paper_repro.demos.server.TeleopOptions`), open it in
    a headless Chromium and yield the page; closes both afterwards."""
    from paper_repro.demos import server

    with server.running(options, timeout, log) as url:
        driver = chromium()
        try:
            yield TeleopPage(driver, url, timeout)
        finally:
            driver.quit()
