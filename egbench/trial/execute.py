"""Executing a plan: pre-grasp, then the protocol's phases (approach, close, squeeze, lift, hold, external-force test)
commanded tick by tick, composed from ``PHASES``."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from egbench.backend.physics import object_friction_for
from egbench.config.presets import ProtocolSettings
from egbench.geometry import interpolate_poses, min_jerk, pose_difference
from egbench.hands.gripper import Gripper
from egbench.interfaces import GraspPlan, Scene
from egbench.objects.asset import ObjectAsset
from egbench.trial.judge import fingers_touching, unstable
from egbench.trial.placement import lowest_point
from egbench.trial.plan import wrist_path
from egbench.trial.trace import Trace
from egbench.trial.types import ExecutionOutcome


def _ramp(
    scene: Scene,
    duration: float,
    settings: ProtocolSettings,
    poses: np.ndarray | None,
    actuators: np.ndarray | None,
    trace: Trace,
    phase: str,
    fixed: tuple[np.ndarray, np.ndarray],
    each_tick: Callable[[], object] | None = None,
) -> None:
    """Command wrist poses (K, 4, 4) and actuator targets (K, A) tick by tick over ``duration`` seconds.

    ``None`` for either keeps ``fixed``'s value. A segment where nothing changes is one command and one step
    per recorded frame. ``each_tick`` runs after every control tick (a read of the scene).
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
    if poses is not None:
        tell_palm_path(scene, poses[:ticks], settings.control_dt)
    for k in range(ticks):
        scene.command(fixed[0] if poses is None else poses[k], fixed[1] if actuators is None else actuators[k])
        scene.step(settings.control_dt)
        trace.maybe_record(phase)
        if each_tick is not None:
            each_tick()


def tell_palm_path(scene: Scene, T_palm_world: np.ndarray, seconds: float) -> None:
    """``scene.expect_palm_path`` where the scene has it: a hint for speed, so a third-party scene may leave it out."""
    expect = getattr(scene, "expect_palm_path", None)
    if expect is not None:
        expect(T_palm_world, seconds)


def _fractions(duration: float, settings: ProtocolSettings) -> np.ndarray:
    ticks = max(1, round(duration / settings.control_dt))
    return min_jerk(np.arange(1, ticks + 1) / ticks)


class _Watch:
    """What the protocol reads while a phase runs, tick by tick (reads only: the physics is the same with or
    without it): the object's largest displacement during the approach and where each finger first touched."""

    def __init__(self, scene: Scene, n_fingers: int):
        self.scene = scene
        self.T_obj0 = scene.object_pose()
        self.displacement = 0.0
        self.first_touch = np.full((n_fingers, 3), np.nan)

    def approach(self) -> None:
        moved = float(np.linalg.norm(self.scene.object_pose()[:3, 3] - self.T_obj0[:3, 3]))
        self.displacement = max(self.displacement, moved)

    def touching(self) -> np.ndarray:
        touching = fingers_touching(self.scene)
        new = touching & np.isnan(self.first_touch[:, 0])
        if new.any():
            self.first_touch[new] = self.scene.fingertips_world()[new]
        return touching


def _close_until_contact(
    scene: Scene,
    gripper: Gripper,
    plan: GraspPlan,
    a_open: np.ndarray,
    settings: ProtocolSettings,
    trace: Trace,
    watch: _Watch,
) -> np.ndarray:
    """Close each actuator from the pre-grasp towards the plan at constant speed (the plan reached after
    ``close_s``), on past it by up to ``grip_travel`` of that stroke, until every finger it moves touches the
    object, where its target then stays; then all targets move on by their grip offsets (the servos squeeze with
    their grip forces). Returns the targets the squeeze and the lift hold."""
    T_grasp = plan.T_palm_world
    direction = gripper.closing_directions(plan.actuators)
    lo, hi = gripper.actuator_ranges.T
    stroke = plan.actuators - a_open
    ticks = max(1, round(settings.close_s / settings.control_dt))
    total = ticks + round(settings.grip_travel * ticks)
    fingers = gripper.actuator_fingers
    closing = direction != 0
    stopped = ~closing
    target = a_open.copy()
    for k in range(1, total + 1):
        moving = ~stopped
        target[moving] = np.clip(a_open + (k / ticks) * stroke, lo, hi)[moving]
        scene.command(T_grasp, target)
        scene.step(settings.control_dt)
        trace.maybe_record("close")
        touching = watch.touching()
        stopped |= closing & np.all(~fingers | touching[None, :], axis=1)
        if stopped.all():
            break
    # Every finger squeezes together once the last one has touched (or its travel has ended): one finger pressing
    # alone would push the object away from the others.
    return np.clip(target + direction * gripper.grip_offsets, lo, hi)


def execution_mass(asset: ObjectAsset, settings: ProtocolSettings) -> float:
    """The object's mass while the plan executes (kg): the protocol's, else the one it was observed with."""
    if settings.execution_mass is not None:
        return settings.execution_mass
    if settings.execution_density is not None:
        from scipy.spatial import ConvexHull

        return float(ConvexHull(asset.hull_vertices).volume * settings.execution_density)
    return asset.with_protocol_mass(settings.object_mass).mass


def set_execution_physics(scene: Scene, gripper: Gripper, asset: ObjectAsset, settings: ProtocolSettings) -> None:
    """The object's physics for the execution where the protocol changes it (mass, friction, gravity, a constant
    load); nothing is called for a protocol that keeps what it observed with."""
    changed = (settings.execution_mass, settings.execution_density, settings.execution_friction)
    if any(value is not None for value in changed):
        friction = None
        if settings.execution_friction is not None:
            friction = object_friction_for(settings.execution_friction, gripper.spec.friction)
        scene.set_object_dynamics(execution_mass(asset, settings), friction)
    if not settings.object_gravity or any(settings.object_load_accel):
        load = np.array(settings.object_load_accel) * execution_mass(asset, settings)
        scene.set_object_load(load, gravity=settings.object_gravity)


_AXES = {"+x": (0, 1.0), "-x": (0, -1.0), "+y": (1, 1.0), "-y": (1, -1.0), "+z": (2, 1.0), "-z": (2, -1.0)}


@dataclasses.dataclass
class _Execution:
    """One plan's execution as its phases run: what each phase needs from the ones before it."""

    scene: Scene
    gripper: Gripper
    asset: ObjectAsset
    plan: GraspPlan
    settings: ProtocolSettings
    trace: Trace
    directions: list[str]
    watch: _Watch
    T_pre: np.ndarray
    T_grasp: np.ndarray
    T_lifted: np.ndarray
    a_open: np.ndarray
    a_close: np.ndarray | None = None
    T_held: np.ndarray | None = None  # the wrist's last commanded pose
    end_displacement: float = 0.0
    approach_force_n: np.ndarray | None = None
    force_moved_m: float | None = None
    force_turned_rad: float | None = None


def _approach(x: _Execution) -> None:
    s = x.settings
    approach = interpolate_poses(x.T_pre, x.T_grasp, _fractions(s.approach_s, s))
    _ramp(x.scene, s.approach_s, s, approach, None, x.trace, "approach", (x.T_grasp, x.a_open), x.watch.approach)
    x.end_displacement = float(np.linalg.norm(x.scene.object_pose()[:3, 3] - x.watch.T_obj0[:3, 3]))
    x.approach_force_n = x.scene.finger_contacts().normal_force_n.astype(float)
    x.T_held = x.T_grasp


def _close(x: _Execution) -> None:
    s = x.settings
    if s.closing == "until_contact":
        x.a_close = _close_until_contact(x.scene, x.gripper, x.plan, x.a_open, s, x.trace, x.watch)
    else:
        x.a_close = x.gripper.closing_targets(x.plan.actuators)
        closing = x.a_open + _fractions(s.close_s, s)[:, None] * (x.a_close - x.a_open)
        _ramp(x.scene, s.close_s, s, None, closing, x.trace, "close", (x.T_grasp, x.a_close), x.watch.touching)


def _squeeze(x: _Execution) -> None:
    assert x.a_close is not None
    _ramp(x.scene, x.settings.squeeze_s, x.settings, None, None, x.trace, "squeeze", (x.T_grasp, x.a_close))


def _lift(x: _Execution) -> None:
    assert x.a_close is not None
    s = x.settings
    lift = interpolate_poses(x.T_grasp, x.T_lifted, _fractions(s.lift_s, s))
    _ramp(x.scene, s.lift_s, s, lift, None, x.trace, "lift", (x.T_lifted, x.a_close))
    x.T_held = x.T_lifted


def _hold(x: _Execution) -> None:
    assert x.a_close is not None and x.T_held is not None
    _ramp(x.scene, x.settings.hold_s, x.settings, None, None, x.trace, "hold", (x.T_held, x.a_close))


def _force_test(x: _Execution) -> None:
    """After ``lift_hold_s`` at rest, the force of ``force_accel`` times the object's mass along each direction in
    turn for ``force_s``, the wrist held; the object's displacement and rotation from where the test began, at the
    end or the largest at any control tick (``force_check``)."""
    assert x.a_close is not None and x.T_held is not None
    s, scene = x.settings, x.scene
    _ramp(scene, s.lift_hold_s, s, None, None, x.trace, "hold", (x.T_held, x.a_close))
    mass = execution_mass(x.asset, s)
    base = np.array(s.object_load_accel) * mass
    T_start = scene.object_pose()
    moved = turned = 0.0
    scene.command(x.T_held, x.a_close)
    for direction in x.directions:
        axis, sign = _AXES[direction]
        force = base.copy()
        force[axis] += sign * s.force_accel * mass
        scene.set_object_load(force, gravity=s.object_gravity)
        for _ in range(max(1, round(s.force_s / s.control_dt))):
            scene.step(s.control_dt)
            x.trace.maybe_record(f"force {direction}")
            if s.force_check == "throughout":
                d, a = pose_difference(T_start, scene.object_pose())
                moved, turned = max(moved, d), max(turned, a)
    scene.set_object_load(base, gravity=s.object_gravity)
    if s.force_check == "end":
        moved, turned = pose_difference(T_start, scene.object_pose())
    x.force_moved_m, x.force_turned_rad = moved, turned


PHASES: dict[str, Callable[[_Execution], None]] = {
    "approach": _approach,
    "close": _close,
    "squeeze": _squeeze,
    "lift": _lift,
    "hold": _hold,
    "force_test": _force_test,
}
_GRIP = ("approach", "close", "squeeze")  # the phases before the grasp is read (contacts, fingertips, stability)


def execute(
    scene: Scene,
    gripper: Gripper,
    asset: ObjectAsset,
    plan: GraspPlan,
    settings: ProtocolSettings,
    trace: Trace,
    force_directions: list[str] | None = None,
) -> ExecutionOutcome:
    """The protocol's phases (``settings.phases``, from ``PHASES``) in order, in the physics it asks for: pre-grasp →
    approach along the plan's approach axis → close (``settings.closing``: past the plan, or until contact and then
    with a set force) → squeeze → lift → hold → external-force test (``force_directions``: the protocol's unless
    given). The grasp is read once the gripping phases are done; a blown-up simulation skips what follows."""
    T_pre, T_grasp, T_lifted = wrist_path(plan, settings)
    a_open = gripper.pregrasp_actuators(plan.actuators)
    start_steps = scene.steps

    set_execution_physics(scene, gripper, asset, settings)
    scene.set_gripper(T_pre, a_open)
    watch = _Watch(scene, gripper.n_fingers)
    trace.maybe_record("pregrasp")
    directions = list(settings.force_directions if force_directions is None else force_directions)
    x = _Execution(scene, gripper, asset, plan, settings, trace, directions, watch, T_pre, T_grasp, T_lifted, a_open)
    gripping = [p for p in settings.phases if p in _GRIP]
    for phase in gripping:
        PHASES[phase](x)
    touching_after_close = int(watch.touching().sum())
    blew_up = unstable(scene)
    achieved = scene.fingertips_world()
    after = [p for p in settings.phases if p not in _GRIP]
    if not blew_up and after:
        for phase in after:
            PHASES[phase](x)
        blew_up = unstable(scene)
    lifted = lowest_point(asset, scene.object_pose())
    return ExecutionOutcome(
        object_displacement_on_approach_m=(
            x.end_displacement if settings.collision_rule == "end_of_approach" else watch.displacement
        ),
        fingers_in_contact_after_close=touching_after_close,
        fingers_in_contact_at_end=int(fingers_touching(scene).sum()),
        object_lift_m=lifted,
        unstable=blew_up,
        achieved_tips_world=achieved,
        sim_steps=scene.steps - start_steps,
        first_touch_world=watch.first_touch,
        approach_force_n=x.approach_force_n,
        force_moved_m=x.force_moved_m,
        force_turned_rad=x.force_turned_rad,
        lift_pose_error=pose_difference(_raised(settings.lift_height) @ watch.T_obj0, scene.object_pose())
        if settings.judge == "lift_pose"
        else None,
    )


def _raised(height: float) -> np.ndarray:
    T = np.eye(4)
    T[2, 3] = height
    return T
