"""The authored UR5: DH kinematics, IK, reachability, and trials with the gripper on the arm."""

import numpy as np
import pytest
from conftest import REPO, simulators, write_suite

from egbench.geometry import make_transform
from egbench.hands.arm import Arm

TOOL_DOWN = np.diag([1.0, -1.0, -1.0])


@pytest.fixture(scope="module")
def ur5():
    return Arm.load(REPO / "arms" / "ur5")


def test_zero_pose_matches_the_published_ur5(ur5):
    T = ur5.flange_world(np.zeros(6))[0]
    np.testing.assert_allclose(T[:3, 3], [-0.81725, -0.19145, -0.005491], atol=1e-5)


@pytest.mark.parametrize("xyz", [(0.5, 0.0, 0.25), (0.45, 0.05, 0.12), (0.55, -0.05, 0.2), (0.3, 0.3, 0.3)])
def test_ik_reaches_poses_over_the_table(ur5, xyz):
    target = make_transform(TOOL_DOWN, np.array(xyz))
    result = ur5.ik(target)
    assert ur5.reached(result)
    q = result[0]
    np.testing.assert_allclose(ur5.root_world(q)[0], target, atol=2e-3)
    lo, hi = ur5.limits.T
    assert np.all((q >= lo) & (q <= hi))


def test_poses_beyond_reach_are_unreachable(ur5):
    assert not ur5.reached(ur5.ik(make_transform(TOOL_DOWN, np.array([1.2, 0.0, 0.2]))))


@pytest.mark.parametrize("simulator", simulators())
def test_the_mounted_hand_follows_the_arm_in_every_backend(simulator, ur5, camera, registry):
    from egbench.geometry import apply
    from egbench.hands.folders import resolve_gripper

    gripper = resolve_gripper(registry, "ruth")  # a closed loop on the arm, too
    scene = registry.get("simulators", simulator)().make_scene(gripper, camera, ur5)
    T_palm = make_transform(TOOL_DOWN, np.array([0.5, 0.05, 0.25]))
    actuators = gripper.actuator_ranges.mean(axis=1)
    scene.set_gripper(T_palm, actuators)
    for _ in range(50):  # 5 cm up in one second, as the protocol's lift
        T_palm[2, 3] += 0.001
        scene.command(T_palm, actuators)
        scene.step(0.02)
    scene.step(0.3)
    predicted = apply(T_palm, gripper.fingertips_palm(actuators[None])[0])
    error = np.linalg.norm(scene.fingertips_world() - predicted, axis=1)
    scene.close()
    assert error.max() < 1e-3, error


@pytest.mark.parametrize("simulator", simulators())
def test_gripper_on_the_ur5_runs_trials_and_lifts(simulator, tmp_path, registry):
    from egbench.config.suite import expand, load_suite
    from egbench.results.workers import WorkerContext

    path = write_suite(
        tmp_path / "s.yaml",
        seed=0,
        simulators=[simulator],
        grippers=[{"name": "parallel_jaw", "arm": "ur5"}],
        object_sets=[{"name": "primitives", "count": 3, "include": ["cylinder_*", "sphere_*"]}],
        trials_per_object=1,
    )
    specs = expand(load_suite(path), registry)
    assert {s.arm for s in specs} == {"ur5"}
    context = WorkerContext(registry)
    results = [context.run(s, None, record=False) for s in specs]
    context.close()
    # Round primitives in reach of the UR5: the arm follows the wrist, the jaw closes on and lifts each one with both
    # fingers (measured: all three in every backend, lifted 9.5-10 cm of the 10 cm lift).
    assert [r.failure for r in results] == [None] * len(results), [(r.failure, r.details) for r in results]
    for r in results:
        assert r.details["object_lift_m"] >= 0.05 and r.details["fingers_at_end"] == 2, r.details


def test_unknown_arm_is_named(tmp_path, registry):
    from egbench.config.suite import expand, load_suite
    from egbench.errors import ConfigError

    path = write_suite(tmp_path / "s.yaml", grippers=[{"name": "parallel_jaw", "arm": "ur10"}])
    with pytest.raises(ConfigError, match=r"grippers.0.arm: unknown arm 'ur10'; known: ur5"):
        expand(load_suite(path), registry)
