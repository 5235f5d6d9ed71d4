"""Known answers for the small functions every trial goes through: the success rule, the hand's approach and
closing targets, the wrist's path, plan selection, the arm check, Kabsch, the physics clock and the results
summary. Each case is worked out by hand from the function's rule and the gripper folder's numbers."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
from conftest import REPO

from egbench.config.presets import ProtocolSettings, resolve_protocol
from egbench.hands.gripper import Gripper
from egbench.interfaces import ContactSet, GraspPlan, ObjectCloud
from egbench.trial.types import ExecutionOutcome, FailureReason


@pytest.fixture(scope="module")
def jaw() -> Gripper:
    return Gripper.load(REPO / "grippers" / "parallel_jaw")  # one actuator: range [0, 0.045], open 0, squeeze 0.01


@pytest.fixture(scope="module")
def barrett() -> Gripper:
    # spread: preshape, range [0, π], open 0; f1-f3: range [0, 2.443], open 0.3, squeeze 0.25, approach_margin 0.6
    return Gripper.load(REPO / "grippers" / "barrett_bh8_280")


# --- judge --------------------------------------------------------------------------------------------------------
def _outcome(pushed=0.0, after_close=3, at_end=3, lift=0.08, unstable=False) -> ExecutionOutcome:
    return ExecutionOutcome(pushed, after_close, at_end, lift, unstable, np.zeros((3, 3)), 100)


V1 = ProtocolSettings()  # success_height 0.05, min_fingers 2, approach_displacement_limit 0.02, end_of_approach
V2 = resolve_protocol("efficientgrasp-v2")  # collision_rule failed_and_pushed


@pytest.mark.parametrize(
    ("outcome", "settings", "expected"),
    [
        (_outcome(), V1, None),
        (_outcome(lift=0.05), V1, None),  # exactly the success height counts
        (_outcome(lift=0.0499), V1, FailureReason.SLIPPED),
        (_outcome(at_end=1), V1, FailureReason.SLIPPED),  # lifted, but held by one finger: below min_fingers
        (_outcome(after_close=1, at_end=1, lift=0.0), V1, FailureReason.NO_CONTACT),
        (_outcome(after_close=1, at_end=3), V1, FailureReason.NO_CONTACT),  # touched late: not after closing
        (_outcome(unstable=True, pushed=0.5), V1, FailureReason.SIM_UNSTABLE),  # instability first
        (_outcome(pushed=0.021), V1, FailureReason.COLLISION_ON_APPROACH),  # v1: pushed fails even a lift
        (_outcome(pushed=0.02), V1, None),  # the limit itself is not "further"
        (_outcome(pushed=0.021), V2, None),  # v2: a grasp that lifts succeeds though it pushed
        (_outcome(pushed=0.021, lift=0.0), V2, FailureReason.COLLISION_ON_APPROACH),  # pushed names a failure
        (_outcome(pushed=0.001, lift=0.0), V2, FailureReason.SLIPPED),
    ],
)
def test_judge_applies_the_success_rule(barrett, outcome, settings, expected):
    from egbench.trial.judge import judge

    assert judge(outcome, barrett, settings) == expected


def test_judge_caps_min_fingers_at_the_hands_fingers(jaw):
    from egbench.trial.judge import judge

    settings = ProtocolSettings(min_fingers=3)  # the jaw has two fingers: two suffice
    assert judge(_outcome(after_close=2, at_end=2), jaw, settings) is None
    assert judge(_outcome(after_close=2, at_end=1), jaw, settings) == FailureReason.SLIPPED


# --- closing targets and the approach hand ------------------------------------------------------------------------
def test_closing_targets_go_past_the_plan_away_from_open_and_stay_in_range(jaw, barrett):
    np.testing.assert_allclose(jaw.closing_targets(np.array([0.02])), [0.03])  # +squeeze, away from open 0
    np.testing.assert_allclose(jaw.closing_targets(np.array([0.04])), [0.045])  # clipped to the range
    # planned exactly at its open stop (a range end): its contact is planned there, so it closes into the range
    np.testing.assert_allclose(jaw.closing_targets(np.array([0.0])), [0.01])
    planned = np.array([1.0, 1.0, 0.1, 2.4])  # f2 planned below its open 0.3: closes the other way
    np.testing.assert_allclose(barrett.closing_targets(planned), [1.0, 1.25, 0.0, 2.443])
    batch = np.array([[0.01], [0.02]])
    np.testing.assert_allclose(jaw.closing_targets(batch), [[0.02], [0.03]])


def test_closing_directions_close_a_finger_planned_at_its_open_stop_and_no_other_planned_open(jaw, barrett):
    """The until-contact closing moves an actuator its way: towards the plan, away from open. One planned exactly
    at open closes into its range where open is a range end (the batched IK holds such bounds exactly); where open
    lies inside the range (Barrett's f2, open 0.3 of [0, 2.44]) there is no side to close to; a preshape never
    closes."""
    np.testing.assert_array_equal(jaw.closing_directions(np.array([0.0])), [1.0])
    np.testing.assert_array_equal(jaw.closing_directions(np.array([0.02])), [1.0])
    lo, hi = barrett.actuator_ranges.T
    assert lo[2] < barrett.open_actuators[2] < hi[2]
    planned = barrett.open_actuators.copy()
    np.testing.assert_array_equal(barrett.closing_directions(planned), [0.0, 0.0, 0.0, 0.0])
    planned[2] = 0.1  # below its open: closes the other way
    assert barrett.closing_directions(planned)[2] == -1.0


def test_an_actuator_open_at_the_top_of_its_range_and_planned_there_closes_downwards():
    """No built-in hand opens at the top of a range; the rule is the same mirrored: planned at that stop, it closes
    downwards (-1), and its closing target goes down by its squeeze. A preshape there stays put."""
    from types import SimpleNamespace

    from egbench.hands.grasp_policy import closing_directions, closing_targets

    actuators = [
        SimpleNamespace(range=[0.0, 1.0], preshape=False, squeeze=0.1),
        SimpleNamespace(range=[0.0, 1.0], preshape=True, squeeze=0.1),
        SimpleNamespace(range=[0.0, 1.0], preshape=False, squeeze=0.1),
    ]
    spec = SimpleNamespace(actuators=actuators)
    open_actuators, ranges = np.array([1.0, 1.0, 0.5]), np.array([[0.0, 1.0]] * 3)
    planned = np.array([1.0, 1.0, 0.5])  # the third planned at an open inside its range: no side to close to
    np.testing.assert_array_equal(closing_directions(spec, open_actuators, planned), [-1.0, 0.0, 0.0])
    np.testing.assert_allclose(closing_targets(spec, open_actuators, ranges, planned), [0.9, 1.0, 0.5])


def test_pregrasp_actuators_open_by_the_margin_at_most_to_open(jaw, barrett):
    np.testing.assert_allclose(jaw.pregrasp_actuators(np.array([0.03])), [0.0])  # no margin: fully open
    planned = np.array([2.0, 1.5, 0.5, 0.1])
    # spread is a preshape: kept; f1 opens by 0.6 towards 0.3; f2 only to open (0.2 < 0.6); f3 from below open
    np.testing.assert_allclose(barrett.pregrasp_actuators(planned), [2.0, 0.9, 0.3, 0.3])
    np.testing.assert_allclose(barrett.pregrasp_actuators(barrett.open_actuators), barrett.open_actuators)


# --- the wrist's path, the arm check, plan selection -------------------------------------------------------------
def _plan(T=None, residual=0.001, reachable=True, approach=(0.0, 0.0, -1.0)) -> GraspPlan:
    T = np.eye(4) if T is None else T
    return GraspPlan(
        T_palm_world=T,
        actuators=np.array([0.02]),
        targets_world=np.zeros((2, 3)),
        predicted_tips_world=np.zeros((2, 3)),
        residual_per_finger=np.array([residual, residual / 2]),
        reachable=reachable,
        approach_world=np.array(approach),
    )


def test_wrist_path_stands_off_along_the_approach_and_lifts_straight_up():
    from egbench.trial.plan import wrist_path

    R = np.diag([1.0, -1.0, -1.0])
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, [0.5, 0.1, 0.2]
    settings = ProtocolSettings(pregrasp_distance=0.08, lift_height=0.1)
    pre, grasp, lifted = wrist_path(_plan(T, approach=(0.6, 0.0, -0.8)), settings)
    np.testing.assert_allclose(pre[:3, 3], [0.5 - 0.048, 0.1, 0.2 + 0.064])
    np.testing.assert_allclose(lifted[:3, 3], [0.5, 0.1, 0.3])
    for pose in (pre, grasp, lifted):
        np.testing.assert_array_equal(pose[:3, :3], R)  # the palm never turns along the path
    np.testing.assert_array_equal(grasp, T)
    assert T[2, 3] == 0.2  # the plan's pose is not changed in place


class _ScriptedIK:
    """An IK solver with known answers: the plan for the k-th contact set comes from a list."""

    def __init__(self, plans: list[GraspPlan]):
        self.plans, self.calls = plans, 0

    def solve(self, gripper, contacts: ContactSet, cloud: ObjectCloud) -> GraspPlan:
        self.calls += 1
        return self.plans[int(contacts.score)]


def _sets(n: int) -> list[ContactSet]:
    return [ContactSet(np.zeros((2, 3)), np.zeros((2, 3)), float(k)) for k in range(n)]


CLOUD = ObjectCloud(np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]]))


def test_plan_grasp_takes_the_first_reachable_set(jaw):
    from egbench.trial.plan import plan_grasp

    plans = [_plan(residual=0.01, reachable=False), _plan(residual=0.004), _plan(residual=0.001)]
    ik = _ScriptedIK(plans)
    contact_set, plan, arm_ok = plan_grasp(_sets(3), jaw, ik, CLOUD, ProtocolSettings())
    assert (contact_set.score, arm_ok, ik.calls) == (1.0, True, 2)  # stops at the first it reaches
    np.testing.assert_array_equal(plan.residual_per_finger, plans[1].residual_per_finger)  # checked copy of it


def test_plan_grasp_without_a_reachable_set_returns_the_smallest_residual_unreached(jaw):
    from egbench.trial.plan import plan_grasp

    plans = [_plan(residual=0.03, reachable=False), _plan(residual=0.01, reachable=False)]
    plans.append(_plan(residual=0.02, reachable=False))
    contact_set, plan, arm_ok = plan_grasp(_sets(3), jaw, _ScriptedIK(plans), CLOUD, ProtocolSettings())
    assert contact_set.score == 1.0 and not arm_ok
    np.testing.assert_array_equal(plan.residual_per_finger, plans[1].residual_per_finger)


def test_plan_grasp_tries_at_most_ik_attempts_sets(jaw):
    from egbench.trial.plan import plan_grasp

    plans = [_plan(reachable=False)] * 5 + [_plan()]
    ik = _ScriptedIK(plans)
    *_, arm_ok = plan_grasp(_sets(6), jaw, ik, CLOUD, ProtocolSettings(ik_attempts=3))
    assert ik.calls == 3 and not arm_ok


def test_plan_grasp_best_gqs_scores_the_first_top_k_reachable(jaw):
    from egbench.trial.plan import plan_grasp

    settings = resolve_protocol("efficientgrasp-v2").model_copy(update={"executed_top_k": 3})
    assert settings.executed_set == "best_gqs"
    plans = [_plan(), _plan(reachable=False), _plan(), _plan(), _plan()]
    scores = {0: 0.2, 2: 0.9, 3: 0.9, 4: 5.0}  # set 4 is past the top 3 reachable: never weighed
    ik = _ScriptedIK(plans)
    contact_set, _, arm_ok = plan_grasp(_sets(5), jaw, ik, CLOUD, settings, score=lambda c: scores[int(c.score)])
    assert contact_set.score == 2.0 and arm_ok and ik.calls == 4  # ties: the first in generator order


class _LazyScriptedIK(_ScriptedIK):
    """The scripted answers through ``solve_many``, yielded one by one (as the analytic IK's lazy planning), each
    after ``pause_s``; ``extra`` more or fewer plans than sets."""

    def __init__(self, plans: list[GraspPlan], pause_s: float = 0.0, extra: int = 0):
        super().__init__(plans)
        self.pause_s, self.extra = pause_s, extra

    def solve_many(self, gripper, sets: list[ContactSet], cloud: ObjectCloud):
        for contacts in sets[: len(sets) + min(self.extra, 0)]:
            time.sleep(self.pause_s)
            yield self.solve(gripper, contacts, cloud)
        for _ in range(max(self.extra, 0)):
            yield self.plans[0]


def test_plan_grasp_asks_a_lazy_solve_many_for_no_set_past_the_ones_it_chooses_among(jaw):
    from egbench.trial.plan import plan_grasp

    plans = [_plan(reachable=False), _plan(), _plan(), _plan(reachable=False), _plan()]
    ik = _LazyScriptedIK(plans)
    contact_set, _, arm_ok = plan_grasp(_sets(5), jaw, ik, CLOUD, ProtocolSettings())
    assert (contact_set.score, arm_ok, ik.calls) == (1.0, True, 2)
    settings = resolve_protocol("efficientgrasp-v2").model_copy(update={"executed_top_k": 3})
    ik = _LazyScriptedIK(plans)
    *_, arm_ok = plan_grasp(_sets(5), jaw, ik, CLOUD, settings, score=lambda c: 1.0)
    assert arm_ok and ik.calls == 5  # the third reachable set is the last


def test_a_lazy_solve_many_has_one_budget_for_all_its_answers_and_must_answer_every_set(jaw):
    from egbench.trial.budget import CallTimeout
    from egbench.trial.checks import InvalidPluginOutput
    from egbench.trial.plan import plan_grasp

    unreached = [_plan(reachable=False)] * 4
    settings = ProtocolSettings(solve_timeout_s=0.5)
    # 0.15 s an answer: each within the budget, two together too, four together not
    with pytest.raises(CallTimeout, match=r"budget of 0\.5 s"):  # the setting, not what was left of it
        plan_grasp(_sets(4), jaw, _LazyScriptedIK(unreached, pause_s=0.15), CLOUD, settings)
    *_, arm_ok = plan_grasp(_sets(2), jaw, _LazyScriptedIK(unreached, pause_s=0.15), CLOUD, settings)
    assert not arm_ok
    with pytest.raises(InvalidPluginOutput, match="returned 3 plans for 4 contact sets"):
        plan_grasp(_sets(4), jaw, _LazyScriptedIK(unreached, extra=-1), CLOUD, ProtocolSettings())
    with pytest.raises(InvalidPluginOutput, match="more plans than the 4 contact sets"):
        plan_grasp(_sets(4), jaw, _LazyScriptedIK(unreached, extra=1), CLOUD, ProtocolSettings())
    # a list is checked whole, though the first plan is reached and the rest is never read
    listing = _ScriptedIK([_plan()] * 3)
    listing.solve_many = lambda gripper, sets, cloud: [listing.solve(gripper, c, cloud) for c in sets[:3]]
    with pytest.raises(InvalidPluginOutput, match="returned 3 plans for 4 contact sets"):
        plan_grasp(_sets(4), jaw, listing, CLOUD, ProtocolSettings())


@pytest.fixture(scope="module")
def arm():
    from egbench.hands.arm import Arm

    return Arm.load(REPO / "arms" / "ur5")


def test_arm_reaches_a_pose_near_home_and_not_one_out_of_reach(jaw, arm):
    from egbench.trial.plan import arm_reaches

    settings = ProtocolSettings()
    T_root = arm.root_world(arm.home[None])[0]
    T_palm = T_root @ jaw.T_palm_root  # the palm where the arm's home puts it
    T_below = T_palm.copy()
    T_below[2, 3] -= 0.1  # a grasp 10 cm below where home holds the palm
    approach = T_palm[:3, :3] @ jaw.approach_palm
    assert arm_reaches(arm, jaw, _plan(T_below, approach=approach), settings)
    far = T_palm.copy()
    far[:3, 3] = [3.0, 0.0, 0.5]  # 3 m away: beyond a UR5's 0.85 m
    assert not arm_reaches(arm, jaw, _plan(far, approach=approach), settings)
    assert arm_reaches(None, jaw, _plan(far, approach=approach), settings)  # floating: always


# --- Kabsch ---------------------------------------------------------------------------------------------------------
def test_kabsch_recovers_a_known_transform_and_never_reflects(rng):
    from scipy.spatial.transform import Rotation

    from egbench.geometry import kabsch, make_transform

    R = Rotation.from_rotvec([0.3, -1.2, 0.5]).as_matrix()
    T = make_transform(R, np.array([0.1, -0.2, 0.3]))
    source = rng.normal(size=(6, 3))
    target = source @ R.T + T[:3, 3]
    np.testing.assert_allclose(kabsch(source, target), T, atol=1e-12)
    batch = kabsch(np.stack([source, source]), np.stack([target, source]))
    np.testing.assert_allclose(batch[0], T, atol=1e-12)
    np.testing.assert_allclose(batch[1], np.eye(4), atol=1e-12)
    mirrored = source * [1.0, 1.0, -1.0]  # the best fit of a mirror image is a rotation, never a reflection
    assert np.linalg.det(kabsch(source, mirrored)[:3, :3]) == pytest.approx(1.0)
    # Weights: an outlier with weight 0 does not move the fit.
    noisy = target.copy()
    noisy[0] += 5.0
    np.testing.assert_allclose(kabsch(source, noisy, weights=np.array([0.0, 1, 1, 1, 1, 1])), T, atol=1e-12)


# --- the physics clock and the wrist path between ticks ------------------------------------------------------------
def test_physics_clock_keeps_phases_to_an_absolute_clock():
    from egbench.backend.stepping import PhysicsClock

    clock = PhysicsClock(0.004)
    assert [clock.advance(0.01) for _ in range(4)] == [2, 3, 2, 3]  # 2.5 steps a tick: rounding never drifts
    assert clock.time == pytest.approx(0.04) and clock.steps == 10
    assert clock.advance(0.0) == 0
    assert clock.advance(1.0) == 250 and clock.time == pytest.approx(1.04)
    clock.reset()
    assert (clock.steps, clock.time, clock.advance(0.002)) == (0, 0.0, 0)  # half a step: rounds down (banker's)
    assert clock.advance(0.002) == 1


def test_wrist_path_reaches_a_command_in_even_steps_and_stands_still_after():
    from egbench.backend.stepping import WristPath
    from egbench.geometry import make_transform

    start, goal = np.eye(4), make_transform(np.eye(3), np.array([0.0, 0.0, 0.4]))
    path = WristPath(start)
    assert path.poses(4) is None  # no command: no motion
    path.command(goal)
    poses = path.poses(4)
    np.testing.assert_allclose(poses[:, 2, 3], [0.1, 0.2, 0.3, 0.4])
    assert path.poses(4) is None and path.poses(0) is None  # reached: stands still
    path.teleport(start)
    np.testing.assert_array_equal(path.current, start)


# --- the results summary --------------------------------------------------------------------------------------------
def _row(i, failure=None, gqs=0.5, ik=2.0, hold_s=1.0, gripper="parallel_jaw"):
    spec = {"protocol": {"hold_s": hold_s}, "plugin_options": {}}
    return {
        "trial_id": f"t{i}",
        "simulator": "mujoco",
        "gripper": gripper,
        "arm": "floating",
        "generator": "random",
        "ik_solver": "analytic",
        "success": failure is None,
        "failure": failure,
        "gqs": gqs,
        "ik_error_mm": ik,
        "spec_json": json.dumps(spec),
        "payload_json": "{}",
    }


def test_results_summary_counts_rates_means_and_keeps_configurations_apart():
    from egbench.results.report import notes, summarise

    rows = [
        _row(0),
        _row(1, "slipped", gqs=0.3, ik=4.0),
        _row(2, "slipped", gqs=None, ik=None),  # a trial without scores does not move the means
        _row(3, "error:crashed", gqs=9.0, ik=99.0),  # an error: its own column, out of every mean and rate
        _row(4, hold_s=5.0),  # another protocol: another row, never added up
        _row(5, gripper="barrett_bh8_280", failure="no_contact"),
    ]
    summaries = summarise(rows)
    by = {(s.key[1], s.configuration["protocol"]["hold_s"]): s for s in summaries}
    jaw = by[("parallel_jaw", 1.0)]
    assert (jaw.trials, jaw.successes, jaw.success_rate) == (3, 1, pytest.approx(1 / 3))
    assert jaw.mean_gqs == pytest.approx(0.4) and jaw.mean_ik_error_mm == pytest.approx(3.0)
    assert jaw.failures == {"slipped": 2} and jaw.errors == {"error:crashed": 1}
    other = by[("parallel_jaw", 5.0)]
    assert (other.trials, other.successes) == (1, 1)
    barrett = by[("barrett_bh8_280", 1.0)]
    assert (barrett.trials, barrett.success_rate, barrett.failures) == (1, 0.0, {"no_contact": 1})
    (line,) = notes(summaries)
    assert "parallel_jaw" in line and "protocol.hold_s (1.0, 5.0)" in line


def test_a_wrist_path_told_its_targets_steps_the_paths_it_computed_for_them_and_only_those(rng, monkeypatch):
    from scipy.spatial.transform import Rotation

    import egbench.backend.stepping as stepping
    from egbench.backend.stepping import WristPath
    from egbench.geometry import interpolate_poses, make_transform, quats_wxyz

    T0 = make_transform(Rotation.random(random_state=rng).as_matrix(), rng.normal(size=3))
    T1 = make_transform(Rotation.random(random_state=rng).as_matrix(), rng.normal(size=3))
    targets = interpolate_poses(T0, T1, np.arange(1, 5) / 4)

    def walk(path: WristPath, n: int, hint: np.ndarray | None) -> list[tuple[np.ndarray, np.ndarray, bool]]:
        if hint is not None:
            path.expect(hint, 5)
        steps = []
        for T in targets:
            path.command(T.copy())  # the same numbers in another array, as a command computes them
            poses = path.poses(n)
            used = path._ramp is not None and np.shares_memory(poses, path._ramp)  # a path computed in advance
            steps.append((poses, path.quaternions_of(poses), used))
        return steps

    alone = walk(WristPath(T0), 5, None)
    conversions = []
    monkeypatch.setattr(stepping, "quats_wxyz", lambda R: conversions.append(len(R)) or quats_wxyz(R))
    told = walk(WristPath(T0), 5, targets)
    monkeypatch.undo()
    assert all(used for _, _, used in told)  # the hint was used: every path the one computed in advance
    assert conversions == [len(targets) * 5]  # and its quaternions, converted once for the whole ramp
    for (p, q, _), (p_told, q_told, _) in zip(alone, told, strict=True):
        np.testing.assert_array_equal(p_told, p)
        np.testing.assert_array_equal(q_told, q)
        np.testing.assert_array_equal(q, quats_wxyz(p[:, :3, :3]))
    # told other targets, or another step count: the paths are computed afresh, the same motion
    for hint, n in ((targets[::-1], 5), (targets, 4)):
        other = walk(WristPath(T0), n, hint)
        assert not any(used for _, _, used in other)
        for (p, _, _), (p_other, _, _) in zip(walk(WristPath(T0), n, None), other, strict=True):
            np.testing.assert_array_equal(p_other, p)
