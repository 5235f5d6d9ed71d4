"""Choose MuJoCo's off-screen GL backend before ``mujoco`` is imported."""

from __future__ import annotations

import ctypes.util
import os
import sys

# set by choose_gl_backend when mujoco had been imported before it could set MUJOCO_GL: too late for this process
CHOSEN_TOO_LATE: list[str] = []


def choose_gl_backend() -> str | None:
    """Keep MUJOCO_GL if the user set it; with a display use GLFW; headless, EGL, else OSMesa."""
    if "MUJOCO_GL" in os.environ:
        return os.environ["MUJOCO_GL"]
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return None
    for backend, library in (("egl", "EGL"), ("osmesa", "OSMesa")):
        if ctypes.util.find_library(library):
            if "mujoco" in sys.modules:  # it read MUJOCO_GL when imported, so this process keeps its choice
                CHOSEN_TOO_LATE[:] = [backend]
            os.environ["MUJOCO_GL"] = backend
            if backend == "osmesa":
                os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
            else:
                os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
            return backend
    return None


def render_fix() -> str:
    """How to make off-screen rendering work, for the error that says it does not."""
    if CHOSEN_TOO_LATE:
        return (
            f"mujoco was imported before egbench could choose its off-screen GL backend; set "
            f"MUJOCO_GL={CHOSEN_TOO_LATE[0]} before importing mujoco (or import egbench's simulator first)"
        )
    return RENDER_FIX


RENDER_FIX = (
    "install an off-screen GL: apt-get install -y libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6 "
    "(or set MUJOCO_GL=egl|osmesa)"
)
