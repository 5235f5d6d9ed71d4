"""The PyBullet backend: same gripper folders, same protocol, measured against MuJoCo."""

import numpy as np
import pytest
from conftest import write_suite

from egbench.protocol import resolve_protocol
from egbench.workspace import chamfer

pytestmark = pytest.mark.pybullet


def test_observed_clouds_agree_with_mujoco(camera, registry):
    from egbench.folders import resolve_gripper
    from egbench.objects.selection import open_object_set
    from egbench.trial import random_object_pose
    from egbench_mujoco.simulator import MujocoSimulator
    from egbench_pybullet.simulator import PybulletSimulator

    settings = resolve_protocol("efficientgrasp-v1")
    gripper = resolve_gripper(registry, "parallel_jaw")
    objects = open_object_set(registry, "primitives", {}, 0)
    scenes = [MujocoSimulator().make_scene(gripper, camera), PybulletSimulator().make_scene(gripper, camera)]
    for name in ("box_000", "cylinder_001", "sphere_002"):
        asset = objects.load(name)
        pose = random_object_pose(asset, settings, np.random.default_rng(1))
        clouds = []
        for scene in scenes:
            scene.load_object(asset)
            scene.place_object(pose)
            clouds.append(scene.observe_points()[0])
        assert abs(len(clouds[0]) - len(clouds[1])) < 0.01 * len(clouds[0])
        assert chamfer(clouds[0], clouds[1]) < 2e-3
    for scene in scenes:
        scene.close()


def test_a_pybullet_trial_runs_end_to_end(tmp_path, registry):
    from egbench.runner import WorkerContext
    from egbench.suite import expand, load_suite

    spec = expand(load_suite(write_suite(tmp_path / "s.yaml", simulators=["pybullet"])), registry)[0]
    result = WorkerContext(registry).run(spec, tmp_path, record=True)
    assert not (result.failure or "").startswith("error:"), result.details
    assert result.backend["backend"] == "pybullet" and result.recording
