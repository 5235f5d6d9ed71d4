"""Plugin output checked at the boundary: what a contact generator's ``propose`` and an IK solver's ``solve`` return
is held to its interface before the trial uses it, so wrong data is a ``generator_invalid`` or ``solver_invalid``
trial naming what was wrong, never a physics result or an exception deep inside the harness.

Each check returns the output in the form the harness uses (NumPy float arrays, a float score), so a plugin may
give lists where arrays are documented.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from egbench.hands.gripper import Gripper
from egbench.interfaces import ContactSet, GraspPlan

UNIT_TOLERANCE = 1e-3  # |‖n‖ - 1| a unit normal or direction may be off by (float32 arithmetic passes)
RANGE_TOLERANCE = 1e-6  # an actuator value may be past its range by this share of the range (rounding)
POSE_TOLERANCE = 1e-6  # a pose's rotation block: R^T R = I and det R = 1 to this


class InvalidPluginOutput(Exception):
    """What a plugin returned breaks its interface; the message says how (the caller adds the plugin's name)."""


def _array(value: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
    """``value`` as a finite float array of ``shape`` (-1: any length), or the reason it is not one."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidPluginOutput(f"{what} is a {type(value).__name__}, not an array of numbers") from None
    if array.ndim != len(shape) or any(want not in (-1, got) for want, got in zip(shape, array.shape, strict=True)):
        wanted = "(" + ", ".join("M" if s == -1 else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
        raise InvalidPluginOutput(f"{what} has shape {array.shape}, expected {wanted}")
    if not np.isfinite(array).all():
        bad = int((~np.isfinite(array)).sum())
        raise InvalidPluginOutput(f"{what} holds {bad} non-finite value{'s' * (bad != 1)} (NaN or inf)")
    return array


def _units(array: np.ndarray, what: str) -> None:
    norms = np.linalg.norm(array.reshape(-1, array.shape[-1]), axis=1)
    worst = int(np.argmax(np.abs(norms - 1.0)))
    if abs(norms[worst] - 1.0) > UNIT_TOLERANCE:
        where = f" row {worst}" if array.ndim > 1 else ""
        raise InvalidPluginOutput(f"{what}{where} has length {norms[worst]:.4g}, expected a unit vector")


def check_contact_sets(sets: Any, gripper: Gripper) -> list[ContactSet]:
    """The generator's ranked sets as a list of ``ContactSet`` with (N, 3) float arrays (N = the gripper's
    fingers), finite points, finite unit normals and a finite float score; else ``InvalidPluginOutput``."""
    if sets is None:
        raise InvalidPluginOutput("propose returned None, expected a list of ContactSet (empty: no contacts)")
    if not isinstance(sets, list | tuple):
        raise InvalidPluginOutput(f"propose returned a {type(sets).__name__}, expected a list of ContactSet")
    n = gripper.n_fingers
    checked = []
    for i, contact_set in enumerate(sets):
        what = f"contact set {i}"
        if not isinstance(contact_set, ContactSet):
            raise InvalidPluginOutput(f"{what} is a {type(contact_set).__name__}, not an egbench ContactSet")
        points = _array(contact_set.points, (-1, 3), f"{what} points")
        if len(points) != n:
            raise InvalidPluginOutput(
                f"{what} has {len(points)} points, but {gripper.name} has {n} fingers (one contact per finger)"
            )
        normals = _array(contact_set.normals, (n, 3), f"{what} normals")
        _units(normals, f"{what} normals")
        try:
            score = float(contact_set.score)
        except (TypeError, ValueError):
            raise InvalidPluginOutput(f"{what} score is a {type(contact_set.score).__name__}, not a number") from None
        if not math.isfinite(score):
            raise InvalidPluginOutput(f"{what} score is {score}, expected a finite number")
        checked.append(ContactSet(points=points, normals=normals, score=score))
    return checked


def check_plan(plan: Any, gripper: Gripper) -> GraspPlan:
    """The solver's plan with float arrays of the documented shapes, a finite rigid palm pose, a unit approach,
    finite non-negative residuals and actuator values within their ranges; else ``InvalidPluginOutput``."""
    if not isinstance(plan, GraspPlan):
        raise InvalidPluginOutput(f"solve returned a {type(plan).__name__}, expected an egbench GraspPlan")
    n, a = gripper.n_fingers, gripper.n_actuators
    T = _array(plan.T_palm_world, (4, 4), "T_palm_world")
    R = T[:3, :3]
    if (
        np.abs(T[3] - [0, 0, 0, 1]).max() > POSE_TOLERANCE
        or np.abs(R.T @ R - np.eye(3)).max() > POSE_TOLERANCE
        or abs(np.linalg.det(R) - 1.0) > POSE_TOLERANCE
    ):
        raise InvalidPluginOutput("T_palm_world is not a rigid transform (rotation block not orthonormal, det 1)")
    actuators = _array(plan.actuators, (a,), "actuators")
    lo, hi = gripper.actuator_ranges.T
    slack = RANGE_TOLERANCE * np.maximum(hi - lo, 1e-9)
    outside = np.flatnonzero((actuators < lo - slack) | (actuators > hi + slack))
    if len(outside):
        i = int(outside[0])
        name = gripper.spec.actuators[i].name
        raise InvalidPluginOutput(
            f"actuator {name!r} = {actuators[i]:.6g} is outside its range [{lo[i]:.6g}, {hi[i]:.6g}]"
        )
    residual = _array(plan.residual_per_finger, (n,), "residual_per_finger")
    if (residual < 0).any():
        raise InvalidPluginOutput("residual_per_finger holds a negative distance")
    approach = _array(plan.approach_world, (3,), "approach_world")
    _units(approach, "approach_world")
    if not isinstance(plan.reachable, bool | np.bool_):
        raise InvalidPluginOutput(f"reachable is a {type(plan.reachable).__name__}, expected a bool")
    return dataclasses.replace(
        plan,
        T_palm_world=T,
        actuators=actuators,
        targets_world=_array(plan.targets_world, (n, 3), "targets_world"),
        predicted_tips_world=_array(plan.predicted_tips_world, (n, 3), "predicted_tips_world"),
        residual_per_finger=residual,
        reachable=bool(plan.reachable),
        approach_world=approach,
    )
