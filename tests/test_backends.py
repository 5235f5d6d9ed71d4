"""Every registered simulator with every registered gripper: the conformance checks of egbench.testing."""

import pytest
from conftest import registered

from egbench.testing import check_scene_kinematics


@pytest.mark.parametrize("simulator", registered("simulators"))
@pytest.mark.parametrize("gripper_name", registered("grippers"))
def test_fingertips_agree_with_the_kinematic_model_and_loops_stay_closed(simulator, gripper_name, camera, registry):
    from egbench.folders import resolve_gripper

    gripper = resolve_gripper(registry, gripper_name)
    scene = registry.get("simulators", simulator)().make_scene(gripper, camera)
    check_scene_kinematics(scene, gripper)
    scene.close()
