"""Benchmark of demo recording: how fast the expert records, and how big a demo is on disk.

The figures behind "time to record the 80 demos" and "dataset size": demos per second,
HL steps per second (one step = 5 LL steps, a camera frame and a sonar frame), and the
compressed bytes per transition of the episode files.
"""

from __future__ import annotations

import tempfile
import time

from paper_repro import config


def recording_rate():
    from paper_repro.benchmarks import Row
    from paper_repro.config import DemoConfig
    from paper_repro.demos import dataset as ds
    from paper_repro.demos import recorder

    n = config.by_scale(smoke=1, paper=6)
    demo_config = DemoConfig(n_episodes=n)
    env = recorder.make_env(demo_config.controller, demo_config.fog_density, demo_config.noise)
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        summary = recorder.record_demos(demo_config, folder, progress=False, env=env)
        elapsed = time.perf_counter() - start
        transitions = sum(e.length for e in ds.load_dataset(folder))
    env.close()
    controller = summary["ll_controller"]
    return [
        Row(f"expert demo recording ({controller} LL)", summary["demos"] / elapsed, "demos/s"),
        Row(f"expert demo recording ({controller} LL)", transitions / elapsed, "HL steps/s"),
        Row("demo dataset size", summary["bytes"] / max(transitions, 1) / 1e3, "kB/transition"),
    ]


def browser_latency():
    """Click-to-frame latency of the served demo tool in headless Chromium: from a click on the
    pad to the next camera frame shown (the HL step, PNG encoding, the widget message, decode,
    paint), measured inside the page. It is what an operator waits for per action."""
    import numpy as np

    from paper_repro.benchmarks import Row
    from paper_repro.demos import browser, server

    reason = browser.missing()
    if reason:
        raise RuntimeError(f"no headless Chromium for the latency benchmark: {reason}")
    clicks = config.by_scale(smoke=5, paper=30)
    # Forward-ish clicks that always move the vehicle, so every step changes the camera picture.
    points = [(120 + (i % 3 - 1) * 40, 40) for i in range(clicks)]
    with tempfile.TemporaryDirectory() as folder:
        options = server.TeleopOptions(port=server.free_port(), max_steps=clicks + 1, out=f"{folder}/steps")
        with browser.open_tool(options, timeout=300.0) as page:
            page.click_pad(120, 120)  # warm-up: first-step caches are not the figure
            latencies = np.array(page.click_latencies(points))
    return [
        Row(f"demo tool in Chromium: click -> next camera frame, median of {clicks}", float(np.median(latencies)),
            "ms"),
        Row(f"demo tool in Chromium: click -> next camera frame, p90 of {clicks}",
            float(np.percentile(latencies, 90)), "ms"),
    ]
