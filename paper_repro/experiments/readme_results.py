"""``readme``: the last reproduce step, rewriting the README's generated results section."""

from __future__ import annotations

from pathlib import Path

from paper_repro.report import readme


def run() -> Path:
    path = readme.update()
    print(f"rewrote the results section of {path}")
    return path
