"""``make teleop-screenshot``: the served demonstration tool as a person's browser shows it.

Serves the tool in the training conditions, drives a few steps in headless Chromium (the
same clicks and keys a person would make) and saves the page as ``demo_tool_browser.png``:
into ``figures/`` at paper scale only, else under ``build/<scale>/``, so a quick run never
replaces the committed figure. The recorded steps go to a throwaway folder, not the dataset.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from paper_repro import config, paths

FILE = "demo_tool_browser.png"
# A few steps toward the first goal area: depth up, forward-left with a little yaw, forward.
SCRIPT = [("key", "w"), ("click", (100, 40)), ("key", "a"), ("click", (120, 20)), ("click", (130, 60))]


def output_path() -> Path:
    if config.is_smoke():
        return paths.build_dir() / config.scale() / FILE
    return paths.figures_dir() / FILE


def screenshot(path: str | Path | None = None, controller: str = "default", port: int | None = None) -> Path:
    """Serve, drive :data:`SCRIPT`, and write the page's screenshot; returns its path."""
    from paper_repro.demos import browser, server

    reason = browser.missing()
    if reason:
        raise SystemExit(f"teleop-screenshot: no headless Chromium: {reason}")
    path = Path(path) if path is not None else output_path()
    with tempfile.TemporaryDirectory(prefix="teleop_screenshot_") as scratch:
        options = server.TeleopOptions(port=port or server.free_port(), controller=controller,
                                       out=str(Path(scratch) / "steps"))
        with browser.open_tool(options, timeout=300.0, log=paths.build_dir() / "teleop_screenshot_voila.log") as page:
            page.drive(SCRIPT)
            return page.screenshot(path)


def main(controller: str = "default", port: int | None = None) -> None:
    """``teleop-screenshot`` command."""
    print(f"wrote {screenshot(controller=controller, port=port)}")
