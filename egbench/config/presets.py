"""Trial-protocol presets: versioned, closed settings (a changed success rule is a new ``-vN``)."""

from __future__ import annotations

from typing import Annotated, Any, ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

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

Phase = Literal["approach", "close", "squeeze", "lift", "hold", "force_test"]
DEFAULT_PHASES: tuple[str, ...] = ("approach", "close", "squeeze", "lift", "hold")
ALL_PHASES: tuple[str, ...] = (*DEFAULT_PHASES, "force_test")
EXECUTION_PHYSICS = ("object_gravity", "object_load_accel", "execution_mass", "execution_density", "execution_friction")
# The phases, judge and force test of a protocol (issue 18's presets): added after v2, and execution-only.
EXECUTION_PHASES = (
    "phases",
    "judge",
    "lift_hold_s",
    "force_accel",
    "force_directions",
    "force_s",
    "force_regrasp",
    "force_check",
    "pose_tolerance_m",
    "pose_tolerance_deg",
)


class CameraSettings(BaseModel):
    model_config = _FINITE
    eye: list[Coordinate] = Field([1.0, 0.0, 0.6], min_length=3, max_length=3)
    target: list[Coordinate] = Field([0.5, 0.0, 0.0], min_length=3, max_length=3)
    fovy_deg: float = Field(45.0, gt=0, lt=180)
    width: int = Field(640, ge=16, le=MAX_PIXELS)
    height: int = Field(480, ge=16, le=MAX_PIXELS)


class ProtocolSettings(Versioned):
    """Everything that decides a trial's outcome. Times in seconds (simulated), lengths in metres.

    Fields in ``ADDED`` came with ``efficientgrasp-v2`` and the other benchmarks' presets (issue 18); their defaults
    are v1's behaviour, and a protocol dumps without those it leaves at their default (its trials keep their ids)."""

    ADDED: ClassVar[tuple[str, ...]] = (
        "closing",
        "grip_travel",
        "collision_rule",
        "executed_set",
        "executed_top_k",
        "gqs_centre",
        "object_mass",
        "ik_error",
        *EXECUTION_PHYSICS,
        *EXECUTION_PHASES,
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
    # --- the execution's phases and judge, and the physics it runs under (issue 18: other benchmarks' protocols) ---
    phases: list[Phase] = Field(
        list(DEFAULT_PHASES),
        min_length=2,
        description="the execution's phases in order, from approach, close, squeeze, lift, hold, force_test "
        "(approach and close first, the rest in that order)",
    )
    judge: Literal["lifted", "force_test", "lift_pose"] = Field(
        "lifted",
        description="'lifted': the object's lowest point success_height above the table with min_fingers touching; "
        "'force_test': the object moved at most pose_tolerance_m (and turned at most pose_tolerance_deg) under the "
        "force test; 'lift_pose': the object within pose_tolerance_m / _deg of where the lift should have taken it",
    )
    object_gravity: bool = Field(
        True, description="gravity on the object while the plan executes (off: it floats, as in zero-gravity tests)"
    )
    object_load_accel: list[Coordinate] = Field(
        [0.0, 0.0, 0.0],
        min_length=3,
        max_length=3,
        description="a constant force of the object's mass times this (m/s², world frame) on its centre of mass "
        "while the plan executes (DexGraspBench's tabletop test: gravity off and 10·m N downwards)",
    )
    execution_mass: float | None = Field(
        None, gt=0, le=1000, description="the object's mass (kg) while the plan executes; null: the observed mass"
    )
    execution_density: float | None = Field(
        None,
        gt=0,
        le=100_000,
        description="the object's mass while the plan executes as its hull's volume times this (kg/m³); null: the "
        "observed mass",
    )
    execution_friction: float | None = Field(
        None,
        gt=0,
        le=100,
        description="the hand-object friction coefficient while the plan executes (egbench's pair rule gives the "
        "object the coefficient that makes it); null: the object set's",
    )
    lift_hold_s: SimSeconds = Field(
        0.0, ge=0, description="force_test: seconds the lifted grasp rests before the first force"
    )
    force_accel: float = Field(
        0.0,
        ge=0,
        le=1000,
        description="force_test: the force's size as the object's mass times this (m/s²; D(R,O): 0.5, "
        "DexGraspBench: 10)",
    )
    force_directions: list[Literal["+x", "-x", "+y", "-y", "+z", "-z"]] = Field(
        ["+x", "+y", "+z", "-x", "-y", "-z"], min_length=1, description="force_test: world axes, in this order"
    )
    force_s: SimSeconds = Field(1.0, gt=0, description="force_test: seconds each direction's force acts")
    force_regrasp: bool = Field(
        False,
        description="force_test: each direction from a fresh grasp (the scene reset to the trial's placement and the "
        "plan executed again; DexGraspBench) instead of one after another on the same grasp (D(R,O))",
    )
    force_check: Literal["end", "throughout"] = Field(
        "end",
        description="force_test: the object's displacement from where the test began, at its end (D(R,O)) or at "
        "every control tick (DexGraspBench's early stop)",
    )
    pose_tolerance_m: Length = Field(0.02, gt=0, description="force_test / lift_pose: largest displacement (m)")
    pose_tolerance_deg: float | None = Field(
        None, gt=0, le=180, description="force_test / lift_pose: largest rotation (degrees); null: not judged"
    )

    @model_validator(mode="after")
    def _phases_in_order(self) -> ProtocolSettings:
        order = [p for p in ALL_PHASES if p in self.phases]
        if self.phases != order or self.phases[:2] != ["approach", "close"]:
            raise ValueError(f"phases {self.phases}: approach and close first, then in the order {list(ALL_PHASES)}")
        if (self.judge == "force_test") != ("force_test" in self.phases):
            raise ValueError("judge 'force_test' and the force_test phase go together")
        if self.execution_mass is not None and self.execution_density is not None:
            raise ValueError("execution_mass and execution_density: give one")
        return self

    def execution_settings(self) -> dict[str, Any]:
        """What may differ between the protocols one plan is executed under (a list ``protocol:``): the settings
        read only once the plan exists (``EXECUTION``)."""
        return self.model_dump(mode="json", include=set(EXECUTION))

    def plan_settings(self) -> dict[str, Any]:
        """What decides the placement, the settling, the observed cloud and the plan: the same for every protocol
        of a list, so that one plan serves them all."""
        return self.model_dump(mode="json", exclude=set(EXECUTION) | set(RUN_LIMITS) | {"name"})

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

# Settings read only once the plan exists (execute and judge): the protocols of a list ``protocol:`` may differ in
# these and nothing else, so one placement, one observation and one plan serve them all (egbench.trial.protocol).
EXECUTION = frozenset(
    {
        "approach_s",
        "close_s",
        "squeeze_s",
        "lift_s",
        "hold_s",
        "control_dt",
        "record_dt",
        "approach_displacement_limit",
        "success_height",
        "min_fingers",
        "closing",
        "grip_travel",
        "collision_rule",
        "ik_error",
        *EXECUTION_PHYSICS,
        *EXECUTION_PHASES,
    }
)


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
# Other benchmarks' trial protocols (issue 18; docs/protocols.md says where every number comes from). Each observes
# and plans as efficientgrasp-v2 does, so one plan is executed under any of them (a list ``protocol:``); what they
# change is the execution's physics, its phases and its judge.
PRESETS.update(
    {
        # D(R,O)-Grasp's Isaac Gym validator: gravity off, friction 3, density 500 kg/m³; after the grasp a force of
        # 0.5 × the object's mass (in N: 0.5 m/s²) along +x, +y, +z, -x, -y, -z for 1 s each, one after another;
        # success when the object ends within 2 cm of where the forces began. egbench lifts the grasp 10 cm first
        # (D(R,O) has no table).
        "dro-force-v1": {
            **PRESETS["efficientgrasp-v2"],
            "object_gravity": False,
            "execution_density": 500.0,
            "execution_friction": 3.0,
            "phases": ["approach", "close", "squeeze", "lift", "force_test"],
            "judge": "force_test",
            "force_accel": 0.5,
            "force_directions": ["+x", "+y", "+z", "-x", "-y", "-z"],
            "force_s": 1.0,
            "force_check": "end",
            "pose_tolerance_m": 0.02,
        },
        # DexGraspBench's force-closure test (`main` branch): gravity off, object 100 g, friction 0.6; for each of
        # -x, +x, -y, +y, -z, +z a fresh grasp, then 10 × the mass (N) for 2 s; success when the object stays within
        # 5 cm and 15° throughout every direction. egbench lifts the grasp 10 cm first (the benchmark has no table).
        "dexgraspbench-fc-v1": {
            **PRESETS["efficientgrasp-v2"],
            "object_gravity": False,
            "execution_mass": 0.1,
            "execution_friction": 0.6,
            "phases": ["approach", "close", "squeeze", "lift", "force_test"],
            "judge": "force_test",
            "force_accel": 10.0,
            "force_directions": ["-x", "+x", "-y", "+y", "-z", "+z"],
            "force_s": 2.0,
            "force_regrasp": True,
            "force_check": "throughout",
            "pose_tolerance_m": 0.05,
            "pose_tolerance_deg": 15.0,
        },
        # DexGraspBench's tabletop lift (`main` branch): object 100 g, friction 0.6, gravity replaced by 10 × the mass
        # (N) downwards; grasp, squeeze, lift 10 cm in 0.4 s, no hold; success when the object is within 5 cm and 15°
        # of where the lift should have taken it.
        "dexgraspbench-lift-v1": {
            **PRESETS["efficientgrasp-v2"],
            "object_gravity": False,
            "object_load_accel": [0.0, 0.0, -10.0],
            "execution_mass": 0.1,
            "execution_friction": 0.6,
            "phases": ["approach", "close", "squeeze", "lift"],
            "judge": "lift_pose",
            "lift_s": 0.4,
            "hold_s": 0.0,
            "pose_tolerance_m": 0.05,
            "pose_tolerance_deg": 15.0,
        },
    }
)


def resolve_protocol(preset: str, overrides: dict[str, Any] | None = None) -> ProtocolSettings:
    if preset not in PRESETS:
        raise ConfigError(f"unknown protocol preset {preset!r}; known: {', '.join(PRESETS)}")
    if overrides and "name" in overrides:
        raise ConfigError("overrides.name: the protocol is chosen by `protocol:`, not overridden")
    return ProtocolSettings.model_validate({**PRESETS[preset], **(overrides or {}), "name": preset})
