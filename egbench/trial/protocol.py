"""The trial protocol (DESIGN §4), written once for every backend.

settle → observe → propose → IK → execute (pre-grasp, then the protocol's phases) → judge; ``run_trials`` executes
one plan under several protocols.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from egbench.config.presets import ProtocolSettings
from egbench.config.seeding import derive_seed
from egbench.errors import UnsupportedGripperError
from egbench.geometry import apply
from egbench.grasp.metrics import gqs, object_frame
from egbench.hands.arm import Arm
from egbench.hands.gripper import Gripper
from egbench.interfaces import ContactGenerator, ContactSet, IKSolver, Scene, point_scores_of
from egbench.objects.asset import ObjectAsset
from egbench.trial.budget import CallTimeout, call_budget
from egbench.trial.checks import InvalidPluginOutput, check_contact_sets
from egbench.trial.execute import execute
from egbench.trial.judge import judge
from egbench.trial.observe import settle_and_observe, settle_placement
from egbench.trial.plan import plan_grasp
from egbench.trial.timing import timed
from egbench.trial.trace import Trace
from egbench.trial.types import ExecutionOutcome, FailureReason, TrialSpec


def run_trial(
    spec: TrialSpec,
    scene: Scene,
    gripper: Gripper,
    asset: ObjectAsset,
    generator: ContactGenerator,
    ik: IKSolver,
    settings: ProtocolSettings,
    record: bool,
    arm: Arm | None = None,
) -> dict[str, Any]:
    """Run one trial; returns the judged result fields plus what the recorder needs."""
    return run_trials([spec], scene, gripper, asset, generator, ik, [settings], record, arm)[0]


def run_trials(
    specs: list[TrialSpec],
    scene: Scene,
    gripper: Gripper,
    asset: ObjectAsset,
    generator: ContactGenerator,
    ik: IKSolver,
    settings: list[ProtocolSettings],
    record: bool,
    arm: Arm | None = None,
) -> list[dict[str, Any]]:
    """One trial under several protocols (``specs[i]`` run under ``settings[i]``; they differ in the protocol only):
    the placement, the observation and the plan once, then the plan executed under each protocol, the scene reset
    to the same placement and settled again before each after the first. The protocols must agree on everything
    but their execution (``ProtocolSettings.plan_settings``), so each protocol's result is the one it gives alone."""
    first = settings[0]
    for other in settings[1:]:
        if other.plan_settings() != first.plan_settings():
            raise ValueError(f"protocols {first.name} and {other.name} differ in what they observe or plan with")
    planned = _plan(specs[0], scene, gripper, asset, generator, ik, first, arm)
    results = []
    for i, (spec, protocol) in enumerate(zip(specs, settings, strict=True)):
        out = {**planned, "timings_s": dict(planned["timings_s"])}
        out["trace"] = Trace(scene, asset, protocol.record_dt if record else None)
        if "failure" in out:  # the trial ended before execution: the same for every protocol
            results.append(out)
            continue
        reset = i > 0
        results.append(_execute(spec, scene, gripper, asset, protocol, record, out, reset))
    return results


def _plan(
    spec: TrialSpec,
    scene: Scene,
    gripper: Gripper,
    asset: ObjectAsset,
    generator: ContactGenerator,
    ik: IKSolver,
    settings: ProtocolSettings,
    arm: Arm | None,
) -> dict[str, Any]:
    """Settle, observe, propose and plan; with ``failure`` where the trial ends before anything is executed."""
    timings: dict[str, float] = {}
    plugin_rng = np.random.default_rng(derive_seed(spec.seed, spec.gripper, spec.generator, spec.ik_solver))
    out: dict[str, Any] = {"timings_s": timings, "sets": [], "cloud": None, "plan": None}

    cloud, T_object_world = settle_and_observe(scene, asset, settings, spec.seed, timings)
    # The cloud as seen with the object at this pose, at this simulated time (the recording's frame for it).
    out.update(cloud=cloud, object_pose=T_object_world, observed_at_s=scene.time)
    if len(cloud.points) == 0:
        return {**out, "failure": FailureReason.GENERATOR_EMPTY, "detail": "object not visible to the camera"}
    try:
        with timed(timings, "propose"), call_budget(settings.propose_timeout_s):
            proposed = generator.propose(cloud, gripper, plugin_rng)
        # for the recording only (a generator's optional ``Proposals``), read before the check rebuilds the list
        out["point_scores"] = point_scores_of(proposed)
        sets = check_contact_sets(proposed, gripper)
    except UnsupportedGripperError as exc:
        return {**out, "failure": FailureReason.UNSUPPORTED_GRIPPER, "detail": str(exc)}
    except CallTimeout as exc:
        detail = f"contact generator {spec.generator!r}: propose {exc} (propose_timeout_s)"
        return {**out, "failure": FailureReason.GENERATOR_TIMEOUT, "detail": detail}
    except InvalidPluginOutput as exc:
        return {
            **out,
            "failure": FailureReason.GENERATOR_INVALID,
            "detail": f"contact generator {spec.generator!r}: {exc}",
        }
    out["sets"] = sets
    if not sets:
        return {**out, "failure": FailureReason.GENERATOR_EMPTY}
    # GQS in the object's true frame (gqs_centre: the mesh's mean or the centre of mass), not the partial cloud's:
    # the same contacts score the same from any view.
    centre, scale = object_frame(apply(T_object_world, asset.vertices), T_object_world, settings.gqs_centre)

    def set_score(contact_set: ContactSet) -> float:
        return float(gqs(contact_set.points[None], contact_set.normals[None], centre, scale)[0])

    try:
        with timed(timings, "ik"):
            contact_set, plan, arm_ok = plan_grasp(sets, gripper, ik, cloud, settings, arm, set_score)
    except CallTimeout as exc:
        detail = f"IK solver {spec.ik_solver!r}: solve {exc} (solve_timeout_s)"
        return {**out, "failure": FailureReason.SOLVER_TIMEOUT, "detail": detail}
    except InvalidPluginOutput as exc:
        return {**out, "failure": FailureReason.SOLVER_INVALID, "detail": f"IK solver {spec.ik_solver!r}: {exc}"}
    set_gqs = set_score(contact_set)
    out.update(executed=contact_set, plan=plan, proposed_gqs=set_gqs, generator_score=contact_set.score)
    out["ik_residual_mm"] = float(plan.residual_per_finger.mean() * 1000)
    if not plan.reachable:
        return {**out, "failure": FailureReason.IK_UNREACHABLE, "detail": "the hand cannot reach the contacts"}
    if not arm_ok:
        return {**out, "failure": FailureReason.IK_UNREACHABLE, "detail": f"the {arm.name} cannot reach the wrist"}
    out["gqs"] = set_gqs  # the GQS of executed sets only, as the paper reports it
    return out


def _execute(
    spec: TrialSpec,
    scene: Scene,
    gripper: Gripper,
    asset: ObjectAsset,
    settings: ProtocolSettings,
    record: bool,
    out: dict[str, Any],
    reset: bool,
) -> dict[str, Any]:
    """The planned trial ``out`` executed and judged under ``settings``; with ``reset`` the scene is first put back
    to the trial's settled placement (another protocol executed the plan before). A force test with
    ``force_regrasp`` executes the plan once per direction from the settled placement, until one fails."""
    timings, plan, trace = out["timings_s"], out["plan"], out["trace"]
    force_test = "force_test" in settings.phases
    episodes: list[list[str] | None] = (
        [[d] for d in settings.force_directions] if force_test and settings.force_regrasp else [None]
    )
    outcome: ExecutionOutcome | None = None
    steps, moved, turned = 0, 0.0, 0.0
    for k, directions in enumerate(episodes):
        if reset or k > 0:
            with timed(timings, "reset"):
                settle_placement(scene, asset, settings, spec.seed)
            trace.restart()
        with timed(timings, "execute"):
            outcome = execute(scene, gripper, asset, plan, settings, trace, directions)
        steps += outcome.sim_steps
        moved = max(moved, outcome.force_moved_m or 0.0)
        turned = max(turned, outcome.force_turned_rad or 0.0)
        if judge(outcome, gripper, settings) is not None:
            break
    assert outcome is not None
    if force_test and outcome.force_moved_m is not None:
        outcome = dataclasses.replace(outcome, sim_steps=steps, force_moved_m=moved, force_turned_rad=turned)
    else:
        outcome = dataclasses.replace(outcome, sim_steps=steps)
    out["outcome"] = outcome
    # plan error: the model's fingertips for the plan against the targets (the solver's residual); contact error:
    # where each finger first touched against its target (fingers that never touched left out); v1's IK error:
    # the fingertips after the squeeze, which mixes both with overshoot and blocked fingers.
    out["plan_error_mm"] = out["ik_residual_mm"]
    touched = ~np.isnan(outcome.first_touch_world[:, 0])
    if touched.any():
        gap = np.linalg.norm(outcome.first_touch_world[touched] - plan.targets_world[touched], axis=1)
        out["contact_error_mm"] = float(gap.mean() * 1000)
    if settings.ik_error == "first_touch":
        out["ik_error_mm"] = out.get("contact_error_mm")
    else:
        out["ik_error_mm"] = float(
            np.linalg.norm(outcome.achieved_tips_world - plan.targets_world, axis=1).mean() * 1000
        )
    return {**out, "failure": judge(outcome, gripper, settings)}
