"""A trial's ``TrialResult``: flattened from what ``run_trial`` returned, or made from the exception it raised or
from its worker's death."""

from __future__ import annotations

import signal
import traceback
from typing import Any

import numpy as np

from egbench.errors import EgbenchError
from egbench.trial.types import FailureReason, TrialResult, TrialSpec

CRASHED = "error:crashed"  # the trial's worker process died (a segfault, the OOM killer, kill -9)
TIMEOUT = "error:timeout"  # the trial ran past the protocol's trial_timeout_s; its worker was stopped

# What of run_trial's dict a stored result keeps under ``details``, as it is.
DETAIL_KEYS = (
    "error",
    "traceback",
    "detail",
    "ik_residual_mm",
    "generator_score",
    "recording_error",
    "proposed_gqs",
    "plan_error_mm",  # model fingertips against the targets (the plan's own error)
    "contact_error_mm",  # where each finger first touched the object against its target (efficientgrasp-v2)
)


def capture_error(exc: Exception, result: dict[str, Any]) -> str:
    """The failure for an exception a trial raised, its message put into ``result``. For anything but an
    ``EgbenchError`` (a bug) the innermost frames go in too, so call it inside the ``except`` block."""
    if isinstance(exc, EgbenchError):
        result["error"] = str(exc)
    else:
        result["error"] = "".join(traceback.format_exception_only(exc)).strip()
        result["traceback"] = traceback.format_exc(limit=-8)  # the innermost frames: where it raised
    return FailureReason.error(exc)


def trial_result(
    spec: TrialSpec, result: dict[str, Any], failure: str | None, backend: dict[str, Any], recording: str | None
) -> TrialResult:
    """The stored form of a trial: the scores, and under ``details`` what explains them, plain JSON values."""
    outcome = result.get("outcome")
    details = {k: result[k] for k in DETAIL_KEYS if k in result}
    if outcome is not None:
        details.update(
            displacement_on_approach_m=outcome.object_displacement_on_approach_m,
            fingers_after_close=outcome.fingers_in_contact_after_close,
            fingers_at_end=outcome.fingers_in_contact_at_end,
            object_lift_m=outcome.object_lift_m,
            sim_steps=outcome.sim_steps,
        )
        if outcome.approach_force_n is not None:
            details["approach_force_n"] = outcome.approach_force_n.tolist()
        # the other benchmarks' judges (issue 18); absent for protocols without them, so older rows read the same
        if outcome.force_moved_m is not None:
            details["force_moved_m"] = outcome.force_moved_m
            details["force_turned_deg"] = float(np.rad2deg(outcome.force_turned_rad or 0.0))
        if outcome.lift_pose_error is not None:
            details["lift_pose_error_m"] = outcome.lift_pose_error[0]
            details["lift_pose_error_deg"] = float(np.rad2deg(outcome.lift_pose_error[1]))
    plan = result.get("plan")
    if plan is not None:
        details["residual_per_finger_mm"] = (plan.residual_per_finger * 1000).tolist()
        details["actuators"] = np.asarray(plan.actuators).tolist()
    return TrialResult(
        trial_id=spec.trial_id,
        spec=spec,
        success=failure is None,
        failure=None if failure is None else str(failure),
        gqs=result.get("gqs"),
        ik_error_mm=result.get("ik_error_mm"),
        ik_residual_mm=result.get("ik_residual_mm"),
        timings_s=result.get("timings_s", {}),
        recording=recording,
        backend=backend,
        details=details,
    )


def error_result(spec: TrialSpec, exc: BaseException) -> TrialResult:
    """A trial whose worker died: stored as an error, so the next run tries it again."""
    error = f"worker process failed: {type(exc).__name__}: {exc}"
    return trial_result(spec, {"error": error}, FailureReason.error(exc), backend={}, recording=None)


def crashed_result(spec: TrialSpec, exitcode: int | None) -> TrialResult:
    """A trial whose worker process died while running it: stored as an error, so the next run tries it again."""
    if exitcode is not None and exitcode < 0:
        try:
            how = f"was killed by {signal.Signals(-exitcode).name}"
        except ValueError:
            how = f"was killed by signal {-exitcode}"
    else:
        how = f"exited with code {exitcode}"
    error = f"the worker process running this trial {how}"
    return trial_result(spec, {"error": error}, CRASHED, backend={}, recording=None)


def timeout_result(spec: TrialSpec, limit_s: float) -> TrialResult:
    """A trial that ran past the time limit; its worker was stopped. Stored as an error, run again next time."""
    error = f"the trial ran longer than trial_timeout_s = {limit_s:g} s; its worker was stopped"
    return trial_result(spec, {"error": error}, TIMEOUT, backend={}, recording=None)
