"""From ranked contact sets to the plan a trial executes: the IK solver tried best first, the arm checked along the
wrist's path."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator, Sized

import numpy as np

from egbench.config.presets import ProtocolSettings
from egbench.geometry import interpolate_poses, invert
from egbench.hands.arm import Arm
from egbench.hands.gripper import Gripper
from egbench.interfaces import ContactSet, GraspPlan, IKSolver, ObjectCloud
from egbench.trial.budget import CallTimeout, call_budget
from egbench.trial.checks import InvalidPluginOutput, check_plan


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
    score: Callable[[ContactSet], float] | None = None,
) -> tuple[ContactSet, GraspPlan, bool]:
    """The plan the protocol's ``executed_set`` chooses among the best-ranked sets that the hand and the arm reach
    (``first_reachable``: the first; ``best_gqs``: the best by ``score`` of the first ``executed_top_k``); else
    the plan with the smallest residual. The flag says whether the arm reaches the returned plan.

    Each ``solve`` call has ``solve_timeout_s`` (``CallTimeout`` past it), a ``solve_many`` call one such budget for
    all it yields; each plan is checked (``InvalidPluginOutput``, egbench.trial.checks)."""
    wanted = settings.executed_top_k if settings.executed_set == "best_gqs" and score is not None else 1
    tried, reached = [], []
    attempts = sets[: settings.ik_attempts]
    for contact_set, answer in zip(attempts, _answers(ik, gripper, attempts, cloud, settings), strict=True):
        plan = check_plan(answer, gripper)
        if plan.reachable:
            if arm_reaches(arm, gripper, plan, settings):
                reached.append((contact_set, plan))
                if len(reached) == wanted:
                    break
                continue
            tried.append((float(plan.residual_per_finger.max()), contact_set, plan))
        else:
            tried.append((float(plan.residual_per_finger.max()) + 1.0, contact_set, plan))  # hand misses: last
    if reached:
        if wanted == 1 or score is None:
            return *reached[0], True
        scores = [score(c) for c, _ in reached]
        best = int(np.argmax(scores))  # the first of equals: generator order breaks ties
        return *reached[best], True
    _, contact_set, plan = min(tried, key=lambda t: t[0])
    return contact_set, plan, False


def _answers(
    ik: IKSolver, gripper: Gripper, attempts: list[ContactSet], cloud: ObjectCloud, settings: ProtocolSettings
) -> Iterator[object]:
    """The solver's answers for ``attempts``, in order, each computed only when the caller asks for it: a plan
    chooses among the first reachable sets, so the sets after them need no solve.

    A solver may plan the attempts together (``solve_many``, e.g. the analytic IK's ``batched``): one call, one
    budget, however lazily it yields (the time spent in it is summed across its answers); else one call per set,
    each with its budget. ``InvalidPluginOutput`` when ``solve_many`` returns a sized collection (a list) of
    another length than ``attempts``, or yields fewer or more plans than sets as far as they are read."""
    solve_many = getattr(ik, "solve_many", None)
    if solve_many is None:
        for contact_set in attempts:
            with call_budget(settings.solve_timeout_s):
                answer = ik.solve(gripper, contact_set, cloud)
            yield answer
        return
    budget, spent = settings.solve_timeout_s, 0.0

    def within_budget(call: Callable[[], object]) -> object:
        nonlocal spent
        start = time.monotonic()
        try:
            with call_budget(None if budget is None else max(budget - spent, 1e-6)):
                return call()
        except CallTimeout:
            raise CallTimeout(budget) from None  # the setting, not what was left of it
        finally:
            spent += time.monotonic() - start

    result = within_budget(lambda: solve_many(gripper, attempts, cloud))
    if isinstance(result, Sized) and len(result) != len(attempts):  # a list: checked whole, read or not
        raise InvalidPluginOutput(f"solve_many returned {len(result)} plans for {len(attempts)} contact sets")
    answers = iter(result)
    for n in range(len(attempts)):
        answer = within_budget(lambda: next(answers, _END))
        if answer is _END:
            raise InvalidPluginOutput(f"solve_many returned {n} plans for {len(attempts)} contact sets")
        yield answer
    if within_budget(lambda: next(answers, _END)) is not _END:
        raise InvalidPluginOutput(f"solve_many returned more plans than the {len(attempts)} contact sets")


_END = object()
