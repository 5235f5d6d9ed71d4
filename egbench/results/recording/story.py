"""The facts a trial's recording tells at a glance: its outcome and why, its scores, and what ran it. Derived from the
same ``TrialResult`` the store keeps (``egbench.results.outcome.trial_result``), so the recording and the results row
cannot disagree. No rerun here: the recorder turns these into recording properties and the summary panel."""

from __future__ import annotations

import dataclasses
import re
from typing import Any

import numpy as np

from egbench.config.presets import ProtocolSettings
from egbench.hands.gripper import Gripper
from egbench.results.outcome import trial_result
from egbench.trial.judge import UNSTABLE_SPEED_M_S
from egbench.trial.types import ExecutionOutcome, FailureReason, TrialResult, TrialSpec

SUCCESS = "success"


def application_id(suite: str) -> str:
    """The rerun application id every recording of a suite shares (the viewer groups recordings by it). Rerun
    rewrites ids with characters outside ``[A-Za-z0-9_-]`` and a hash suffix, so those become ``_``."""
    return "egbench-" + re.sub(r"[^A-Za-z0-9_-]", "_", suite)


@dataclasses.dataclass(frozen=True)
class TrialStory:
    """A trial told in a headline, one sentence of why, a table of facts and the recording's properties."""

    spec: TrialSpec
    stored: TrialResult
    outcome: str  # "success" or the failure reason
    detail: str  # why, in one sentence with the numbers the judge used
    finger_names: list[str]
    # per finger, as the protocol's ik_error measures it (after the squeeze, or at first touch); None: never touched
    ik_error_per_finger_mm: list[float | None] | None
    lift_mm: float | None
    settings: ProtocolSettings

    @property
    def success(self) -> bool:
        return self.stored.success

    @property
    def headline(self) -> str:
        return ("✓ " if self.success else "✗ ") + self.outcome

    @property
    def name(self) -> str:
        """The recording's name in the viewer: outcome first, so it shows even where the name is cut."""
        s = self.spec
        arm = "" if s.arm == "floating" else f" on {s.arm}"
        return f"{self.outcome} · {s.object_name} #{s.trial_index} · {s.gripper}{arm} · {s.simulator}"

    def properties(self) -> dict[str, dict[str, Any]]:
        """The recording's properties: ``trial`` (what ran) and ``result`` (the stored result's fields)."""
        s, r = self.spec, self.stored
        trial = {
            "trial_id": s.trial_id,
            "suite": s.suite,
            "simulator": s.simulator,
            "gripper": s.gripper,
            "arm": s.arm,
            "generator": s.generator,
            "ik_solver": s.ik_solver,
            "object_set": s.object_set,
            "object": s.object_name,
            "trial_index": s.trial_index,
            "seed": s.seed,
            "protocol": self.settings.name,
        }
        details = r.details
        result = {
            "outcome": self.outcome,
            "success": r.success,
            "failure": r.failure,
            "detail": self.detail,
            "gqs": r.gqs,
            "ik_error_mm": r.ik_error_mm,
            "ik_error_per_finger_mm": self.ik_error_per_finger_mm,
            "ik_residual_mm": r.ik_residual_mm,
            "ik_residual_per_finger_mm": details.get("residual_per_finger_mm"),
            "object_lift_m": details.get("object_lift_m"),
            "fingers_after_close": details.get("fingers_after_close"),
            "fingers_at_end": details.get("fingers_at_end"),
            "generator_score": details.get("generator_score"),
            "proposed_gqs": details.get("proposed_gqs"),
            "error": details.get("error"),
        }
        return {"trial": trial, "result": {k: v for k, v in result.items() if v is not None}}

    def rows(self) -> list[tuple[str, str]]:
        """The summary panel's facts: label, value."""
        s, r, d = self.spec, self.stored, self.stored.details
        per_finger = "–"
        if self.ik_error_per_finger_mm is not None:
            per_finger = " · ".join(
                f"{n} {'untouched' if e is None else f'{e:.1f}'}"
                for n, e in zip(self.finger_names, self.ik_error_per_finger_mm, strict=True)
            )
            mean = "no finger touched" if r.ik_error_mm is None else f"mean {r.ik_error_mm:.1f}"
            per_finger += f" mm ({mean})"
        residual = "–"
        if d.get("residual_per_finger_mm") is not None:
            residual = " · ".join(
                f"{n} {e:.1f}" for n, e in zip(self.finger_names, d["residual_per_finger_mm"], strict=True)
            )
            residual += " mm"
        lift = "–"
        if self.lift_mm is not None:
            lift = f"{self.lift_mm:.1f} mm (success ≥ {_mm(self.settings.success_height * 1000)} mm)"
        gqs = "–" if r.gqs is None else f"{r.gqs:.3f}"
        if r.gqs is None and d.get("proposed_gqs") is not None:
            gqs = f"– (not executed; the planned set scores {d['proposed_gqs']:.3f})"
        return [
            ("GQS", gqs),
            ("lift", lift),
            ("IK error per finger", per_finger),
            ("IK residual (solver)", residual),
            ("simulator", s.simulator),
            ("gripper", s.gripper if s.arm == "floating" else f"{s.gripper} on {s.arm}"),
            ("generator", s.generator),
            ("IK solver", s.ik_solver),
            ("object", f"{s.object_set}/{s.object_name} (trial {s.trial_index})"),
            ("seed", str(s.seed)),
            ("trial id", f"`{s.trial_id}`"),
        ]

    def markdown(self, legend: list[tuple[str, str]] | None = None) -> str:
        """The summary panel: headline, why, the facts, and a colour legend (name, what it marks)."""
        lines = [f"## {self.headline}", "", self.detail, ""]
        lines += [f"- **{k}**: {v}" for k, v in self.rows()]
        if legend:
            lines += ["", "**In the 3D view** (hover for labels):", ""]
            lines += [f"- **{name}**: {what}" for name, what in legend]
        return "\n".join(lines) + "\n"


def _mm(value: float) -> str:
    """Millimetres to a whole number, without a "-0"."""
    text = f"{value:.0f}"
    return "0" if text == "-0" else text


def tell(
    spec: TrialSpec, gripper: Gripper, settings: ProtocolSettings, result: dict[str, Any], failure: str | None
) -> TrialStory:
    """A trial's story from what ``run_trial`` returned and its failure (None: success)."""
    stored = trial_result(spec, result, failure, backend={}, recording=None)
    outcome = result.get("outcome")
    plan = result.get("plan")
    per_finger = None
    if outcome is not None and plan is not None:
        per_finger = _ik_error_per_finger_mm(outcome, plan.targets_world, settings)
    lift_mm = None if outcome is None else float(outcome.object_lift_m * 1000)
    return TrialStory(
        spec=spec,
        stored=stored,
        outcome=SUCCESS if failure is None else str(failure),
        detail=_why(stored, settings, gripper.n_fingers),
        finger_names=[f.name for f in gripper.spec.fingers],
        ik_error_per_finger_mm=per_finger,
        lift_mm=lift_mm,
        settings=settings,
    )


def _ik_error_per_finger_mm(
    outcome: ExecutionOutcome, targets_world: np.ndarray, settings: ProtocolSettings
) -> list[float | None]:
    """Each finger's error as ``ik_error_mm`` averages it; None for a finger that never touched (first_touch)."""
    tips_world = outcome.first_touch_world if settings.ik_error == "first_touch" else outcome.achieved_tips_world
    errors_mm = np.linalg.norm(tips_world - targets_world, axis=1) * 1000
    return [None if np.isnan(e) else float(e) for e in errors_mm]


def _why(r: TrialResult, settings: ProtocolSettings, n_fingers: int) -> str:
    """One sentence with the numbers the judge decided on."""
    d = r.details
    need = min(settings.min_fingers, n_fingers)
    threshold = settings.success_height * 1000
    lift = None if d.get("object_lift_m") is None else d["object_lift_m"] * 1000
    if r.success:
        return (
            f"Lifted: the object's lowest point ended {_mm(lift)} mm above the table (needs ≥ {_mm(threshold)} mm), "
            f"{d['fingers_at_end']} of {n_fingers} fingers touching (needs {need})."
        )
    failure = r.failure or ""
    if failure == FailureReason.SLIPPED:
        return (
            f"Slipped: the object's lowest point ended {_mm(lift)} mm above the table (needs ≥ {_mm(threshold)} mm), "
            f"{d['fingers_at_end']} of {n_fingers} fingers touching at the end (needs {need}).{_met_on_approach(d)}"
        )
    if failure == FailureReason.NO_CONTACT:
        touched = d["fingers_after_close"]
        return f"No contact: {touched} of {n_fingers} fingers touched the object after closing (needs {need})."
    if failure == FailureReason.COLLISION_ON_APPROACH:
        return (
            f"Collision: the hand pushed the object {d['displacement_on_approach_m'] * 1000:.0f} mm during the "
            f"approach (limit {settings.approach_displacement_limit * 1000:.0f} mm)."
        )
    if failure == FailureReason.SIM_UNSTABLE:
        return (
            "Unstable: the simulation blew up (the engine reported a failed solve, a pose went non-finite or the "
            f"object moved faster than {UNSTABLE_SPEED_M_S:.0f} m/s)."
        )
    if failure == FailureReason.IK_UNREACHABLE:
        why = d.get("detail", "the hand cannot reach the contacts")
        residual = d.get("residual_per_finger_mm")
        worst = f"; the closest plan misses a contact by {max(residual):.1f} mm" if residual else ""
        return f"Unreachable: {why}{worst}. Nothing was executed; the planned hand is drawn as a ghost."
    if failure == FailureReason.GENERATOR_EMPTY:
        return f"No contacts: {d.get('detail', 'the generator proposed no contact sets')}. Nothing was executed."
    if failure in (FailureReason.GENERATOR_INVALID, FailureReason.SOLVER_INVALID):
        return f"Invalid plugin output: {d.get('detail', failure)}. Nothing was executed."
    if failure in (FailureReason.GENERATOR_TIMEOUT, FailureReason.SOLVER_TIMEOUT):
        return f"Too slow: {d.get('detail', failure)}. Nothing was executed; the next run tries it again."
    if failure == FailureReason.UNSUPPORTED_GRIPPER:
        why = d.get("detail", "the generator cannot represent this hand")
        return f"Unsupported gripper: {why}. Nothing was executed."
    if failure.startswith("error:"):
        message = str(d.get("error", failure)).strip().splitlines()
        return f"Error: {message[-1] if message else failure}."
    return failure


APPROACH_PRESSING_N = 50.0  # a finger pressing this hard when the approach ends met the object on its way


def _met_on_approach(details: dict) -> str:
    """Which fingers were already pressing on the object when the approach ended (before closing), if any."""
    forces = details.get("approach_force_n") or []
    pressing = [f"finger {i + 1} ({f:.0f} N)" for i, f in enumerate(forces) if f >= APPROACH_PRESSING_N]
    if not pressing:
        return ""
    return f" Already pressing on the object when the approach ended: {', '.join(pressing)}; blocked before closing."
