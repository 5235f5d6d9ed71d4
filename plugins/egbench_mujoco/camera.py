"""The observing camera's depth and segmentation images from one render, with one GL context per scene.

``mujoco.Renderer`` makes a GL context with every renderer and renders once per image kind. A scene is compiled
afresh for every object, so a renderer per model paid a context and a cold first render per object change, and two
renders per observation. Here the context outlives the models: a model change makes only a new ``MjrContext`` and
``MjvScene``, and one render gives both images (depth and colour are read from the same frame; the colours are the
geoms' segmentation ids, as ``mujoco.Renderer`` renders for either image). The images are those of
``mujoco.Renderer``'s depth and segmentation modes, bit for bit (``tests/test_mujoco_camera.py``).
"""

from __future__ import annotations

import contextlib
from typing import Any

import numpy as np


class DepthSegmentationCamera:
    """Depth (metres along the view axis, float32) and each pixel's (object id, object type) of one fixed
    perspective camera, for any model of the same image size. ``bind`` a model before rendering it; ``close``
    frees the GL context."""

    def __init__(self, mujoco: Any, width: int, height: int):
        self._mj = mujoco
        self.width, self.height = width, height
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._gl = None
        context_cls = getattr(mujoco, "GLContext", None)
        if context_cls is not None:
            # the context is freed by ``close`` only, after the MjrContext that uses it
            owned = type(f"_Scene{context_cls.__name__}", (context_cls,), {"__del__": lambda self: None})
            self._gl = owned(width, height)
        self._context = None
        self._model = None
        self._scene = None
        self._camera = mujoco.MjvCamera()
        self._rgb = np.empty((height, width, 3), dtype=np.uint8)
        self._depth = np.empty((height, width), dtype=np.float32)

    def bind(self, model: Any, camera: str, max_geom: int) -> None:
        """Render ``model`` from now on, from its fixed perspective camera named ``camera``. Checked before anything
        changes: a refused model leaves the camera as it was."""
        mj = self._mj
        if self.width > model.vis.global_.offwidth or self.height > model.vis.global_.offheight:
            raise ValueError(
                f"a {self.width}x{self.height} image exceeds the model's off-screen buffer "
                f"({model.vis.global_.offwidth}x{model.vis.global_.offheight})"
            )
        camera_id = mj.mj_name2id(model, mj.mjtObj.mjOBJ_CAMERA.value, camera)
        if camera_id < 0:
            raise ValueError(f"the model has no camera {camera!r}")
        if model.cam_projection[camera_id] != mj.mjtProjection.mjPROJ_PERSPECTIVE:
            raise ValueError(f"camera {camera!r} is orthographic: its depth is not a perspective projection's")
        self.release()
        self._make_current()
        context = mj.MjrContext(model, mj.mjtFontScale.mjFONTSCALE_50.value)
        mj.mjr_setBuffer(mj.mjtFramebuffer.mjFB_OFFSCREEN.value, context)
        context.readDepthMap = mj.mjtDepthMap.mjDEPTH_ZEROFAR
        scene = mj.MjvScene(model=model, maxgeom=max_geom)
        self._camera.type = mj.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = camera_id
        self._context, self._scene, self._model = context, scene, model

    @property
    def bound(self) -> bool:
        return self._model is not None

    def render(self, data: Any, option: Any) -> tuple[np.ndarray, np.ndarray]:
        """(depth (H, W) float32 m, ids (H, W, 2) int32: object id and ``mjtObj`` type, −1 where no object is) of
        ``data`` as the bound model's camera sees it, ``option`` choosing the geom groups."""
        mj, scene = self._mj, self._scene
        if self._model is None:
            raise RuntimeError("render before bind")
        mj.mjv_updateScene(self._model, data, option, None, self._camera, mj.mjtCatBit.mjCAT_ALL.value, scene)
        scene.flags[mj.mjtRndFlag.mjRND_SEGMENT] = True
        scene.flags[mj.mjtRndFlag.mjRND_IDCOLOR] = True
        self._make_current()
        mj.mjr_render(self._rect, scene, self._context)
        mj.mjr_readPixels(self._rgb, self._depth, self._rect, self._context)
        depth = self._metres(self._depth)
        ids = self._object_ids(self._rgb)
        if self._gl is not None:  # the GL image's first row is the bottom one
            depth, ids = depth[::-1].copy(), ids[::-1].copy()
        return depth, ids

    def _metres(self, buffer: np.ndarray) -> np.ndarray:
        """The depth buffer (reversed: 1 near, 0 far) as distances, in the float32 arithmetic of a perspective
        camera's projection."""
        extent = self._model.stat.extent
        far = np.float32(self._model.vis.map.zfar * extent)
        near = np.float32(self._model.vis.map.znear * extent)
        c = np.float32(-0.5) * (-(far + near) / (far - near)) - np.float32(0.5)
        d = np.float32(-0.5) * (-(np.float32(2) * far * near) / (far - near))
        return (d / (buffer.astype(np.float64) + c)).astype(np.float32)

    def _object_ids(self, rgb: np.ndarray) -> np.ndarray:
        """Each pixel's colour is its geom's segmentation id + 1 (0: background): → (object id, type) per pixel."""
        image = rgb.astype(np.uint32)
        segment = image[..., 0] + image[..., 1] * (1 << 8) + image[..., 2] * (1 << 16)
        scene = self._scene
        lookup = np.full((scene.ngeom + 1, 2), -1, dtype=np.int32)
        for geom in scene.geoms[: scene.ngeom]:
            if geom.segid != -1:
                lookup[geom.segid + 1] = (geom.objid, geom.objtype)
        return lookup[segment]

    def _make_current(self) -> None:
        if self._gl is not None:
            self._gl.make_current()

    def release(self) -> None:
        """Free what belongs to the bound model (its textures and meshes on the GPU); the GL context stays."""
        context, self._context, self._scene, self._model = self._context, None, None, None
        if context is not None:
            self._make_current()
            context.free()

    def close(self) -> None:
        self.release()
        if self._gl is not None:
            self._gl.free()
            self._gl = None

    def __del__(self) -> None:
        # At interpreter exit the GL bindings may be torn down before this object: nothing is left to free then.
        with contextlib.suppress(Exception):
            self.close()
