"""Every registered simulator with every registered gripper through the conformance kit of egbench.testing (the same
call a third-party backend's tests make, see docs/plugins.md), and the backends against each other."""

import functools

import pytest
from conftest import ENGINE_MARKS, every_engine, registered

from egbench.testing import check_backend

# Every check runs for every pairing: a defect the kit finds in a built-in backend is fixed, or its pairing gets a
# strict xfail that states the measured numbers (the kit found two so far, both fixed: SAPIEN's wrist weld let the
# palm turn, PyBullet kept contacts through a teleport).


@functools.cache
def _gripper(name: str):
    from egbench.hands.folders import resolve_gripper
    from egbench.registry import Registry

    return resolve_gripper(Registry.default(), name)  # one per session: RUTH's loop seeds are solved once


def _arm(name: str | None):
    from egbench.hands.folders import resolve_arm
    from egbench.registry import Registry

    return None if name is None else resolve_arm(Registry.default(), name)


def _id(simulator: str, gripper: str, arm: str | None) -> str:
    return f"{simulator}-{gripper}-{arm or 'floating'}"


def _pairings(grippers, arm=None, marks=()):
    return [
        pytest.param(
            simulator,
            gripper,
            arm,
            marks=[*marks, *([ENGINE_MARKS[simulator]] if simulator in ENGINE_MARKS else [])],
            id=_id(simulator, gripper, arm),
        )
        for simulator in registered("simulators")
        for gripper in grippers
    ]


def _run_kit(simulator, gripper_name, arm_name, registry):
    # The same call a third-party backend's test makes.
    check_backend(registry.get("simulators", simulator)(), _gripper(gripper_name), arm=_arm(arm_name), name=simulator)


@pytest.mark.parametrize("simulator, gripper_name, arm_name", _pairings(registered("grippers")))
def test_backend_passes_the_conformance_kit(simulator, gripper_name, arm_name, registry):
    _run_kit(simulator, gripper_name, arm_name, registry)


@pytest.mark.parametrize(
    "simulator, gripper_name, arm_name", _pairings(["parallel_jaw", "ruth"], "ur5", [pytest.mark.slow])
)
def test_backend_with_the_gripper_on_an_arm_passes_the_conformance_kit(simulator, gripper_name, arm_name, registry):
    _run_kit(simulator, gripper_name, arm_name, registry)


@every_engine
@pytest.mark.parametrize("gripper_name", registered("grippers"))
def test_fingertips_agree_across_backends_within_a_millimetre(gripper_name, camera, registry):
    import numpy as np
    from scipy.spatial.transform import Rotation

    from egbench.geometry import make_transform

    gripper = _gripper(gripper_name)
    rng = np.random.default_rng(3)
    lo, hi = gripper.actuator_ranges.T
    targets = [
        (
            make_transform(Rotation.random(random_state=rng).as_matrix(), np.array([0.3, 0.2, 0.6])),
            lo + rng.random(len(lo)) * (hi - lo),
        )
        for _ in range(3)
    ]
    tips = {}
    for simulator in registered("simulators"):
        scene = registry.get("simulators", simulator)().make_scene(gripper, camera)
        tips[simulator] = []
        for T, actuators in targets:
            scene.set_gripper(T, actuators)
            scene.step(0.3)
            tips[simulator].append(scene.fingertips_world())
        scene.close()
    reference = np.array(tips.pop("mujoco"))
    for simulator, values in tips.items():
        error = np.linalg.norm(np.array(values) - reference, axis=-1).max()
        assert error < 1e-3, f"{simulator} vs mujoco: {error * 1000:.3f} mm"


def test_the_pybullet_client_keeps_its_functions_bound_to_its_own_server_until_it_disconnects():
    """The PyBullet scene's client looks each function up once; after ``disconnect`` none of the kept ones may
    reach the server pybullet hands the next client (it reuses the id)."""
    pybullet = pytest.importorskip("pybullet")
    from egbench_pybullet.simulator import _bullet_client

    a = _bullet_client(pybullet)
    assert a.getNumBodies() == 0 and "getNumBodies" in a.__dict__
    a.disconnect()
    b = _bullet_client(pybullet)
    b.createMultiBody(baseMass=1.0)
    with pytest.raises(pybullet.error):
        a.getNumBodies()
    assert b.getNumBodies() == 1
    b.disconnect()
