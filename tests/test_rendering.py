"""Headless MuJoCo rendering works here, and a missing GL library names its package."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from paper_repro import rendering


def test_check_rendering_works_here():
    ok, message = rendering.check_rendering()
    assert ok, message
    assert os.environ["MUJOCO_GL"] in ("egl", "osmesa")


def test_check_render_command_succeeds():
    result = subprocess.run([sys.executable, "-m", "paper_repro", "check-render"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "rendering works" in result.stdout


@pytest.mark.skipif(rendering.backend_available("osmesa"), reason="OSMesa is installed here")
def test_missing_backend_fails_naming_the_apt_package():
    """With a backend whose library is absent, check-render exits non-zero with the fix."""
    env = dict(os.environ, MUJOCO_GL="osmesa", PYOPENGL_PLATFORM="osmesa")
    result = subprocess.run([sys.executable, "-m", "paper_repro", "check-render"],
                            capture_output=True, text=True, timeout=120, env=env)
    assert result.returncode != 0
    assert "apt-get install -y libosmesa6" in result.stderr
