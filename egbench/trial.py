"""The trial protocol (DESIGN §4), written once for every backend.

settle → observe → propose → IK → execute (pre-grasp, approach, close, lift, hold) → judge.
"""

from __future__ import annotations

import time
from contextlib import contextmanager
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from egbench.arm import Arm
from egbench.geometry import apply, interpolate_poses, invert, make_transform, min_jerk
from egbench.gripper import Gripper
from egbench.metrics import cloud_frame, gqs
from egbench.pointcloud import estimate_normals, farthest_point_sampling
from egbench.protocol import ProtocolSettings
from egbench.protocols import ContactGenerator, IKSolver, Scene
from egbench.seeding import derive_seed
from egbench.types import (
    ContactSet,
    ExecutionOutcome,
    FailureReason,
    GraspPlan,
    ObjectAsset,
    ObjectCloud,
    TrialSpec,
)


@contextmanager
def _timed(timings: dict[str, float], phase: str):
    start = time.perf_counter()
    try:
        yield
    finally:
        timings[phase] = timings.get(phase, 0.0) + time.perf_counter() - start


def random_object_pose(asset: ObjectAsset, settings: ProtocolSettings, rng: np.random.Generator) -> np.ndarray:
    """A seeded pose above the placement area, its lowest point ``drop_height`` above the table."""
    if settings.random_orientation and settings.stable_rest:
        rest, probabilities = asset.stable_rest_poses
        yaw = Rotation.from_euler("z", rng.uniform(0, 2 * np.pi)).as_matrix()
        R = yaw @ rest[rng.choice(len(rest), p=probabilities)]
    elif settings.random_orientation:
        R = Rotation.random(random_state=rng).as_matrix()
    else:
        R = np.eye(3)
    radius = settings.placement_radius * np.sqrt(rng.random())
    angle = rng.uniform(0, 2 * np.pi)
    cx, cy = settings.placement_centre
    lowest = float((asset.vertices @ R.T)[:, 2].min())
    position = np.array([cx + radius * np.cos(angle), cy + radius * np.sin(angle), settings.drop_height - lowest])
    return make_transform(R, position)


def lowest_point(asset: ObjectAsset, T_object_world: np.ndarray) -> float:
    """Height of the object's lowest point above the table (its convex hull's lowest vertex)."""
    return float((asset.hull_vertices @ T_object_world[2, :3]).min() + T_object_world[2, 3])


def settle(scene: Scene, settings: ProtocolSettings) -> None:
    elapsed = 0.0
    while elapsed < settings.settle_max_s:
        scene.step(0.1)
        elapsed += 0.1
        if elapsed >= 0.3 and scene.object_speed() < settings.settle_speed:
            break


def observe(scene: Scene, settings: ProtocolSettings, rng: np.random.Generator) -> ObjectCloud:
    """Segmented depth points → normals (PCA, towards the camera) → farthest point sampling."""
    points, camera = scene.observe_points()
    if len(points) > 4 * settings.cloud_points:
        points = points[rng.choice(len(points), 4 * settings.cloud_points, replace=False)]
    if len(points) < 16:
        return ObjectCloud(points=np.zeros((0, 3)), normals=np.zeros((0, 3)))
    keep = farthest_point_sampling(points, settings.cloud_points, rng)
    normals = estimate_normals(points, k=16, viewpoint=camera, at=keep)
    return ObjectCloud(points=points[keep], normals=normals)


class Trace:
    """Frames of the scene at ``record_dt`` for the recorder (empty when recording is off)."""

    def __init__(self, scene: Scene, asset: ObjectAsset, period: float | None):
        self.scene, self.asset, self.period = scene, asset, period
        self.frames: list[dict[str, Any]] = []
        self._next = 0.0

    def maybe_record(self, phase: str) -> None:
        if self.period is None or self.scene.time + 1e-9 < self._next:
            return
        self._next = self.scene.time + self.period
        T_obj = self.scene.object_pose()
        self.frames.append(
            {
                "t": self.scene.time,
                "phase": phase,
                "links": self.scene.link_poses_world(),
                "object": T_obj,
                "object_height": lowest_point(self.asset, T_obj),
                "fingers_touching": int(self.scene.fingers_touching_object().sum()),
                "tips": self.scene.fingertips_world(),
            }
        )


def _ramp(
    scene: Scene,
    duration: float,
    settings: ProtocolSettings,
    poses: np.ndarray | None,
    actuators: np.ndarray | None,
    trace: Trace,
    phase: str,
    fixed: tuple[np.ndarray, np.ndarray],
) -> None:
    """Command wrist poses (K, 4, 4) and actuator targets (K, A) tick by tick over ``duration`` seconds.

    ``None`` for either keeps ``fixed``'s value. A segment where nothing changes is one command and one step
    per recorded frame.
    """
    ticks = max(1, round(duration / settings.control_dt))
    if poses is None and actuators is None:
        scene.command(*fixed)
        chunk = trace.period if trace.period is not None else duration
        elapsed = 0.0
        while elapsed < duration - 1e-9:
            dt = min(chunk, duration - elapsed)
            scene.step(dt)
            elapsed += dt
            trace.maybe_record(phase)
        return
    for k in range(ticks):
        scene.command(fixed[0] if poses is None else poses[k], fixed[1] if actuators is None else actuators[k])
        scene.step(settings.control_dt)
        trace.maybe_record(phase)


def _fractions(duration: float, settings: ProtocolSettings) -> np.ndarray:
    ticks = max(1, round(duration / settings.control_dt))
    return min_jerk(np.arange(1, ticks + 1) / ticks)


def execute(
    scene: Scene, gripper: Gripper, asset: ObjectAsset, plan: GraspPlan, settings: ProtocolSettings, trace: Trace
) -> ExecutionOutcome:
    """Pre-grasp → approach along the plan's approach axis → close a little past the plan → lift → hold."""
    T_pre, T_grasp, T_lifted = wrist_path(plan, settings)
    a_open = gripper.pregrasp_actuators(plan.actuators)
    a_close = gripper.closing_targets(plan.actuators)
    start_steps = scene.steps

    scene.set_gripper(T_pre, a_open)
    T_obj0 = scene.object_pose()
    trace.maybe_record("pregrasp")
    approach = interpolate_poses(T_pre, T_grasp, _fractions(settings.approach_s, settings))
    _ramp(scene, settings.approach_s, settings, approach, None, trace, "approach", (T_grasp, a_open))
    displacement = float(np.linalg.norm(scene.object_pose()[:3, 3] - T_obj0[:3, 3]))
    closing = a_open + _fractions(settings.close_s, settings)[:, None] * (a_close - a_open)
    _ramp(scene, settings.close_s, settings, None, closing, trace, "close", (T_grasp, a_close))
    _ramp(scene, settings.squeeze_s, settings, None, None, trace, "squeeze", (T_grasp, a_close))
    touching_after_close = int(scene.fingers_touching_object().sum())
    unstable = scene.is_unstable()
    achieved = scene.fingertips_world()
    if not unstable:
        lift = interpolate_poses(T_grasp, T_lifted, _fractions(settings.lift_s, settings))
        _ramp(scene, settings.lift_s, settings, lift, None, trace, "lift", (T_lifted, a_close))
        _ramp(scene, settings.hold_s, settings, None, None, trace, "hold", (T_lifted, a_close))
        unstable = scene.is_unstable()
    return ExecutionOutcome(
        object_displacement_on_approach_m=displacement,
        fingers_in_contact_after_close=touching_after_close,
        fingers_in_contact_at_end=int(scene.fingers_touching_object().sum()),
        object_lift_m=lowest_point(asset, scene.object_pose()),
        unstable=unstable,
        achieved_tips_world=achieved,
        sim_steps=scene.steps - start_steps,
    )


def judge(outcome: ExecutionOutcome, gripper: Gripper, settings: ProtocolSettings) -> str | None:
    """None for success, else one reason from the closed set."""
    need = min(settings.min_fingers, gripper.n_fingers)
    if outcome.unstable:
        return FailureReason.SIM_UNSTABLE
    if outcome.object_displacement_on_approach_m > settings.approach_displacement_limit:
        return FailureReason.COLLISION_ON_APPROACH
    if outcome.fingers_in_contact_after_close < need:
        return FailureReason.NO_CONTACT
    if outcome.object_lift_m < settings.success_height or outcome.fingers_in_contact_at_end < need:
        return FailureReason.SLIPPED
    return None


def wrist_path(plan: GraspPlan, settings: ProtocolSettings) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pre-grasp, grasp and lifted palm poses of a plan."""
    T_grasp = plan.T_palm_world
    T_pre = T_grasp.copy()
    T_pre[:3, 3] -= plan.approach_world * settings.pregrasp_distance
    T_lifted = T_grasp.copy()
    T_lifted[2, 3] += settings.lift_height
    return T_pre, T_grasp, T_lifted


def arm_reaches(arm: Arm | None, gripper: Gripper, plan: GraspPlan, settings: ProtocolSettings) -> bool:
    """Whether the arm can follow the wrist from pre-grasp through the approach and the lift (always, when
    floating). Each pose is solved from the last, as the scene does while executing."""
    if arm is None:
        return True
    T_pre, T_grasp, T_lifted = wrist_path(plan, settings)
    fractions = np.linspace(0.0, 1.0, 5)
    path = [*interpolate_poses(T_pre, T_grasp, fractions), *interpolate_poses(T_grasp, T_lifted, fractions[1:])]
    T_root_palm = invert(gripper.T_palm_root)
    q = None
    for T in path:
        result = arm.ik(T @ T_root_palm, seeds=None if q is None else [q])
        if not arm.reached(result):
            return False
        q = result[0]
    return True


def plan_grasp(
    sets: list[ContactSet],
    gripper: Gripper,
    ik: IKSolver,
    cloud: ObjectCloud,
    settings: ProtocolSettings,
    arm: Arm | None = None,
) -> tuple[ContactSet, GraspPlan, bool]:
    """The first plan among the best-ranked sets that the hand and the arm reach; else the plan with the smallest
    residual. The flag says whether the arm reaches the returned plan."""
    tried = []
    for contact_set in sets[: settings.ik_attempts]:
        plan = ik.solve(gripper, contact_set, cloud)
        if plan.reachable:
            if arm_reaches(arm, gripper, plan, settings):
                return contact_set, plan, True
            tried.append((float(plan.residual_per_finger.max()), contact_set, plan))
        else:
            tried.append((float(plan.residual_per_finger.max()) + 1.0, contact_set, plan))  # hand misses: last
    _, contact_set, plan = min(tried, key=lambda t: t[0])
    return contact_set, plan, False


def settle_and_observe(
    scene: Scene, asset: ObjectAsset, settings: ProtocolSettings, seed: int, timings: dict[str, float] | None = None
) -> tuple[ObjectCloud, np.ndarray]:
    """A trial's view for a seed: the seeded drop pose, settling, the observed cloud and the settled object pose.

    Datasets render their views through this too, so a stored view and a trial with the same seed see the same cloud.
    """
    timings = {} if timings is None else timings
    scene_rng = np.random.default_rng(seed)
    with _timed(timings, "settle"):
        scene.load_object(asset)
        scene.place_object(random_object_pose(asset, settings, scene_rng))
        settle(scene, settings)
    with _timed(timings, "observe"):
        cloud = observe(scene, settings, scene_rng)
        T_object_world = scene.object_pose()
    return cloud, T_object_world


def run_trial(
    spec: TrialSpec,
    scene: Scene,
    gripper: Gripper,
    asset: ObjectAsset,
    generator: ContactGenerator,
    ik: IKSolver,
    settings: ProtocolSettings,
    record: bool,
    arm: Arm | None = None,
) -> dict[str, Any]:
    """Run one trial; returns the judged result fields plus what the recorder needs."""
    timings: dict[str, float] = {}
    plugin_rng = np.random.default_rng(derive_seed(spec.seed, spec.gripper, spec.generator, spec.ik_solver))
    trace = Trace(scene, asset, settings.record_dt if record else None)
    out: dict[str, Any] = {"timings_s": timings, "trace": trace, "sets": [], "cloud": None, "plan": None}

    cloud, T_object_world = settle_and_observe(scene, asset, settings, spec.seed, timings)
    out["cloud"] = cloud
    if len(cloud.points) == 0:
        return {**out, "failure": FailureReason.GENERATOR_EMPTY, "detail": "object not visible to the camera"}
    with _timed(timings, "propose"):
        sets = generator.propose(cloud, gripper, plugin_rng)
    out["sets"] = sets
    if not sets:
        return {**out, "failure": FailureReason.GENERATOR_EMPTY}
    with _timed(timings, "ik"):
        contact_set, plan, arm_ok = plan_grasp(sets, gripper, ik, cloud, settings, arm)
    # GQS in the object's true frame (centre and radius of the mesh), not the partial cloud's: the same contacts
    # score the same from any view.
    centre, scale = cloud_frame(apply(T_object_world, asset.vertices))
    set_gqs = float(gqs(contact_set.points[None], contact_set.normals[None], centre, scale)[0])
    out.update(executed=contact_set, plan=plan, proposed_gqs=set_gqs, generator_score=contact_set.score)
    out["ik_residual_mm"] = float(plan.residual_per_finger.mean() * 1000)
    if not plan.reachable:
        return {**out, "failure": FailureReason.IK_UNREACHABLE, "detail": "the hand cannot reach the contacts"}
    if not arm_ok:
        return {**out, "failure": FailureReason.IK_UNREACHABLE, "detail": f"the {arm.name} cannot reach the wrist"}
    out["gqs"] = set_gqs  # the GQS of executed sets only, as the paper reports it
    with _timed(timings, "execute"):
        outcome = execute(scene, gripper, asset, plan, settings, trace)
    out["outcome"] = outcome
    out["ik_error_mm"] = float(np.linalg.norm(outcome.achieved_tips_world - plan.targets_world, axis=1).mean() * 1000)
    return {**out, "failure": judge(outcome, gripper, settings)}
