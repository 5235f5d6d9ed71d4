"""Conformance checks for plugin authors (as Gymnasium's ``check_env``): a third-party plugin's tests call these in
one line, and the built-in plugins' tests are the same calls. Backend checks live in ``egbench.backend.conformance``,
those of the other plugin kinds and the offline clouds in ``egbench.plugin_checks``; see docs/plugin_author.md."""

from egbench.backend.conformance import (
    CHECKS,
    CONFORMANCE_GRIPPERS,
    check_backend,
    check_contact_reporting,
    check_determinism,
    check_info_and_clock,
    check_order_independence,
    check_path_hint,
    check_scene_kinematics,
    check_servo_tracking,
)
from egbench.plugin_checks import (
    ExportedCloud,
    check_contact_generator,
    check_gripper_folder,
    check_ik_solver,
    check_object_set,
    check_simulator,
    kit_clouds,
    load_clouds,
    view_cloud,
)

__all__ = [
    "CHECKS",
    "CONFORMANCE_GRIPPERS",
    "ExportedCloud",
    "check_backend",
    "check_contact_generator",
    "check_contact_reporting",
    "check_determinism",
    "check_gripper_folder",
    "check_ik_solver",
    "check_info_and_clock",
    "check_object_set",
    "check_order_independence",
    "check_path_hint",
    "check_scene_kinematics",
    "check_servo_tracking",
    "check_simulator",
    "kit_clouds",
    "load_clouds",
    "view_cloud",
]
