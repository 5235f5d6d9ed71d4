"""The success rule: an executed trial's observations mapped to success or one failure reason, and the two
observations every backend reports the same way because the rule is applied here, to the engine's raw facts:

- a finger **touches** the object when one of the engine's contact points between the finger's links and the
  object's hull is closer than ``TOUCH_DISTANCE_M`` (penetrating counts);
- the simulation is **unstable** when the engine reports a failed solve, any object, link or fingertip pose is not
  finite, or the object moves faster than ``UNSTABLE_SPEED_M_S``.
"""

from __future__ import annotations

import numpy as np

from egbench.config.presets import ProtocolSettings
from egbench.hands.gripper import Gripper
from egbench.interfaces import FingerContacts, Scene
from egbench.trial.types import ExecutionOutcome, FailureReason

TOUCH_DISTANCE_M = 1e-3
UNSTABLE_SPEED_M_S = 50.0


def fingers_touching(scene: Scene) -> np.ndarray:
    """(N,) bool: which fingers touch the object now."""
    return touching(scene.finger_contacts())


def touching(contacts: FingerContacts) -> np.ndarray:
    """(N,) bool: which fingers these contact facts say touch the object."""
    return contacts.separation_m <= TOUCH_DISTANCE_M


def unstable(scene: Scene) -> bool:
    """Whether the simulation has blown up (see the module's rule)."""
    if scene.diverged():
        return True
    poses = [scene.object_pose(), scene.fingertips_world(), *scene.link_poses_world().values()]
    if not all(np.all(np.isfinite(p)) for p in poses):
        return True
    speed = scene.object_speed()
    return bool(not np.isfinite(speed) or speed > UNSTABLE_SPEED_M_S)


def within_tolerance(moved_m: float | None, turned_rad: float | None, settings: ProtocolSettings) -> bool:
    """Whether a displacement and rotation are within the protocol's ``pose_tolerance_m`` / ``_deg``."""
    if moved_m is None or moved_m > settings.pose_tolerance_m:
        return False
    return settings.pose_tolerance_deg is None or (
        turned_rad is not None and np.rad2deg(turned_rad) <= settings.pose_tolerance_deg
    )


def succeeded(outcome: ExecutionOutcome, gripper: Gripper, settings: ProtocolSettings) -> bool:
    """The protocol's success test (``settings.judge``) on an execution that did not blow up."""
    need = min(settings.min_fingers, gripper.n_fingers)
    if settings.judge == "force_test":
        return within_tolerance(outcome.force_moved_m, outcome.force_turned_rad, settings)
    if settings.judge == "lift_pose":
        return outcome.lift_pose_error is not None and within_tolerance(*outcome.lift_pose_error, settings)
    held = outcome.object_lift_m >= settings.success_height and outcome.fingers_in_contact_at_end >= need
    return outcome.fingers_in_contact_after_close >= need and held


def judge(outcome: ExecutionOutcome, gripper: Gripper, settings: ProtocolSettings) -> str | None:
    """None for success, else one reason from the closed set. With ``collision_rule: failed_and_pushed`` an object
    pushed during the approach names the reason of a failed trial only; a grasp that lifts succeeds."""
    need = min(settings.min_fingers, gripper.n_fingers)
    if outcome.unstable:
        return FailureReason.SIM_UNSTABLE
    pushed = outcome.object_displacement_on_approach_m > settings.approach_displacement_limit
    if settings.collision_rule == "end_of_approach" and pushed:
        return FailureReason.COLLISION_ON_APPROACH
    if succeeded(outcome, gripper, settings):
        return None
    if pushed:
        return FailureReason.COLLISION_ON_APPROACH
    if outcome.fingers_in_contact_after_close < need:
        return FailureReason.NO_CONTACT
    if settings.judge == "force_test":
        return FailureReason.MOVED_BY_FORCE
    return FailureReason.SLIPPED
