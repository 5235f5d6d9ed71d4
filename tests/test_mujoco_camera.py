"""The MuJoCo scene's camera: one render and one GL context for every model, the images of ``mujoco.Renderer``."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.mujoco


def _renderer_images(mujoco, scene):
    """Depth and segmentation as ``mujoco.Renderer`` renders them (two renders), for the scene's state now."""
    renderer = mujoco.Renderer(scene.model, height=scene.camera.height, width=scene.camera.width)
    try:
        renderer.enable_depth_rendering()
        renderer.update_scene(scene.data, camera="observer", scene_option=scene._render_option)
        depth = renderer.render().copy()
        renderer.disable_depth_rendering()
        renderer.enable_segmentation_rendering()
        renderer.update_scene(scene.data, camera="observer", scene_option=scene._render_option)
        return depth, renderer.render().copy()
    finally:
        renderer.close()


def test_one_render_gives_the_renderers_depth_and_segmentation_for_every_object_with_one_gl_context(registry):
    """Three objects, so three compiled models: the scene's camera keeps its GL context across them and its one
    render gives the same depth and segmentation images, bit for bit, as ``mujoco.Renderer``'s two renders; the
    object is in view (thousands of its pixels)."""
    import mujoco

    from egbench.config.presets import resolve_protocol
    from egbench.hands.folders import resolve_gripper
    from egbench.objects.selection import open_object_set
    from egbench.trial.observe import settle_placement
    from egbench_mujoco.simulator import MujocoSimulator

    settings = resolve_protocol("efficientgrasp-v2", {})
    objects = open_object_set(registry, "primitives", {}, 0)
    scene = MujocoSimulator().make_scene(resolve_gripper(registry, "parallel_jaw"), settings.camera.model_dump())
    contexts = set()
    try:
        for seed, name in enumerate(objects.list_objects()[:3]):
            settle_placement(scene, objects.load(name), settings, seed)
            camera = scene._ensure_camera()
            depth, ids = camera.render(scene.data, scene._render_option)
            contexts.add(id(camera._gl))
            expected_depth, expected_ids = _renderer_images(mujoco, scene)
            assert depth.dtype == expected_depth.dtype and ids.dtype == expected_ids.dtype
            assert np.array_equal(depth, expected_depth), (name, np.abs(depth - expected_depth).max())
            assert np.array_equal(ids, expected_ids), (name, int((ids != expected_ids).sum()))
            assert (ids[..., 0] == scene._obj_visual).sum() > 1000, name
        assert len(contexts) == 1
    finally:
        scene.close()
    assert scene._camera_images is None
