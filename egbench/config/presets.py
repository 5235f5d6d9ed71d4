"""Trial-protocol presets: versioned, closed settings (a changed success rule is a new ``-vN``)."""

from __future__ import annotations

from typing import Annotated, Any, ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field

from egbench.config.versioned import Versioned
from egbench.errors import ConfigError

# Bounds that no sensible protocol comes near: a value past one is a typo or a unit slip (``hold_s: 1e7``), and
# NaN or infinity is refused everywhere, so every such value is one line at validation instead of a failed trial.
MAX_SIM_S = 600.0  # simulated seconds of any one phase
MAX_LENGTH = 10.0  # metres
MAX_PIXELS = 8192
SimSeconds = Annotated[float, Field(le=MAX_SIM_S)]
Length = Annotated[float, Field(le=MAX_LENGTH)]
Coordinate = Annotated[float, Field(ge=-MAX_LENGTH, le=MAX_LENGTH)]
_FINITE = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class CameraSettings(BaseModel):
    model_config = _FINITE
    eye: list[Coordinate] = Field([1.0, 0.0, 0.6], min_length=3, max_length=3)
    target: list[Coordinate] = Field([0.5, 0.0, 0.0], min_length=3, max_length=3)
    fovy_deg: float = Field(45.0, gt=0, lt=180)
    width: int = Field(640, ge=16, le=MAX_PIXELS)
    height: int = Field(480, ge=16, le=MAX_PIXELS)


class ProtocolSettings(Versioned):
    """Everything that decides a trial's outcome. Times in seconds (simulated), lengths in metres.

    Fields in ``ADDED`` came with ``efficientgrasp-v2``; their defaults are v1's behaviour, and a v1 protocol dumps
    without them (its trials keep their ids)."""

    ADDED: ClassVar[tuple[str, ...]] = (
        "closing",
        "grip_travel",
        "collision_rule",
        "executed_set",
        "executed_top_k",
        "gqs_centre",
        "object_mass",
        "ik_error",
    )
    model_config = _FINITE
    name: str = "efficientgrasp-v1"
    camera: CameraSettings = CameraSettings()
    cloud_points: int = Field(2048, ge=16, le=1_000_000, description="points in the observed cloud (paper: 2048)")
    placement_centre: list[Coordinate] = Field([0.5, 0.0], min_length=2, max_length=2)
    placement_radius: Length = Field(0.05, ge=0)
    random_orientation: bool = True
    stable_rest: bool = Field(
        True,
        description="orient the object in one of its stable rest poses (drawn by their probabilities) with a random "
        "yaw, instead of any orientation: it lands at rest, in the same pose in every backend",
    )
    drop_height: Length = Field(0.01, ge=0, description="gap below the object's lowest point when dropped")
    settle_max_s: SimSeconds = Field(2.0, gt=0)
    settle_speed: float = Field(0.005, gt=0, description="settled when slower than this (m/s)")
    ik_attempts: int = Field(16, ge=1, le=10_000, description="ranked contact sets tried by the IK solver, best first")
    pregrasp_distance: Length = Field(0.08, ge=0, description="palm stand-off along the contact-plane normal")
    approach_s: SimSeconds = Field(0.6, gt=0)
    close_s: SimSeconds = Field(0.6, gt=0)
    squeeze_s: SimSeconds = Field(0.3, ge=0)
    lift_height: Length = Field(0.10, gt=0)
    lift_s: SimSeconds = Field(1.0, gt=0)
    hold_s: SimSeconds = Field(5.0, ge=0)
    control_dt: SimSeconds = Field(0.01, gt=0, description="period of wrist and finger commands")
    record_dt: SimSeconds = Field(0.02, gt=0, description="period of recorded frames")
    approach_displacement_limit: Length = Field(0.02, gt=0, description="object pushed further = collision")
    success_height: Length = Field(0.05, gt=0, description="object's lowest point above the table at the end")
    min_fingers: int = Field(2, ge=1, description="fingers touching the object at the end (capped at N)")
    closing: Literal["past_plan", "until_contact"] = Field(
        "past_plan",
        description="'past_plan': every actuator is servoed to the plan plus its squeeze; 'until_contact': each "
        "closes on at the plan's speed (up to grip_travel past the plan) until all its fingers touch, then squeezes "
        "with its grip_force (gripper.yaml)",
    )
    grip_travel: float = Field(
        0.5,
        ge=0,
        le=100,
        description="'until_contact': how far past the plan a finger may close, as a share of open→plan",
    )
    collision_rule: Literal["end_of_approach", "failed_and_pushed"] = Field(
        "end_of_approach",
        description="'end_of_approach': the object moved more than approach_displacement_limit by the end of the "
        "approach fails the trial; 'failed_and_pushed': the largest displacement during the approach names the "
        "reason of a trial that fails anyway (a grasp that lifts is a success)",
    )
    executed_set: Literal["first_reachable", "best_gqs"] = Field(
        "first_reachable",
        description="'first_reachable': the first set in generator order the hand and arm reach; 'best_gqs': the "
        "best by GQS among the first executed_top_k reachable ones (DESIGN §4)",
    )
    executed_top_k: int = Field(4, ge=1, le=10_000, description="'best_gqs': reachable sets compared")
    gqs_centre: Literal["mesh_mean", "centre_of_mass"] = Field(
        "mesh_mean",
        description="point GQS torques are taken about: the mean of the mesh vertices, or the object frame's origin "
        "(its centre of mass)",
    )
    ik_error: Literal["after_squeeze", "first_touch"] = Field(
        "after_squeeze",
        description="what a result's ik_error_mm measures per finger: the fingertip after the squeeze against its "
        "target (mixes IK error with overshoot and blocked fingers), or where the finger first touched the object "
        "(the contact error; the plan error is ik_residual_mm)",
    )
    object_mass: Literal["density", "object_set"] = Field(
        "density",
        description="'density': the hull at 400 kg/m³ (clipped to 30-600 g); 'object_set': the mass the object set "
        "knows (YCB's URDFs), else the density's",
    )
    trial_timeout_s: float = Field(
        600.0,
        gt=0,
        le=7 * 24 * 3600,
        description="wall-clock seconds a trial may run before it is stopped (its pool or Ray worker killed; with "
        "--workers 1 a signal stops it in the process) and stored as error:timeout (run again next time, like "
        "every error)",
    )

    propose_timeout_s: float = Field(
        120.0,
        gt=0,
        le=7 * 24 * 3600,
        description="wall-clock seconds one contact generator `propose` call may take; past it the call is "
        "interrupted and the trial stored as generator_timeout (a run limit: run again next time, like an error)",
    )
    solve_timeout_s: float = Field(
        60.0,
        gt=0,
        le=7 * 24 * 3600,
        description="wall-clock seconds one IK solver `solve` call may take (each ranked set is one call); past it "
        "the trial is stored as solver_timeout (a run limit, as propose_timeout_s)",
    )

    def run_limits(self) -> dict[str, Any]:
        """The ``RUN_LIMITS`` settings, as JSON: they travel with a trial to its worker, outside its id."""
        return self.model_dump(mode="json", include=set(RUN_LIMITS))

    def identity(self) -> dict[str, Any]:
        """The settings that decide what a trial gives, as JSON: a trial's spec and so its id. Limits on how a trial
        is run (``RUN_LIMITS``) are left out: raising one keeps every finished trial and its id."""
        return self.model_dump(mode="json", exclude=set(RUN_LIMITS))


# Settings that bound how a trial is run, not what it gives: a trial that finishes within them gives the same result
# whatever they are, and one that does not is an error, which is never kept as finished.
# The per-call budgets are limits too: a plugin that answers within its budget gives the same trial whatever the
# budget, and a call past it is stored as generator_timeout / solver_timeout, which, like an error, is not kept as
# finished (RERUN_FAILURES): the next run tries it again, under whatever budget it then has.
RUN_LIMITS = frozenset({"trial_timeout_s", "propose_timeout_s", "solve_timeout_s"})


PRESETS: dict[str, dict[str, Any]] = {
    "efficientgrasp-v1": {},
    # Execution fidelity (issue 11): fingers close until they touch and squeeze with a set force, a pushed object
    # fails only a grasp that does not lift, the executed set is the best by GQS of the reachable top k, GQS about
    # the centre of mass, the object set's masses.
    "efficientgrasp-v2": {
        "closing": "until_contact",
        "collision_rule": "failed_and_pushed",
        "executed_set": "best_gqs",
        "gqs_centre": "centre_of_mass",
        "object_mass": "object_set",
        "ik_error": "first_touch",
    },
}


def resolve_protocol(preset: str, overrides: dict[str, Any] | None = None) -> ProtocolSettings:
    if preset not in PRESETS:
        raise ConfigError(f"unknown protocol preset {preset!r}; known: {', '.join(PRESETS)}")
    if overrides and "name" in overrides:
        raise ConfigError("overrides.name: the protocol is chosen by `protocol:`, not overridden")
    return ProtocolSettings.model_validate({**PRESETS[preset], **(overrides or {}), "name": preset})
