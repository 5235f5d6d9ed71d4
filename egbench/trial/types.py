"""What a trial is and what it gives: its coordinates and seed, the failure reasons, the simulator's
observations and the stored result.

Frames are named in fields: ``*_world`` is the world frame (table top at z = 0), ``*_palm`` the gripper's palm
frame. Units are SI: metres, radians, seconds, kilograms.
"""

from __future__ import annotations

import dataclasses
import enum
import json
from typing import Any

import numpy as np

# Failures that depend on how a trial was run (its wall-clock budgets), not only on what it is: like errors, they are
# not kept as finished, and the next run of the suite tries them again.
RERUN_FAILURES = ("generator_timeout", "solver_timeout")


class FailureReason(enum.StrEnum):
    """The closed set of reasons a trial fails (``error:<type>`` carries an exception class name)."""

    IK_UNREACHABLE = "ik_unreachable"
    COLLISION_ON_APPROACH = "collision_on_approach"
    NO_CONTACT = "no_contact"
    SLIPPED = "slipped"
    SIM_UNSTABLE = "sim_unstable"
    GENERATOR_EMPTY = "generator_empty"
    # A plugin's output broke its interface (egbench.trial.checks) or a call ran past its budget
    # (propose_timeout_s, solve_timeout_s); the detail names the plugin and what was wrong.
    GENERATOR_INVALID = "generator_invalid"
    SOLVER_INVALID = "solver_invalid"
    GENERATOR_TIMEOUT = "generator_timeout"
    SOLVER_TIMEOUT = "solver_timeout"
    UNSUPPORTED_GRIPPER = "unsupported_gripper"  # the generator's method cannot represent this hand (UniGrasp: RUTH)
    MOVED_BY_FORCE = "moved_by_force"  # the external-force test pushed the held object past its tolerance

    @staticmethod
    def error(exc: BaseException) -> str:
        return f"error:{type(exc).__name__}"


@dataclasses.dataclass
class ExecutionOutcome:
    """What the simulator observed while executing a plan (judged by ``egbench.judge``)."""

    object_displacement_on_approach_m: float
    fingers_in_contact_after_close: int
    fingers_in_contact_at_end: int
    object_lift_m: float  # rise of the object's lowest point above the table at the end of the hold
    unstable: bool
    achieved_tips_world: np.ndarray  # (N, 3) fingertips after closing
    sim_steps: int
    trace: dict[str, Any] = dataclasses.field(default_factory=dict)  # time series for the recorder
    # (N,) each finger's normal force on the object at the end of the approach, before closing (N): a finger already
    # pressing there met the object on its way and is stopped far from its contact (docs/efficientgrasp.md)
    approach_force_n: np.ndarray | None = None
    # (N, 3) each fingertip where it first touched the object while closing (NaN: never)
    first_touch_world: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 3)))
    # the external-force test (judge ``force_test``): the object's displacement (m) and rotation (rad) from where the
    # test began, at its end or the largest (``force_check``); None: no force test ran
    force_moved_m: float | None = None
    force_turned_rad: float | None = None
    # judge ``lift_pose``: distance (m) and rotation (rad) of the object from its pose before the grasp raised by
    # ``lift_height``
    lift_pose_error: tuple[float, float] | None = None


@dataclasses.dataclass(frozen=True)
class TrialSpec:
    """One trial: the coordinates in a suite's product and the seed derived from them."""

    suite: str
    simulator: str
    gripper: str
    arm: str
    generator: str
    ik_solver: str
    object_set: str
    object_name: str
    trial_index: int
    seed: int
    suite_seed: int
    protocol: dict[str, Any]
    plugin_options: dict[str, dict[str, Any]]
    # How the trial is run, not what it gives (``ProtocolSettings.run_limits``): carried to the worker, not in the id.
    run_limits: dict[str, Any] = dataclasses.field(default_factory=dict)

    @property
    def trial_id(self) -> str:
        """Stable, filename-safe id: the coordinates plus a short hash of everything else but the run limits."""
        import hashlib

        identity = dataclasses.asdict(self)
        identity.pop("run_limits")
        digest = hashlib.sha256(json.dumps(identity, sort_keys=True, separators=(",", ":")).encode()).hexdigest()[:10]
        obj = self.object_name.replace("/", "-")
        return (
            f"{self.simulator}.{self.gripper}.{self.generator}.{self.ik_solver}."
            f"{self.object_set}-{obj}.{self.trial_index:03d}.{digest}"
        )

    def canonical_json(self) -> str:
        return json.dumps(dataclasses.asdict(self), sort_keys=True, separators=(",", ":"))

    @staticmethod
    def from_json(text: str) -> TrialSpec:
        return TrialSpec(**json.loads(text))


@dataclasses.dataclass
class TrialResult:
    """One finished trial, as stored: success, failure reason, scores, timings."""

    trial_id: str
    spec: TrialSpec
    success: bool
    failure: str | None
    gqs: float | None
    ik_error_mm: float | None  # mean per-finger distance between achieved fingertip and target
    ik_residual_mm: float | None  # the solver's own prediction of that
    timings_s: dict[str, float]
    recording: str | None
    backend: dict[str, Any]
    details: dict[str, Any] = dataclasses.field(default_factory=dict)
    # The plugin code that made it (egbench.results.fingerprint): distribution, version, source hash per plugin.
    plugins: dict[str, Any] = dataclasses.field(default_factory=dict)

    def payload_json(self) -> str:
        payload = dataclasses.asdict(self)
        payload.pop("spec")
        return json.dumps(payload, sort_keys=True, default=_json_default)


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON-serialisable: {type(value).__name__}")
