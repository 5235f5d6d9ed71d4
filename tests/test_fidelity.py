"""Execution fidelity (issue 11), with real simulators: a known good grasp lifts in every backend, a known bad one
does not, closing stops on contact and squeezes with the set force, GQS does not depend on the view, and
``efficientgrasp-v1`` still dumps (and so hashes) as before."""

import dataclasses
import functools

import numpy as np
import pytest
from conftest import simulators

from egbench.backend.conformance import conformance_objects, resting_pose
from egbench.config.presets import ProtocolSettings, resolve_protocol
from egbench.geometry import apply, make_transform
from egbench.grasp.metrics import gqs, object_frame
from egbench.grasp.pointcloud import sample_surface
from egbench.interfaces import ContactSet, ObjectCloud
from egbench.trial.execute import execute
from egbench.trial.judge import judge
from egbench.trial.observe import settle
from egbench.trial.trace import Trace

SIMULATORS = simulators()
V2 = "efficientgrasp-v2"


@functools.cache
def _gripper(name: str):
    from egbench.hands.folders import resolve_gripper
    from egbench.registry import Registry

    return resolve_gripper(Registry.default(), name)


def _scene(simulator: str, gripper, settings: ProtocolSettings):
    from egbench.registry import Registry

    cls = Registry.default().get("simulators", simulator)
    return cls(cls.Config()).make_scene(gripper, settings.camera.model_dump())


def _sphere(size: float = 0.06):
    from egbench.objects.primitives import PrimitiveObjectSet, PrimitivesConfig

    config = PrimitivesConfig(count=1, shapes=["sphere"], min_size=size, max_size=size)
    return PrimitiveObjectSet(config, seed=0).load("sphere_000")


def _planned(scene, gripper, asset, points_object, normals_object, settings):
    """The object resting upright at the placement centre, the contacts (object frame) planned by the analytic IK
    against the object's whole surface."""
    from egbench_analytic.solver import AnalyticConfig, AnalyticIKSolver

    scene.load_object(asset.with_protocol_mass(settings.object_mass))
    scene.place_object(resting_pose(asset))
    settle(scene, settings)
    T = scene.object_pose()
    points, normals = sample_surface(asset.vertices, asset.faces, 2048, np.random.default_rng(0))
    cloud = ObjectCloud(apply(T, points), normals @ T[:3, :3].T)
    contacts = ContactSet(apply(T, np.asarray(points_object, float)), np.asarray(normals_object) @ T[:3, :3].T, 1.0)
    return AnalyticIKSolver(AnalyticConfig(rigid_candidates=True)).solve(gripper, contacts, cloud)


def _trial(simulator, gripper_name, asset, points_object, normals_object, preset=V2):
    settings = resolve_protocol(preset)
    gripper = _gripper(gripper_name)
    scene = _scene(simulator, gripper, settings)
    try:
        plan = _planned(scene, gripper, asset, points_object, normals_object, settings)
        if not plan.reachable:
            return "ik_unreachable", None
        outcome = execute(scene, gripper, asset, plan, settings, Trace(scene, asset, None))
        return judge(outcome, gripper, settings), outcome
    finally:
        scene.close()


def _box_faces(box, sides: tuple[float, float], x: tuple[float, float] = (0.0, 0.0)):
    """Contacts on the box's ±y faces at mid-height (sides: the sign of y per contact), outward normals."""
    half = box.extents / 2
    points = [[xi, s * half[1], 0.0] for s, xi in zip(sides, x, strict=True)]
    return points, [[0.0, s, 0.0] for s in sides]


def _tripod(radius: float, latitude_deg: float = 0.0):
    lat, yaw = np.deg2rad(latitude_deg), np.deg2rad([90.0, 210.0, 330.0])
    normals = np.stack([np.cos(lat) * np.cos(yaw), np.cos(lat) * np.sin(yaw), np.full(3, np.sin(lat))], axis=1)
    return radius * normals, normals


# --- known good and bad grasps ------------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("simulator", SIMULATORS)
def test_a_parallel_jaw_on_opposite_faces_of_a_box_lifts(simulator):
    box, _ = conformance_objects()
    failure, outcome = _trial(simulator, "parallel_jaw", box, *_box_faces(box, (-1.0, 1.0)))
    assert failure is None, (failure, outcome)
    assert outcome.object_lift_m > 0.09


@pytest.mark.slow
@pytest.mark.parametrize("simulator", SIMULATORS)
def test_a_three_finger_tripod_on_a_sphere_lifts(simulator):
    sphere = _sphere()
    failure, outcome = _trial(simulator, "barrett_bh8_280", sphere, *_tripod(sphere.extents[0] / 2))
    assert failure is None, (failure, outcome)
    assert outcome.object_lift_m > 0.09


@pytest.mark.mujoco
def test_contacts_on_one_face_are_not_lifted():
    """Both contacts on the box's +y face: no pad can push either into the box, so the protocol does not execute
    it (the IK refuses it under the one acceptance rule); with the labels' rule it is not a positive either."""
    box, _ = conformance_objects()
    failure, outcome = _trial("mujoco", "parallel_jaw", box, *_box_faces(box, (1.0, 1.0), x=(-0.012, 0.012)))
    assert failure == "ik_unreachable" and outcome is None


@pytest.mark.mujoco
def test_a_finger_already_pressing_when_the_approach_ends_is_read_and_the_grasp_fails():
    """The tripod on a sphere ends its approach with no finger touching; the same plan with every finger planned
    0.9 rad more closed than its contact needs is opened for the approach into the sphere, so each finger presses on
    it before closing (the mechanism behind most `slipped` trials of the completion runs, docs/backends.md), the
    outcome says so, and the grasp fails. The recording's explanation names the pressing fingers."""
    from egbench.results.recording.story import _met_on_approach

    sphere = _sphere()
    settings = resolve_protocol(V2)
    gripper = _gripper("barrett_bh8_280")
    scene = _scene("mujoco", gripper, settings)
    try:
        plan = _planned(scene, gripper, sphere, *_tripod(sphere.extents[0] / 2), settings)
        good = execute(scene, gripper, sphere, plan, settings, Trace(scene, sphere, None))
        closed = dataclasses.replace(plan, actuators=plan.actuators + np.array([0.0, 0.9, 0.9, 0.9]))
        scene.place_object(resting_pose(sphere))
        settle(scene, settings)
        pressed = execute(scene, gripper, sphere, closed, settings, Trace(scene, sphere, None))
    finally:
        scene.close()
    assert judge(good, gripper, settings) is None
    assert good.approach_force_n is not None and np.all(good.approach_force_n == 0.0)
    assert pressed.approach_force_n is not None and np.all(pressed.approach_force_n >= 50.0), pressed.approach_force_n
    assert judge(pressed, gripper, settings) is not None
    line = _met_on_approach({"approach_force_n": pressed.approach_force_n.tolist()})
    assert "finger 1" in line and "finger 3" in line
    assert _met_on_approach({"approach_force_n": good.approach_force_n.tolist()}) == ""


# --- closing ------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("simulator", SIMULATORS)
def test_closing_stops_on_contact_and_squeezes_with_the_set_force(simulator):
    """The parallel jaw planned 8 mm wide of a 5 cm box (each pad 4 mm short of its face, as an IK error would
    leave it): closing until contact still reaches the faces, stops there, and presses with the actuator's
    grip_force (6 N of a 15 N limit), not with the limit."""
    from egbench.hands.gripper import Gripper
    from egbench.trial.execute import _close_until_contact, _ramp, _Watch

    base = _gripper("parallel_jaw")
    grip = 6.0
    spec = base.spec.model_copy(update={"actuators": [base.spec.actuators[0].model_copy(update={"grip_force": grip})]})
    gripper = Gripper(base.folder, spec)
    box, _ = conformance_objects()
    settings = resolve_protocol(V2)
    scene = _scene(simulator, gripper, settings)
    try:
        half = box.extents[1] / 2
        plan = _planned(
            scene, gripper, box, [[0, -half - 0.004, 0], [0, half + 0.004, 0]], [[0, -1, 0], [0, 1, 0]], settings
        )
        assert plan.reachable
        a_open = gripper.pregrasp_actuators(plan.actuators)
        scene.set_gripper(plan.T_palm_world, a_open)
        watch = _Watch(scene, gripper.n_fingers)
        target = _close_until_contact(scene, gripper, plan, a_open, settings, Trace(scene, box, None), watch)
        _ramp(scene, 0.5, settings, None, None, Trace(scene, box, None), "squeeze", (plan.T_palm_world, target))
        contacts = scene.finger_contacts()
        T = scene.object_pose()
        tips_object = apply(np.linalg.inv(T), scene.fingertips_world())
    finally:
        scene.close()
    assert np.all(~np.isnan(watch.first_touch[:, 0])), "both fingers touched while closing"
    # The target stopped where the pads met the faces (4 mm past the plan) plus the grip offset, not at the end of
    # the travel (half the stroke past the plan).
    assert target[0] == pytest.approx(plan.actuators[0] + 0.004 + grip / spec.actuators[0].kp, abs=1.5e-3)
    assert np.all(contacts.separation_m < 1e-3), contacts
    assert np.abs(np.abs(tips_object[:, 1]) - half).max() < 2e-3, "each pad rests on its face"
    assert np.all(np.abs(contacts.normal_force_n - grip) < 0.35 * grip), contacts.normal_force_n


# --- scores -------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("about", ["mesh_mean", "centre_of_mass"])
def test_gqs_of_a_set_is_the_same_whatever_the_view(about, registry):
    from egbench.objects.selection import open_object_set

    duck = open_object_set(registry, "pybullet_data", {"include": ["duck"]}, 0).load("duck")
    rng = np.random.default_rng(0)
    points, normals = sample_surface(duck.vertices, duck.faces, 64, rng)
    sets = rng.choice(len(points), size=(32, 3))
    scores = []
    for seed in range(3):
        from scipy.spatial.transform import Rotation

        T = make_transform(Rotation.random(random_state=seed).as_matrix(), rng.uniform(-0.3, 0.3, 3))
        centre, scale = object_frame(apply(T, duck.vertices), T, about)
        if about == "centre_of_mass":
            np.testing.assert_allclose(centre, T[:3, 3])
        p, n = apply(T, points)[sets], (normals @ T[:3, :3].T)[sets]
        scores.append(gqs(p, n, centre, scale))
    np.testing.assert_allclose(scores[1], scores[0], atol=1e-9)
    np.testing.assert_allclose(scores[2], scores[0], atol=1e-9)
    mean_centre, _ = object_frame(duck.vertices, np.eye(4), "mesh_mean")
    assert np.linalg.norm(mean_centre) > 5e-3, "the duck's vertex mean is off its centre of mass"


# --- versions -----------------------------------------------------------------------------------------------------
def test_v1_dumps_as_before_and_v2_names_its_changes():
    from egbench.grasp.planning import PlanSettings

    v1 = resolve_protocol("efficientgrasp-v1").model_dump(mode="json")
    assert not set(ProtocolSettings.ADDED) & set(v1), "v1 trials keep their spec and so their ids"
    assert "rigid_candidates" not in PlanSettings().model_dump()
    v2 = resolve_protocol(V2)
    assert (v2.closing, v2.collision_rule, v2.executed_set, v2.gqs_centre, v2.object_mass, v2.ik_error) == (
        "until_contact",
        "failed_and_pushed",
        "best_gqs",
        "centre_of_mass",
        "object_set",
        "first_touch",
    )
    assert ProtocolSettings.model_validate(v2.model_dump(mode="json")) == v2


def test_ycb_objects_carry_their_official_mass(shared_assets):
    from egbench.objects.ycb import YcbConfig, YcbObjectSet

    bleach = YcbObjectSet(YcbConfig(root=str(shared_assets / "ycb")), 0).load("021_bleach_cleanser")
    assert bleach.known_mass == pytest.approx(1.131)  # its URDF; the hull at 400 kg/m³ gives 0.42 kg
    assert bleach.mass < 0.6
    assert bleach.with_protocol_mass("object_set").mass == pytest.approx(1.131)
    assert bleach.with_protocol_mass("density") is bleach
    assert bleach.with_protocol_mass("object_set") is bleach.with_protocol_mass("object_set")  # one copy per asset
    assert dataclasses.replace(bleach, known_mass=None).with_protocol_mass("object_set").mass == bleach.mass
