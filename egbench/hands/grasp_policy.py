"""How a hand moves around a planned grasp: the axis it approaches along, how far it opens for the approach and
how far past the plan it closes."""

from __future__ import annotations

import numpy as np

from egbench.hands.spec import GripperSpec


def approach_axis(spec: GripperSpec) -> np.ndarray:
    """The unit approach axis in the palm frame (towards the object)."""
    a = np.array(spec.palm.approach, float)
    return a / np.linalg.norm(a)


def pregrasp_actuators(spec: GripperSpec, open_actuators: np.ndarray, actuators: np.ndarray) -> np.ndarray:
    """The hand for the approach: preshape actuators at their planned values, the others opened past the plan
    by their ``approach_margin`` (wide-opening fingers would otherwise sweep the table), at most to open."""
    preshape = np.array([a.preshape for a in spec.actuators])
    margin = np.array([np.inf if a.approach_margin is None else a.approach_margin for a in spec.actuators])
    towards_open = open_actuators - actuators
    opened = actuators + np.sign(towards_open) * np.minimum(np.abs(towards_open), margin)
    return np.where(preshape, actuators, opened)


def closing_targets(
    spec: GripperSpec, open_actuators: np.ndarray, actuator_ranges: np.ndarray, actuators: np.ndarray
) -> np.ndarray:
    """Targets a little past the plan, away from the open configuration, so the fingers squeeze."""
    squeeze = np.array([a.squeeze for a in spec.actuators])
    direction = _away_from_open(spec, open_actuators, actuators)
    lo, hi = actuator_ranges.T
    return np.clip(actuators + squeeze * direction, lo, hi)


def grip_offsets(spec: GripperSpec) -> np.ndarray:
    """How far past where its fingers touched each actuator's target goes so that its servo squeezes with its
    ``grip_force`` (at most ``max_force``): force / kp, in actuator units (A,)."""
    return np.array([min(a.grip_force or a.max_force, a.max_force) / a.kp for a in spec.actuators])


def closing_directions(spec: GripperSpec, open_actuators: np.ndarray, actuators: np.ndarray) -> np.ndarray:
    """+1/-1 for actuators that close from open towards the plan, 0 for preshape actuators and for those planned
    open where open lies inside their range (no side to close to)."""
    preshape = np.array([a.preshape for a in spec.actuators])
    return np.where(preshape, 0.0, _away_from_open(spec, open_actuators, actuators))


def _away_from_open(spec: GripperSpec, open_actuators: np.ndarray, actuators: np.ndarray) -> np.ndarray:
    """The sign of the way from open to the plan per actuator; for a closing actuator planned exactly at an open
    stop (a range end), the way into the range: its finger's contact is planned there, so the closing waits for
    that finger to touch and its servo then squeezes with its grip force, as for any closing finger. A solver that
    holds a bound exactly (the batched IK) plans such fingers; scipy's ``trf`` stays strictly inside the bounds,
    its plans a hair (an ulp) past the stop, and those fingers closed already."""
    sign = np.sign(actuators - open_actuators)
    lo = np.array([a.range[0] for a in spec.actuators])
    hi = np.array([a.range[1] for a in spec.actuators])
    preshape = np.array([a.preshape for a in spec.actuators])
    at_stop = (sign == 0) & ~preshape & ((open_actuators <= lo) | (open_actuators >= hi))
    return np.where(at_stop, np.where(open_actuators <= lo, 1.0, -1.0), sign)
