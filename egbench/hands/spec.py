"""The ``gripper.yaml`` schema: fingers, palm, actuators, couplings and closed loops, validated by pydantic."""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, ValidationInfo, field_validator, model_validator

MAX_LENGTH = 10.0  # m: no coordinate of a hand lies further out than this (a typo or a unit slip, never a gripper)
Coordinate = Annotated[float, Field(ge=-MAX_LENGTH, le=MAX_LENGTH)]
Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
Point3 = Annotated[list[Coordinate], Field(min_length=3, max_length=3)]


def _non_zero(value: list[float]) -> list[float]:
    if not any(value):
        raise ValueError(f"a direction must not be zero, got {value}")
    length = math.hypot(*value)
    if not 1e-6 <= length <= 1e6:  # numerically zero, or so long that squaring it overflows
        raise ValueError(f"a direction's length must lie within [1e-6, 1e6] (it is normalised), got {value}")
    return value


Direction = Annotated[Vec3, AfterValidator(_non_zero)]


class _Strict(BaseModel):
    # NaN and infinity are refused everywhere: they would pass validation and fail every trial far from the field.
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class FingerSpec(_Strict):
    name: str
    link: str = Field(description="link that carries the fingertip")
    tip: Point3 = Field(description="fingertip contact point in that link's frame (m)")
    pad_normal: Direction = Field(description="unit direction the fingertip pad faces, in that link's frame")


class ActuatorSpec(_Strict):
    name: str
    joint: str = Field(description="the joint this actuator drives directly")
    range: Annotated[list[float], Field(min_length=2, max_length=2)]
    open: float = Field(description="value in the open (pre-grasp) configuration")
    squeeze: float = Field(0.0, ge=0, description="how far past the IK target the actuator closes (rad or m)")
    max_force: float = Field(5.0, gt=0, description="force/torque limit of the drive (N or N·m)")
    kp: float = Field(20.0, gt=0, description="position gain of the drive")
    grip_force: float | None = Field(
        None,
        gt=0,
        description="force/torque it squeezes with once its fingers touch, when the protocol closes until contact "
        "(N or N·m; default max_force)",
    )
    approach_margin: float | None = Field(
        None, gt=0, description="how far past the plan, towards open, it opens for the approach (default: to open)"
    )
    preshape: bool = Field(
        False, description="set to the planned value before the approach (e.g. spread), instead of closing"
    )
    workspace_range: Annotated[list[float], Field(min_length=2, max_length=2)] | None = Field(
        None,
        description="the part of range the grasp workspace samples (signatures, the rigid alignment, the labels' "
        "rows; default the whole range): a hand whose digits pass each other beyond some flexion, their pads then "
        "facing away, samples only where they can still grasp. The IK and the closing still use the whole range",
    )

    @model_validator(mode="after")
    def _range_ordered(self) -> ActuatorSpec:
        lo, hi = self.range
        if not lo < hi:
            raise ValueError(f"range must be [low, high] with low < high, got {self.range}")
        if not lo <= self.open <= hi:
            raise ValueError(f"open={self.open} lies outside range {self.range}")
        return self

    @field_validator("workspace_range")
    @classmethod
    def _within_range(cls, value: list[float] | None, info: ValidationInfo) -> list[float] | None:
        lo, hi = info.data.get("range", (-math.inf, math.inf))
        if value is not None and not lo <= value[0] < value[1] <= hi:
            raise ValueError(f"must be [low, high] with low < high inside range {[lo, hi]}, got {value}")
        return value


class CouplingSpec(_Strict):
    joint: str
    actuator: str
    a: float = 1.0
    b: float = 0.0


class ClosedLoopSpec(_Strict):
    link_a: str
    point_a: Point3
    link_b: str
    point_b: Point3


class PalmSpec(_Strict):
    link: str
    xyz: Point3 = [0.0, 0.0, 0.0]
    rpy: Vec3 = [0.0, 0.0, 0.0]
    approach: Direction = Field([0.0, 0.0, 1.0], description="approach axis in the palm frame (towards the object)")


PalmPoint = Literal["palm", "tip_plane"]  # the rigid alignment's virtual palm point (egbench.grasp.reach)


class PlanningSpec(_Strict):
    """Planner settings that belong to the hand, not to a suite: each used where the suite's planner settings
    leave it unset (``egbench.grasp.planning.PlanSettings``), by the IK and the dataset's labels alike."""

    palm_point: PalmPoint | None = Field(
        None,
        description="the rigid alignment's virtual palm point (PlanSettings.palm_point): 'tip_plane' for a hand "
        "whose fingertips do not lie in a plane across the approach (a thumb opposing a row of fingers)",
    )


class GripperSpec(_Strict):
    name: str = Field(pattern=r"^[a-z][a-z0-9_]*$")
    description: str = Field(description="URDF file, relative to the gripper folder (or absolute)")
    source: str = "authored"
    palm: PalmSpec
    fingers: list[FingerSpec] = Field(min_length=1)
    actuators: list[ActuatorSpec] = Field(min_length=1)
    couplings: list[CouplingSpec] = []
    closed_loops: list[ClosedLoopSpec] = []
    friction: float = Field(1.0, gt=0)
    planning: PlanningSpec = PlanningSpec()
    kind: Literal["urdf"] = "urdf"

    @model_validator(mode="after")
    def _names_consistent(self) -> GripperSpec:
        actuators = {a.name for a in self.actuators}
        for i, c in enumerate(self.couplings):
            if c.actuator not in actuators:
                raise ValueError(f"couplings[{i}].actuator {c.actuator!r} is not an actuator: {sorted(actuators)}")
        driven = [a.joint for a in self.actuators] + [c.joint for c in self.couplings]
        dupes = sorted({j for j in driven if driven.count(j) > 1})
        if dupes:
            raise ValueError(f"joints driven twice (by an actuator or coupling): {dupes}")
        return self
