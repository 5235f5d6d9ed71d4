"""Conformance checks a plugin author runs on their own backend (as Gymnasium's ``check_env``); the built-in
backends' tests run the same ones.

``check_backend(simulator, gripper)`` builds scenes from a ``Simulator`` plugin and runs every check; each check is
also a public function of its own. They use only the ``Scene`` protocol and the trial's judge
(``egbench.trial.judge.fingers_touching`` / ``unstable``), so a backend is held to exactly what a trial sees. A check
raises ``AssertionError`` with the measured numbers when the backend falls outside a tolerance, and returns the
measured numbers otherwise. The tolerances are keyword arguments; their defaults are what every built-in backend
(MuJoCo, PyBullet, SAPIEN) meets with every built-in gripper, with a margin.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Collection
from typing import Any, Literal

import numpy as np
from scipy.spatial.transform import Rotation

from egbench.backend.physics import RULE
from egbench.config.presets import ProtocolSettings
from egbench.geometry import (
    apply,
    axis_angle_matrices,
    interpolate_poses,
    invert,
    make_transform,
    min_jerk,
    pose_difference,
    rotation_between,
)
from egbench.hands.arm import Arm
from egbench.hands.gripper import LOOP_TOLERANCE, Gripper
from egbench.interfaces import Scene, Simulator
from egbench.objects.asset import ObjectAsset
from egbench.trial.execute import tell_palm_path
from egbench.trial.judge import fingers_touching, unstable

CONFORMANCE_GRIPPERS = ("parallel_jaw", "barrett_bh8_280", "ruth")  # open chain, couplings, a closed loop
INFO_KEYS = ("backend", "version", "timestep", "solver", "gripper_friction", "object_friction", "friction_rule")
P_FREE_WORLD = np.array([0.3, 0.2, 0.6])  # a floating wrist here is in free space, clear of table and object
P_ARM_FREE_WORLD = np.array([0.5, 0.05, 0.35])  # the same for a wrist on an arm, within reach of the UR5
P_OBJECT_WORLD = np.array([0.5, 0.0])  # where the test objects stand (x, y), as the protocol places them
BOX_SIZE_M = 0.05  # the test box: a cube from the ``primitives`` set, made heavy so that static friction
BOX_MASS_KG = 0.5  # (μ 0.64, about 3 N) holds it against a finger's push and the force stays on the finger
CYLINDER_SIZE_M = 0.06  # the test cylinder: diameter and height


# --- test objects and poses ------------------------------------------------------------------------------
def conformance_objects() -> tuple[ObjectAsset, ObjectAsset]:
    """The box and the cylinder the checks load: primitives of a fixed size (``egbench.objects.primitives``)."""
    from egbench.objects.primitives import PrimitiveObjectSet, PrimitivesConfig

    def one(shape: str, size: float) -> ObjectAsset:
        config = PrimitivesConfig(count=1, shapes=[shape], min_size=size, max_size=size)
        return PrimitiveObjectSet(config, seed=0).load(f"{shape}_000")

    return dataclasses.replace(one("box", BOX_SIZE_M), mass=BOX_MASS_KG), one("cylinder", CYLINDER_SIZE_M)


def resting_pose(asset: ObjectAsset) -> np.ndarray:
    """The asset upright on the table at the placement centre, its lowest point at z = 0."""
    return make_transform(np.eye(3), np.array([*P_OBJECT_WORLD, -asset.hull_vertices[:, 2].min()]))


def _reachable(arm: Arm | None, gripper: Gripper, T_palm_world: np.ndarray) -> bool:
    return arm is None or arm.reached(arm.ik(T_palm_world @ invert(gripper.T_palm_root)))


def free_space_poses(gripper: Gripper, n: int, rng: np.random.Generator, arm: Arm | None = None) -> list[np.ndarray]:
    """``n`` wrist poses in free space: random orientations for a floating wrist; for a wrist on ``arm``, the palm's
    approach axis down with a random turn about it, where the arm reaches."""
    if arm is None:
        return [make_transform(Rotation.random(random_state=rng).as_matrix(), P_FREE_WORLD) for _ in range(n)]
    R_down = rotation_between(gripper.approach_palm, np.array([0.0, 0.0, -1.0]))
    poses: list[np.ndarray] = []
    for _ in range(50 * n):
        yaw = axis_angle_matrices(np.array([0.0, 0.0, 1.0]), np.array([rng.uniform(-np.pi, np.pi)]))[0]
        T = make_transform(yaw @ R_down, P_ARM_FREE_WORLD)
        if _reachable(arm, gripper, T):
            poses.append(T)
        if len(poses) == n:
            return poses
    raise ValueError(f"{arm.name} reaches no palm-down pose of {gripper.name} at {P_ARM_FREE_WORLD} m")


def closing_path(gripper: Gripper, rng: np.random.Generator, ticks: int) -> np.ndarray:
    """Actuator targets (ticks, A) from the open hand to a seeded closed configuration (``closing_targets`` of a
    value in the middle half of each range), min-jerk in time; every configuration on the way closes its loops."""
    lo, hi = gripper.actuator_ranges.T
    s = min_jerk(np.arange(1, ticks + 1) / ticks)[:, None]
    for _ in range(100):
        target = gripper.closing_targets(lo + rng.uniform(0.25, 0.75, len(lo)) * (hi - lo))
        path = gripper.open_actuators + s * (target - gripper.open_actuators)
        if not gripper.spec.closed_loops or np.all(gripper.loop_gap(path[:: max(1, ticks // 10)]) < LOOP_TOLERANCE):
            return path
    raise ValueError(f"{gripper.name}: no closed configuration reachable from open without breaking a loop")


# --- geometry for the contact check (kinematic model only) -------------------------------------------------
def _shape_boxes(shapes: list[tuple], frames: dict[str, np.ndarray], T_frames: np.ndarray) -> list[tuple]:
    """(link, T_box, half extents) of a box around each URDF collision shape (``UrdfTree.collision_shapes``) of
    links at ``frames`` ({link: (1, 4, 4)}), all moved by ``T_frames``."""
    boxes = []
    for link, kind, size, T_shape_link, mesh_file in shapes:
        centre = np.zeros(3)
        if kind == "box":
            half = np.array(size) / 2
        elif kind == "sphere":
            half = np.full(3, size[0])
        elif kind == "cylinder":
            half = np.array([size[0], size[0], size[1] / 2])
        else:
            import trimesh

            bounds = trimesh.load(mesh_file, force="mesh").bounds * np.array(size or [1.0, 1.0, 1.0])
            centre, half = bounds.mean(axis=0), np.ptp(bounds, axis=0) / 2
        T = T_frames @ frames[link][0] @ T_shape_link @ make_transform(np.eye(3), centre)
        boxes.append((link, T, half))
    return boxes


def _table_and_object_clearance(boxes: list[tuple], T_aabb_world: np.ndarray, half: np.ndarray):
    """Per box: the height of its lowest point above the table and a lower bound on its distance to the object."""
    T_boxes = np.stack([T for _, T, _ in boxes])
    halves = np.stack([h for _, _, h in boxes])
    lowest = T_boxes[:, 2, 3] - np.einsum("kj,kj->k", halves, np.abs(T_boxes[:, 2, :3]))
    return lowest, _box_gaps(T_aabb_world, half, T_boxes, halves)


def _box_gaps(T_a: np.ndarray, half_a: np.ndarray, T_b: np.ndarray, half_b: np.ndarray) -> np.ndarray:
    """Lower bounds on the distances between one oriented box and K others, (K,) (< 0: they overlap about that
    much): the largest gap between their projections on the separating-axis candidates."""
    Ra, Rb = np.broadcast_to(T_a[:3, :3], T_b[:, :3, :3].shape), T_b[:, :3, :3]
    cross = np.cross(Ra.transpose(0, 2, 1)[:, :, None], Rb.transpose(0, 2, 1)[:, None, :]).reshape(-1, 9, 3)
    axes = np.concatenate([Ra.transpose(0, 2, 1), Rb.transpose(0, 2, 1), cross], axis=1)  # (K, 15, 3)
    norm = np.linalg.norm(axes, axis=2, keepdims=True)
    axes = np.where(norm > 1e-9, axes / np.maximum(norm, 1e-9), 0.0)  # parallel edges: no axis (gap -inf below)
    reach = np.abs(axes @ Ra) @ half_a + np.einsum("kaj,kj->ka", np.abs(axes @ Rb), half_b)
    gaps = np.abs(np.einsum("kaj,kj->ka", axes, T_b[:, :3, 3] - T_a[:3, 3])) - reach
    return np.where(norm[..., 0] > 1e-9, gaps, -np.inf).max(axis=1)


def press_pose(
    gripper: Gripper,
    asset: ObjectAsset,
    T_object_world: np.ndarray,
    finger: int,
    *,
    depth: float = 1e-3,
    clearance: float = 5e-3,
    arm: Arm | None = None,
) -> tuple[np.ndarray, float] | None:
    """A wrist pose for the open hand in which finger ``finger``'s pad presses ``depth`` into a face of the upright
    object (its top or a side) and every other part of the hand (and of ``arm``, which must reach the pose) stays at
    least ``clearance`` from the object and the table, by the kinematic model and boxes around the collision
    shapes. The pose with the most clearance, and that clearance; None where there is none."""
    actuators = gripper.open_actuators
    tips, normals = gripper.fingertip_frames_palm(actuators[None])
    p_tip_palm, n_pad_palm = tips[0, finger], normals[0, finger]
    frames = gripper.link_transforms(actuators[None])
    boxes = _shape_boxes(gripper.collision_shapes, frames, invert(gripper.T_palm_root))
    own = set(gripper.finger_links()[finger]) | {gripper.spec.fingers[finger].link}
    mine = np.array([link in own for link, _, _ in boxes])
    lo, hi = asset.hull_vertices.min(axis=0), asset.hull_vertices.max(axis=0)
    T_aabb_world = T_object_world @ make_transform(np.eye(3), (lo + hi) / 2)
    half = (hi - lo) / 2
    up = np.array([0.0, 0.0, 1.0])
    faces = [(d, h) for d in np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], float) for h in (0.0, 0.25)]
    candidates = []
    for d_world, height in [(-up, 0.0), *faces]:  # the top face's centre; a side's centre and a quarter up from it
        face_world = T_aabb_world[:3, 3] - d_world * (np.abs(d_world) @ half) + up * height * half[2]
        R0 = rotation_between(n_pad_palm, d_world)
        for R_roll in axis_angle_matrices(d_world, np.arange(8) * np.pi / 4):
            R = R_roll @ R0
            T = make_transform(R, face_world + depth * d_world - R @ p_tip_palm)
            lowest, gaps = _table_and_object_clearance([(k, T @ B, h) for k, B, h in boxes], T_aabb_world, half)
            worst = min(lowest.min(), gaps[~mine].min(initial=np.inf))  # above the table, clear of the object
            if worst >= clearance and np.all(gaps[mine] >= -depth - 1e-4):  # the finger no deeper than its pad
                candidates.append((float(worst), len(candidates), T))
    for worst, _, T in sorted(candidates, key=lambda c: (-c[0], c[1])):
        if arm is None:
            return T, worst
        q, *_ = result = arm.ik(T @ invert(gripper.T_palm_root))
        if not arm.reached(result):
            continue
        shapes = [shape for shape in arm.tree.collision_shapes if shape[0] != arm.tree.root_link]  # on the table
        lowest, gaps = _table_and_object_clearance(
            _shape_boxes(shapes, arm.tree.frames(q[None]), arm.spec.base.matrix()), T_aabb_world, half
        )
        if min(lowest.min(initial=np.inf), gaps.min(initial=np.inf)) >= clearance:
            return T, worst
    return None


def _palm_error(scene: Scene, gripper: Gripper, T_palm_world: np.ndarray) -> tuple[float, float]:
    """How far (m) and how much turned (degrees) the scene's palm is from a wrist pose."""
    T = scene.link_poses_world()[gripper.root_link] @ gripper.T_palm_root
    distance, angle = pose_difference(T, T_palm_world)
    return distance, float(np.degrees(angle))


# --- the checks --------------------------------------------------------------------------------------------
def check_scene_kinematics(
    scene: Scene,
    gripper: Gripper,
    poses: int = 3,
    seed: int = 0,
    tolerance: float = 1e-3,
    loop_tolerance: float = 1e-4,
    *,
    arm: Arm | None = None,
) -> dict[str, float]:
    """Teleports: the scene's fingertips agree with egbench's kinematic model for seeded random wrist poses and
    actuator values set with ``set_gripper`` and held for 0.3 s, and its closed loops stay closed."""
    rng = np.random.default_rng(seed)
    lo, hi = gripper.actuator_ranges.T
    worst_tip = worst_gap = 0.0
    for T in free_space_poses(gripper, poses, rng, arm):
        actuators = lo + rng.random(len(lo)) * (hi - lo)
        scene.set_gripper(T, actuators)
        scene.step(0.3)  # the drives and the wrist hold the pose
        predicted = apply(T, gripper.fingertips_palm(actuators[None])[0])
        error = np.linalg.norm(scene.fingertips_world() - predicted, axis=1).max()
        assert error < tolerance, (
            f"{gripper.name}: teleported to {actuators} and held 0.3 s, a fingertip is {error * 1000:.3f} mm from the "
            f"model (tolerance {tolerance * 1000} mm)"
        )
        gaps = gripper.loop_gaps_at(scene.link_poses_world())
        assert np.all(gaps < loop_tolerance), f"{gripper.name}: closed-loop gap {gaps} m at {actuators}"
        worst_tip, worst_gap = max(worst_tip, error), max(worst_gap, float(gaps.max(initial=0.0)))
    return {"fingertip_error_m": worst_tip, "loop_gap_m": worst_gap}


def check_servo_tracking(
    scene: Scene,
    gripper: Gripper,
    *,
    seed: int = 0,
    arm: Arm | None = None,
    tolerance: float = 1e-3,
    loop_tolerance: float = 1e-4,
    close_s: float = 0.5,
    hold_s: float = 0.3,
) -> dict[str, float]:
    """Through the servos: from the open hand (``set_gripper``), ``command`` the actuators tick by tick along a
    min-jerk path to a seeded closed configuration over ``close_s``, hold ``hold_s``; the fingertips end within
    ``tolerance`` of ``gripper.fingertips_palm`` at the final targets, every closed loop stays within
    ``loop_tolerance`` at every tick, and no finger touches the object (the test box, loaded and standing well
    away). Returns the final fingertip error, the largest loop gap and the largest lag behind the commanded path."""
    dt = ProtocolSettings().control_dt
    rng = np.random.default_rng(seed)
    box, _ = conformance_objects()
    scene.load_object(box)
    scene.place_object(resting_pose(box))
    (T,) = free_space_poses(gripper, 1, rng, arm)
    path = closing_path(gripper, rng, max(1, round(close_s / dt)))
    tips_palm = gripper.fingertips_palm(path)
    scene.set_gripper(T, gripper.open_actuators)
    worst_gap = lag = 0.0
    for actuators, tips in zip(path, tips_palm, strict=True):
        scene.command(T, actuators)
        scene.step(dt)
        lag = max(lag, float(np.linalg.norm(scene.fingertips_world() - apply(T, tips), axis=1).max()))
        gaps = gripper.loop_gaps_at(scene.link_poses_world())
        worst_gap = max(worst_gap, float(gaps.max(initial=0.0)))
        assert worst_gap < loop_tolerance, (
            f"{gripper.name}: closed-loop gap {gaps * 1000} mm at t = {scene.time:.3f} s while closing "
            f"(tolerance {loop_tolerance * 1000} mm)"
        )
    scene.step(hold_s)
    error = np.linalg.norm(scene.fingertips_world() - apply(T, tips_palm[-1]), axis=1)
    offset, turn = _palm_error(scene, gripper, T)
    assert error.max() < tolerance, (
        f"{gripper.name}: after closing to {path[-1]} through the servos and holding {hold_s} s the fingertips are "
        f"{np.round(error * 1000, 3)} mm from the model (tolerance {tolerance * 1000} mm); the palm is "
        f"{offset * 1000:.3f} mm and {turn:.3f}° from the commanded wrist pose"
    )
    gaps = gripper.loop_gaps_at(scene.link_poses_world())
    assert np.all(gaps < loop_tolerance), f"{gripper.name}: closed-loop gap {gaps * 1000} mm after the hold"
    touching = fingers_touching(scene)
    assert not touching.any(), f"{gripper.name}: fingers {np.flatnonzero(touching)} touch the object far away"
    assert not unstable(scene), f"{gripper.name}: the scene is unstable after closing in free space"
    return {
        "fingertip_error_m": float(error.max()),
        "loop_gap_m": worst_gap,
        "tracking_lag_m": lag,
        "palm_offset_m": offset,
        "palm_turn_deg": turn,
    }


def check_contact_reporting(
    scene: Scene,
    gripper: Gripper,
    *,
    arm: Arm | None = None,
    depth: float = 1e-3,
    gap: float = 3e-3,
    clearance: float = 4e-3,
    press_s: float = 0.1,
    settle_s: float = 0.1,
) -> dict[str, Any]:
    """One finger at a time, the open hand pushes that finger's pad onto the test box standing on the table: it is
    teleported (``set_gripper``) with the pad ``gap`` from a face, where no finger may touch, then the wrist is
    ``command``-ed along the pad normal tick by tick over ``press_s`` to ``depth`` past the face (the pose from
    ``press_pose``; every other part of the hand stays ``clearance`` from the box) and held there. By the end of
    the push, or within ``settle_s`` after it (a wrist on an arm lags its command), ``fingers_touching`` reports
    that finger with a positive ``finger_contacts().normal_force_n``; no other finger touches or has a force at any
    tick. Every finger that has such a pose is pressed; returns their normal forces (N) and separations (m)."""
    dt = ProtocolSettings().control_dt
    box, _ = conformance_objects()
    T_box = resting_pose(box)
    scene.load_object(box)
    normals_palm = gripper.fingertip_normals_palm(gripper.open_actuators[None])[0]
    pressed: dict[str, Any] = {"fingers": [], "normal_force_n": [], "separation_m": []}
    for finger in range(gripper.n_fingers):
        found = press_pose(gripper, box, T_box, finger, depth=depth, clearance=clearance + depth, arm=arm)
        if found is None:
            continue
        T_press = found[0]
        travel = (gap + depth) * (T_press[:3, :3] @ normals_palm[finger])
        scene.place_object(T_box)
        scene.set_gripper(make_transform(T_press[:3, :3], T_press[:3, 3] - travel), gripper.open_actuators)
        scene.step(dt)
        where = f"{gripper.name}: the open hand teleported with finger {finger}'s pad {gap * 1000} mm from a box"
        contacts = scene.finger_contacts()
        assert contacts.separation_m.shape == contacts.normal_force_n.shape == (gripper.n_fingers,), (
            f"{where}: FingerContacts arrays of shape {contacts.separation_m.shape}, {contacts.normal_force_n.shape}"
        )
        assert not fingers_touching(scene).any() and np.all(contacts.normal_force_n == 0), (
            f"{where}: separations {contacts.separation_m.tolist()} m, normal forces "
            f"{contacts.normal_force_n.tolist()} N (no finger touches)"
        )
        others = np.arange(gripper.n_fingers) != finger
        where = f"{gripper.name}: finger {finger} pushed {depth * 1000} mm past a box's face over {press_s} s"
        push, hold = max(1, round(press_s / dt)), round(settle_s / dt)
        for tick in range(1, push + hold + 1):
            s = min(tick / push, 1.0)
            scene.command(make_transform(T_press[:3, :3], T_press[:3, 3] - (1 - s) * travel), gripper.open_actuators)
            scene.step(dt)
            contacts, touching = scene.finger_contacts(), fingers_touching(scene)
            assert not touching[others].any() and np.all(contacts.normal_force_n[others] == 0), (
                f"{where}: at t = {tick * dt:.2f} s the other fingers' separations "
                f"{contacts.separation_m[others].tolist()} m, normal forces "
                f"{contacts.normal_force_n[others].tolist()} N (they are at least {clearance * 1000} mm from the box)"
            )
            if tick >= push and touching[finger] and contacts.normal_force_n[finger] > 0:
                break
        assert touching[finger] and contacts.normal_force_n[finger] > 0, (
            f"{where} and held {settle_s} s: separation {contacts.separation_m[finger]} m, normal force "
            f"{contacts.normal_force_n[finger]} N (touching: separation <= 1 mm; a positive force)"
        )
        assert not unstable(scene), f"{where}: the scene is unstable"
        pressed["fingers"].append(finger)
        pressed["normal_force_n"].append(float(contacts.normal_force_n[finger]))
        pressed["separation_m"].append(float(contacts.separation_m[finger]))
    assert pressed["fingers"], f"{gripper.name}: no finger of the open hand can press the test box alone"
    return pressed


def scripted_trial(scene: Scene, gripper: Gripper, asset: ObjectAsset, *, seed: int = 0, arm: Arm | None = None):
    """A short trial-like sequence: the object placed just above the table, settling; a finger pressing on it;
    the hand closing on it through the servos. Returns the fingertips and the object pose at the end."""
    dt = ProtocolSettings().control_dt
    rng = np.random.default_rng(seed)
    T_object = resting_pose(asset)
    scene.load_object(asset)
    tilt = Rotation.from_rotvec(rng.normal(0.0, 0.05, 3)).as_matrix()
    scene.place_object(make_transform(tilt, T_object[:3, 3] + np.array([0.0, 0.0, 0.005])))
    scene.step(0.2)
    poses = (press_pose(gripper, asset, T_object, k, arm=arm) for k in range(gripper.n_fingers))
    found = next(filter(None, poses), None)
    T = found[0] if found is not None else free_space_poses(gripper, 1, rng, arm)[0]
    scene.set_gripper(T, gripper.open_actuators)
    for actuators in closing_path(gripper, rng, 20):
        scene.command(T, actuators)
        scene.step(dt)
    scene.step(0.05)
    return scene.fingertips_world(), scene.object_pose()


def _fresh(simulator: Simulator, gripper: Gripper, camera: dict[str, Any] | None, arm: Arm | None) -> Scene:
    return simulator.make_scene(gripper, ProtocolSettings().camera.model_dump() if camera is None else camera, arm)


def _difference(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> float:
    return float(max(np.abs(a[0] - b[0]).max(), np.abs(a[1] - b[1]).max()))


def _with_scenes(simulator, gripper, camera, arm, n: int, body: Callable[[list[Scene]], Any]):
    scenes = []
    try:
        scenes = [_fresh(simulator, gripper, camera, arm) for _ in range(n)]
        return body(scenes)
    finally:
        for scene in scenes:
            scene.close()


def check_determinism(
    simulator: Simulator,
    gripper: Gripper,
    *,
    arm: Arm | None = None,
    camera: dict[str, Any] | None = None,
    seed: int = 0,
    tolerance: float = 1e-9,
) -> dict[str, float]:
    """The same calls (``scripted_trial`` with the test box) on two fresh scenes give the same fingertips and
    object pose, to ``tolerance`` (m, and rotation-matrix entries)."""
    box, _ = conformance_objects()
    a, b = _with_scenes(
        simulator, gripper, camera, arm, 2, lambda s: [scripted_trial(x, gripper, box, seed=seed, arm=arm) for x in s]
    )
    difference = _difference(a, b)
    assert difference <= tolerance, (
        f"{gripper.name}: two fresh scenes given the same calls differ by {difference:.3e} (tolerance {tolerance:.0e})"
    )
    return {"difference": difference}


def check_order_independence(
    simulator: Simulator,
    gripper: Gripper,
    *,
    arm: Arm | None = None,
    camera: dict[str, Any] | None = None,
    seed: int = 0,
    tolerance: float = 1e-9,
) -> dict[str, float]:
    """A trial's outcome does not depend on what the scene ran before: ``scripted_trial`` with the cylinder after
    one with the box, and again after that (the same asset reloaded), ends as the cylinder's in a fresh scene."""
    box, cylinder = conformance_objects()

    def run(scenes: list[Scene]):
        reused, fresh = scenes
        scripted_trial(reused, gripper, box, seed=seed, arm=arm)
        after_box = scripted_trial(reused, gripper, cylinder, seed=seed, arm=arm)
        again = scripted_trial(reused, gripper, cylinder, seed=seed, arm=arm)
        return after_box, again, scripted_trial(fresh, gripper, cylinder, seed=seed, arm=arm)

    after_box, again, alone = _with_scenes(simulator, gripper, camera, arm, 2, run)
    differences = {"after_other_object": _difference(after_box, alone), "after_same_object": _difference(again, alone)}
    assert max(differences.values()) <= tolerance, (
        f"{gripper.name}: the cylinder's trial ends differently from the same trial in a fresh scene: {differences} "
        f"(tolerance {tolerance:.0e})"
    )
    return differences


Hint = Literal["none", "right", "wrong poses", "wrong steps"]


def wrist_ramp(
    scene: Scene, gripper: Gripper, *, seed: int = 0, arm: Arm | None = None, hint: Hint = "none"
) -> tuple[np.ndarray, np.ndarray]:
    """The wrist moved between two free-space poses and back, tick by tick, the hand closing on the way: ``hint``
    says what ``expect_palm_path`` is told first: ``none`` nothing, ``right`` the poses the ticks command, ``wrong
    poses`` others, ``wrong steps`` the right poses with another time between them. Returns the fingertips and every
    link's pose at the end."""
    dt = ProtocolSettings().control_dt
    rng = np.random.default_rng(seed)
    T_a, T_b = free_space_poses(gripper, 2, rng, arm)
    actuators = closing_path(gripper, rng, 20)
    scene.set_gripper(T_a, gripper.open_actuators)
    s = min_jerk(np.arange(1, 21) / 20)
    for T_from, T_to in ((T_a, T_b), (T_b, T_a)):
        poses = interpolate_poses(T_from, T_to, s)
        if hint != "none":
            tell_palm_path(
                scene, poses[::-1] if hint == "wrong poses" else poses, 2 * dt if hint == "wrong steps" else dt
            )
        for T, a in zip(poses, actuators, strict=True):
            scene.command(T, a)
            scene.step(dt)
    return scene.fingertips_world(), np.stack(list(scene.link_poses_world().values()))


def check_path_hint(
    simulator: Simulator,
    gripper: Gripper,
    *,
    arm: Arm | None = None,
    camera: dict[str, Any] | None = None,
    seed: int = 0,
    tolerance: float = 0.0,
) -> dict[str, float]:
    """``expect_palm_path`` is a hint for speed only: ``wrist_ramp`` told the right poses, wrong ones or the wrong
    time between them ends where it ends told nothing, on fresh scenes, to ``tolerance`` (m; 0: to the bit)."""
    hints: tuple[Hint, ...] = ("none", "right", "wrong poses", "wrong steps")
    ends = _with_scenes(
        simulator,
        gripper,
        camera,
        arm,
        len(hints),
        lambda s: [wrist_ramp(x, gripper, seed=seed, arm=arm, hint=h) for x, h in zip(s, hints, strict=True)],
    )
    differences = {f"{hint} hint": _difference(end, ends[0]) for hint, end in zip(hints[1:], ends[1:], strict=True)}
    assert max(differences.values()) <= tolerance, (
        f"{gripper.name}: a wrist ramp told its poses in advance ends elsewhere than one told nothing: {differences} "
        f"(tolerance {tolerance:.0e})"
    )
    return differences


def check_info_and_clock(scene: Scene, gripper: Gripper, *, name: str | None = None) -> dict[str, Any]:
    """``info()`` is JSON with the shared keys (``INFO_KEYS``: backend, version, timestep, solver, gripper_friction,
    object_friction, friction_rule), names this backend (``name``, when given), the gripper's and the loaded
    object's friction and egbench's friction rule; ``steps`` advance by what ``step`` asks on that timestep (to the
    nearest step, a remainder carried to the next call) and ``time`` is steps × timestep."""
    box, _ = conformance_objects()
    scene.load_object(box)
    scene.place_object(resting_pose(box))
    info = scene.info()
    missing = [key for key in INFO_KEYS if key not in info]
    assert not missing, f"info() lacks {missing}: {info}"
    try:
        json.dumps(info)  # stored with every trial
    except TypeError as exc:
        raise AssertionError(f"info() is not JSON ({exc}): {info}") from None
    assert name is None or info["backend"] == name, f"info()['backend'] is {info['backend']!r}, not {name!r}"
    assert isinstance(info["version"], str) and info["version"], f"info()['version'] {info['version']!r}"
    assert isinstance(info["solver"], str) and info["solver"], f"info()['solver'] {info['solver']!r}"
    assert info["friction_rule"] == RULE, f"info()['friction_rule'] {info['friction_rule']!r}, not {RULE!r}"
    assert info["gripper_friction"] == gripper.spec.friction, f"info()['gripper_friction'] {info['gripper_friction']}"
    assert info["object_friction"] == box.friction, f"info()['object_friction'] {info['object_friction']}"
    dt = float(info["timestep"])
    assert 0 < dt <= 0.01, f"info()['timestep'] {dt} s"
    asked = (0.1, dt, 0.0125, 0.0125, 0.25, 3 * dt)  # 0.0125 s is no whole number of most timesteps
    t_start = scene.time
    for seconds in asked:
        t0, n0 = scene.time, scene.steps
        scene.step(seconds)
        taken = scene.steps - n0
        assert abs(taken - seconds / dt) <= 1 + 1e-9, f"step({seconds}) took {taken} steps of {dt} s"
        assert abs(scene.time - t0 - taken * dt) <= 1e-9, (
            f"step({seconds}) advanced time by {scene.time - t0} s in {taken} steps of {dt} s"
        )
    elapsed = scene.time - t_start
    assert abs(elapsed - sum(asked)) <= dt / 2 + 1e-9, (
        f"steps of {asked} s advanced time by {elapsed} s, not {sum(asked)} s (within half a step)"
    )
    return {"info": info}


def check_external_force(scene: Scene, *, tolerance: float = 0.1) -> dict[str, Any]:
    """The object physics the external-force protocols set (``Scene.set_object_load`` / ``set_object_dynamics``):
    the test box floating 0.3 m up with gravity off stays put; pushed by ``m·a`` (a = 0.5 m/s²) along +x for 0.4 s
    it moves ½·a·t² = 4 cm along x and nowhere else; with its mass doubled the same force moves it half as far;
    resting on the table with gravity on, a push of half its weight is held by friction 0.8 (μ with the table 0.64)
    and slides it with friction 0.4 (0.32). ``tolerance``: the share the distances may miss by."""
    box, _ = conformance_objects()
    accel, seconds = 0.5, 0.4
    expected = 0.5 * accel * seconds**2
    measured: dict[str, Any] = {}

    def floating() -> np.ndarray:
        scene.load_object(box)
        T = resting_pose(box)
        T[2, 3] += 0.3
        scene.place_object(T)
        return T

    T0 = floating()
    scene.set_object_load(np.zeros(3), gravity=False)
    scene.step(0.2)
    still = float(np.linalg.norm(scene.object_pose()[:3, 3] - T0[:3, 3]))
    assert still < 1e-3, f"gravity off: the floating box moved {still * 1000:.2f} mm in 0.2 s"
    for mass, want in ((box.mass, expected), (2 * box.mass, expected / 2)):
        T0 = floating()
        if mass != box.mass:
            scene.set_object_dynamics(mass=mass)
        scene.set_object_load(np.array([box.mass * accel, 0.0, 0.0]), gravity=False)
        scene.step(seconds)
        moved = scene.object_pose()[:3, 3] - T0[:3, 3]
        assert abs(moved[0] - want) <= tolerance * want and np.all(np.abs(moved[1:]) < 1e-3), (
            f"a {box.mass * accel:.3f} N push on {mass:.3f} kg for {seconds} s moved the box {moved * 1000} mm, "
            f"not {want * 1000:.1f} mm along x"
        )
        measured[f"moved_m_at_{mass:g}_kg"] = moved.tolist()
    for friction, slides in ((0.8, False), (0.4, True)):
        scene.load_object(box)
        scene.place_object(resting_pose(box))
        scene.step(0.2)
        x0 = scene.object_pose()[0, 3]
        scene.set_object_dynamics(friction=friction)
        scene.set_object_load(np.array([0.5 * box.mass * 9.81, 0.0, 0.0]))
        scene.step(0.3)
        slid = float(scene.object_pose()[0, 3] - x0)
        assert (slid > 0.01) == slides, (
            f"friction {friction}: a push of half the box's weight slid it {slid * 1000:.1f} mm "
            f"({'it should slide' if slides else 'friction should hold it'})"
        )
        measured[f"slid_m_at_friction_{friction:g}"] = slid
    return measured


CHECKS = (
    "info_and_clock",
    "kinematics",
    "servo_tracking",
    "contact_reporting",
    "external_force",
    "determinism",
    "order_independence",
    "path_hint",
)


def check_backend(
    simulator: Simulator,
    gripper: Gripper,
    *,
    arm: Arm | None = None,
    camera: dict[str, Any] | None = None,
    name: str | None = None,
    seed: int = 0,
    checks: Collection[str] = CHECKS,
    fingertip_tolerance: float = 1e-3,
    loop_tolerance: float = 1e-4,
    repeat_tolerance: float = 1e-9,
) -> dict[str, Any]:
    """The conformance checks (``checks``, by name; all of ``CHECKS`` unless given) on scenes that
    ``simulator.make_scene(gripper, camera, arm)`` builds. ``camera``: the protocol preset's camera unless given;
    ``name``: the name the backend is registered under, which ``info()['backend']`` must be. ``fingertip_tolerance``
    and ``loop_tolerance`` apply to the teleport and the servo checks, ``repeat_tolerance`` to determinism and
    order independence (``path_hint`` asks for the same numbers to the bit). Raises AssertionError with the numbers
    at the first failure; returns each check's measurements by check name."""
    unknown = sorted(set(checks) - set(CHECKS))
    if unknown:
        raise ValueError(f"unknown conformance checks {unknown}; known: {list(CHECKS)}")
    tolerances = {"tolerance": fingertip_tolerance, "loop_tolerance": loop_tolerance}
    on_one_scene: dict[str, Callable[[Scene], Any]] = {
        "info_and_clock": lambda scene: check_info_and_clock(scene, gripper, name=name),
        "kinematics": lambda scene: check_scene_kinematics(scene, gripper, seed=seed, arm=arm, **tolerances),
        "servo_tracking": lambda scene: check_servo_tracking(scene, gripper, seed=seed, arm=arm, **tolerances),
        "contact_reporting": lambda scene: check_contact_reporting(scene, gripper, arm=arm),
        "external_force": lambda scene: check_external_force(scene),
    }
    common = {"arm": arm, "camera": camera, "seed": seed, "tolerance": repeat_tolerance}
    on_fresh_scenes: dict[str, Callable[[], Any]] = {
        "determinism": lambda: check_determinism(simulator, gripper, **common),
        "order_independence": lambda: check_order_independence(simulator, gripper, **common),
        "path_hint": lambda: check_path_hint(simulator, gripper, arm=arm, camera=camera, seed=seed),  # to the bit
    }
    results: dict[str, Any] = {}
    if any(check in on_one_scene for check in checks):
        scene = _fresh(simulator, gripper, camera, arm)
        try:
            for check, run in on_one_scene.items():
                if check in checks:
                    results[check] = run(scene)
        finally:
            scene.close()
    for check, run in on_fresh_scenes.items():
        if check in checks:
            results[check] = run()
    return results
