"""Headless OpenGL for MuJoCo: EGL (Mesa) by default, OSMesa as the fallback.

MuJoCo picks its GL backend from ``MUJOCO_GL`` when it first creates a context, so this
must run before any renderer is made; importing ``paper_repro`` does it. A user's own
``MUJOCO_GL`` always wins.
"""

from __future__ import annotations

import ctypes.util
import os

# Debian/Ubuntu package that provides each backend's library, for error messages.
SYSTEM_PACKAGES = {"egl": "libegl1 libgl1-mesa-dri", "osmesa": "libosmesa6"}


def backend_available(backend: str) -> bool:
    """Whether the shared library behind a MuJoCo GL backend can be found."""
    library = {"egl": "EGL", "osmesa": "OSMesa", "glfw": "glfw"}.get(backend)
    return library is not None and ctypes.util.find_library(library) is not None


def configure_headless_gl() -> str:
    """Set ``MUJOCO_GL`` (and PyOpenGL's platform) unless the user chose one; return it."""
    backend = os.environ.get("MUJOCO_GL")
    if not backend:
        backend = "egl" if backend_available("egl") or not backend_available("osmesa") else "osmesa"
        os.environ["MUJOCO_GL"] = backend
    if backend in ("egl", "osmesa"):
        os.environ.setdefault("PYOPENGL_PLATFORM", backend)
    return backend


def check_rendering() -> tuple[bool, str]:
    """Render one tiny offscreen frame; return (ok, message naming the fix when it fails)."""
    backend = configure_headless_gl()
    try:
        import mujoco

        model = mujoco.MjModel.from_xml_string(
            '<mujoco><visual><quality shadowsize="0" offsamples="0"/></visual>'
            '<worldbody><light pos="0 0 3"/><geom type="sphere" size="0.5"/></worldbody></mujoco>'
        )
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        with mujoco.Renderer(model, 16, 16) as renderer:
            renderer.update_scene(data)
            image = renderer.render()
        if image.shape != (16, 16, 3):
            return False, f"offscreen render returned shape {image.shape}, expected (16, 16, 3)"
    except Exception as error:  # noqa: BLE001 - we report any GL failure with the fix
        package = SYSTEM_PACKAGES.get(backend, "libegl1 libgl1-mesa-dri (or libosmesa6)")
        return False, (
            f"MuJoCo offscreen rendering with MUJOCO_GL={backend} failed: {error}. "
            f"Install the system library: sudo apt-get install -y {package} "
            f"(or try MUJOCO_GL=osmesa with libosmesa6)"
        )
    return True, f"MuJoCo offscreen rendering works (MUJOCO_GL={backend})"


def main() -> None:
    """``check-render``: print that rendering works, or exit non-zero naming the package to install."""
    ok, message = check_rendering()
    if not ok:
        raise SystemExit(message)
    print(message)
