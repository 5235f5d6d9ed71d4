"""Choose MuJoCo's off-screen GL backend before ``mujoco`` is imported."""

from __future__ import annotations

import ctypes.util
import os


def choose_gl_backend() -> str | None:
    """Keep MUJOCO_GL if the user set it; with a display use GLFW; headless, EGL, else OSMesa."""
    if "MUJOCO_GL" in os.environ:
        return os.environ["MUJOCO_GL"]
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return None
    for backend, library in (("egl", "EGL"), ("osmesa", "OSMesa")):
        if ctypes.util.find_library(library):
            os.environ["MUJOCO_GL"] = backend
            if backend == "osmesa":
                os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
            else:
                os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
            return backend
    return None


RENDER_FIX = (
    "install an off-screen GL: apt-get install -y libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6 "
    "(or set MUJOCO_GL=egl|osmesa)"
)
