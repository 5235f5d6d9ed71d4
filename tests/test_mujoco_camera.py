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
    """Three objects, so three compiled models, each at two placements (the second render reuses the bound model):
    the scene's camera keeps its GL context across them and its one render gives the same depth and segmentation
    images, bit for bit, as ``mujoco.Renderer``'s two renders; the object is in view (thousands of its pixels). A
    model the camera refuses (no such camera) leaves it bound as it was."""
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
        for i, name in enumerate(objects.list_objects()[:3]):
            asset = objects.load(name)
            for seed in (2 * i, 2 * i + 1):
                settle_placement(scene, asset, settings, seed)
                camera = scene._ensure_camera()
                depth, ids = camera.render(scene.data, scene._render_option)
                contexts.add(id(camera._gl))
                expected_depth, expected_ids = _renderer_images(mujoco, scene)
                assert depth.dtype == expected_depth.dtype and ids.dtype == expected_ids.dtype
                assert np.array_equal(depth, expected_depth), (name, seed, np.abs(depth - expected_depth).max())
                assert np.array_equal(ids, expected_ids), (name, seed, int((ids != expected_ids).sum()))
                assert (ids[..., 0] == scene._obj_visual).sum() > 1000, (name, seed)
        assert len(contexts) == 1
        with pytest.raises(ValueError, match="no camera 'nope'"):
            camera.bind(scene.model, "nope", 1000)
        assert camera.bound
        again, _ = camera.render(scene.data, scene._render_option)
        assert np.array_equal(again, depth)
    finally:
        scene.close()
    assert scene._camera_images is None


def test_the_camera_refuses_an_orthographic_camera_and_a_model_too_large_for_its_buffer_in_one_line():
    """Its depth is a perspective projection's, and a model whose off-screen buffer is smaller than the image cannot
    be rendered: each refused before anything is bound."""
    import mujoco

    from egbench_mujoco.camera import DepthSegmentationCamera

    xml = """<mujoco><visual><global offwidth="64" offheight="48"/></visual><worldbody>
      <camera name="side" pos="0 -1 0.2" xyaxes="1 0 0 0 0 1"/>
      <camera name="flat" pos="0 -1 0.2" xyaxes="1 0 0 0 0 1" projection="orthographic" fovy="1"/>
      <geom type="sphere" size="0.1"/></worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    camera = DepthSegmentationCamera(mujoco, 64, 48)
    try:
        with pytest.raises(ValueError, match="camera 'flat' is orthographic"):
            camera.bind(model, "flat", 100)
        assert not camera.bound
        camera.bind(model, "side", 100)
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        depth, ids = camera.render(data, mujoco.MjvOption())
        sphere = ids[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)
        assert depth.shape == (48, 64) and sphere.any()
        # depth along the view axis: the sphere's nearest point 0.9 m ahead, its rim under 1 m
        assert abs(depth[sphere].min() - 0.9) < 0.005 and depth[sphere].max() < 1.0
    finally:
        camera.close()
    big = DepthSegmentationCamera(mujoco, 640, 480)
    try:
        with pytest.raises(ValueError, match="exceeds the model's off-screen buffer"):
            big.bind(model, "side", 100)
    finally:
        big.close()
