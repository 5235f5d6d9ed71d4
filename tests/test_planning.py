"""The analytic IK's batched planning (``batched: true``, the default): one Levenberg-Marquardt over every candidate
of every attempted set reaches what one scipy solve per candidate (``batched: false``) reaches, on real gripper
kinematics and meshes."""

import functools
import math

import numpy as np
import pytest

from egbench.geometry import apply
from egbench.grasp.planning import batched_least_squares
from egbench.grasp.pointcloud import sample_surface
from egbench.interfaces import ContactSet, ObjectCloud


@functools.cache
def _gripper(name: str):
    from egbench.hands.folders import resolve_gripper
    from egbench.registry import Registry

    return resolve_gripper(Registry.default(), name)


def test_batched_least_squares_reaches_known_fingertips_within_the_actuator_ranges():
    gripper = _gripper("barrett_bh8_280")
    lo, hi = gripper.actuator_ranges.T
    rng = np.random.default_rng(0)
    truth = lo + (hi - lo) * rng.uniform(0.1, 0.9, size=(12, len(lo)))
    targets = gripper.fingertips_palm(truth)
    start = np.clip(truth + rng.normal(0, 0.3, truth.shape), lo, hi)

    def residuals(X, k):
        return (gripper.fingertips_palm(X) - targets[k]).reshape(len(X), -1)

    x = batched_least_squares(residuals, start, lo, hi)
    assert np.all(x >= lo) and np.all(x <= hi)
    error = np.linalg.norm(gripper.fingertips_palm(x) - targets, axis=-1).max(axis=1)
    assert np.all(error < 1e-4), error  # each of the 12 problems solved, though they were solved together


def _sphere_cloud(radius: float):
    from egbench.objects.primitives import PrimitiveObjectSet, PrimitivesConfig

    config = PrimitivesConfig(count=1, shapes=["sphere"], min_size=2 * radius, max_size=2 * radius)
    asset = PrimitiveObjectSet(config, seed=0).load("sphere_000")
    T = np.eye(4)
    T[2, 3] = radius
    points, normals = sample_surface(asset.vertices, asset.faces, 2048, np.random.default_rng(0))
    return ObjectCloud(apply(T, points), normals), T


@pytest.mark.parametrize("name", ["barrett_bh8_280", "parallel_jaw", "four_finger"])
def test_batched_plans_reach_what_one_by_one_plans_reach(name):
    from egbench_analytic.solver import AnalyticConfig, AnalyticIKSolver

    gripper = _gripper(name)
    cloud, T = _sphere_cloud(0.035)
    n = gripper.n_fingers
    sets = []
    for latitude, turn in [(0, 0), (20, 15), (-15, 40), (35, 70), (0, 100)]:
        lat, yaw = np.deg2rad(latitude), np.deg2rad(turn + np.arange(n) * 360 / n)
        normals = np.stack([np.cos(lat) * np.cos(yaw), np.cos(lat) * np.sin(yaw), np.full(n, np.sin(lat))], axis=1)
        sets.append(ContactSet(apply(T, 0.035 * normals), normals, 1.0))
    one_by_one = list(AnalyticIKSolver(AnalyticConfig(batched=False)).solve_many(gripper, sets, cloud))
    batched = list(AnalyticIKSolver(AnalyticConfig(batched=True)).solve_many(gripper, sets, cloud))
    assert [p.reachable for p in batched] == [p.reachable for p in one_by_one]
    assert any(p.reachable for p in batched)
    for a, b in zip(one_by_one, batched, strict=True):
        if a.reachable:  # the same plan quality where the default reaches, within a millimetre per finger
            assert b.residual_per_finger.max() <= a.residual_per_finger.max() + 1e-3


def test_the_analytic_ik_batches_by_default_and_its_trial_ids_say_which_refinement_planned(tmp_path):
    """The analytic IK's default is the batched refinement; ``batched`` is always in its dump, so a trial id stored
    while scipy's refinement was the default (no ``batched`` in the spec) names no batched trial. The planner
    settings the other solvers and the labels share still leave it out while off."""
    from egbench.grasp.planning import PlanSettings
    from egbench_analytic.solver import AnalyticConfig

    assert AnalyticConfig().batched is True and AnalyticConfig().model_dump()["batched"] is True
    assert "batched" not in PlanSettings().model_dump()
    import yaml

    from egbench.config.suite import expand, load_suite
    from egbench.registry import Registry

    def ids(ik) -> set[str]:
        path = tmp_path / "ids.yaml"
        suite = {"name": "ids", "simulators": ["mujoco"], "grippers": ["parallel_jaw"], "generators": ["random"]}
        suite |= {"ik_solvers": [ik], "object_sets": [{"name": "primitives", "count": 1}]}
        path.write_text(yaml.safe_dump(suite))
        return {s.trial_id for s in expand(load_suite(path), Registry.default())}

    default, scipy = ids("analytic"), ids({"name": "analytic", "options": {"batched": False}})
    assert default and scipy and not default & scipy
    assert ids({"name": "analytic", "options": {"batched": True}}) == default


@pytest.mark.parametrize("name", ["barrett_bh8_280", "four_finger"])
def test_matched_finger_assignment_aligns_neighbours_rows_not_neighbours_times_n_factorial(name):
    from egbench.grasp.reach import align_to_workspace, contact_plane_normal
    from egbench.hands.workspace import workspace_index
    from egbench_analytic.solver import AnalyticConfig, AnalyticIKSolver

    gripper = _gripper(name)
    cloud, T = _sphere_cloud(0.035)
    n = gripper.n_fingers
    sets = []
    for latitude, turn in [(0, 0), (20, 15), (-15, 40), (35, 70)]:
        lat, yaw = np.deg2rad(latitude), np.deg2rad(turn + np.arange(n) * 360 / n)
        normals = np.stack([np.cos(lat) * np.cos(yaw), np.cos(lat) * np.sin(yaw), np.full(n, np.sin(lat))], axis=1)
        sets.append(ContactSet(apply(T, 0.035 * normals), normals, 1.0))
    index = workspace_index(gripper)
    n_world = contact_plane_normal(sets[0].points, cloud.points.mean(axis=0))
    every = align_to_workspace(gripper, index, sets[0].points, sets[0].normals, n_world, 24)
    matched = align_to_workspace(gripper, index, sets[0].points, sets[0].normals, n_world, 24, assignment="matching")
    assert len(every) == 24 * math.factorial(n) and len(matched) == 24
    assert all(sorted(a.order) == list(range(n)) for a in matched)  # each a true assignment of contacts to fingers
    default = list(AnalyticIKSolver().solve_many(gripper, sets, cloud))
    fast = list(AnalyticIKSolver(AnalyticConfig(assignment="matching")).solve_many(gripper, sets, cloud))
    # what the exhaustive search reaches, the matching reaches too (on these symmetric sets)
    assert [p.reachable for p in fast] == [p.reachable for p in default] and any(p.reachable for p in fast)


@pytest.mark.parametrize("name", ["four_finger", "barrett_bh8_280"])
def test_tip_plane_palm_point_aligns_a_rows_own_fingertips_exactly(name):
    """Contacts at a workspace row's own fingertips, moved rigidly: with ``palm_point: tip_plane`` the row aligns
    back onto them (its fingertip plane laid on theirs, palm side out); with ``palm``, which pulls the approach axis
    onto the contacts' plane normal, a four-finger hand whose thumb opposes three fingers misses by centimetres."""
    from scipy.spatial.transform import Rotation

    from egbench.grasp.planning import PlanSettings
    from egbench.grasp.reach import _aligned
    from egbench.hands.workspace import workspace_index

    gripper = _gripper(name)
    index = workspace_index(gripper)
    rng = np.random.default_rng(0)
    rows = rng.choice(len(index.tips_palm), size=32, replace=False)
    fits: dict[str, list[float]] = {"palm": [], "tip_plane": []}
    for row in rows:
        R, palm = Rotation.random(random_state=rng).as_matrix(), rng.normal(size=3)  # the palm's pose
        tips = index.tips_palm[row] @ R.T + palm
        normal = np.linalg.svd(tips - tips.mean(axis=0))[2][-1]
        n_world = normal if normal @ (palm - tips.mean(axis=0)) > 0 else -normal  # out of the contacts, palm side
        order = np.arange(gripper.n_fingers)[None]
        for mode in fits:
            (aligned,) = _aligned(gripper, index, tips, -tips, n_world, np.array([row]), order, 0.5, mode)
            fits[mode].append(aligned.fit)
    assert max(fits["tip_plane"]) < 1e-6
    if name == "four_finger":
        assert np.median(fits["palm"]) > 0.005
    assert "palm_point" not in PlanSettings().model_dump()  # left out while default: trial ids stay
    assert PlanSettings(palm_point="tip_plane").model_dump()["palm_point"] == "tip_plane"


def test_approach_clearance_refuses_a_finger_planned_at_its_open_stop():
    """A Robotiq finger planned at its open stop (0.2 rad) cannot open for the approach: its pad would slide along
    the surface and push the object (what the MuJoCo validation saw as collision_on_approach). With
    ``approach_clearance`` the plan is a violation; 0.06 rad from the stop is enough for 5 mm; 0 checks nothing."""
    from egbench.grasp.planning import PlanSettings
    from egbench.grasp.reach import hand_clearance_penalties

    gripper = _gripper("robotiq_3f")
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])  # approach straight down, well above the table
    T[2, 3] = 0.5
    actuators = np.array([[-0.17, 0.2, 0.6, 0.6], [-0.17, 0.26, 0.6, 0.6], [-0.17, 0.6, 0.6, 0.6]])
    poses, none = np.stack([T] * 3), np.zeros((0, 3))
    assert hand_clearance_penalties(gripper, poses, none, actuators, 0.005, 0.0).tolist() == [0, 0, 0]
    assert hand_clearance_penalties(gripper, poses, none, actuators, 0.005, 0.0, 0.005).tolist() == [1, 0, 0]
    assert "approach_clearance" not in PlanSettings().model_dump()  # left out while off: trial ids stay


def test_clearance_violations_name_each_rule_and_sum_to_the_penalty():
    """``hand_clearance_violations`` says which rule refuses a plan; the penalty is their sum. four_finger opened,
    its approach straight down, an object point 4.9 cm above the table: 0.5 m up the hand is clear; 6 cm up its
    digits reach into the table; 5 cm up the point is 1 mm in front of the palm as well. Turned to approach
    upwards (no object), it comes from below."""
    from egbench.grasp.reach import CLEARANCE_RULES, hand_clearance_penalties, hand_clearance_violations

    gripper = _gripper("four_finger")
    down = np.eye(4)
    down[:3, :3] = np.diag([1.0, -1.0, -1.0])
    poses = np.stack([down] * 3)
    poses[:, 2, 3] = [0.5, 0.06, 0.05]
    point = np.array([[0.0, 0.0, 0.049]])
    actuators = np.tile(gripper.open_actuators, (3, 1))
    violations = hand_clearance_violations(gripper, poses, point, actuators, 0.005, 0.0)
    assert list(violations) == list(CLEARANCE_RULES)
    assert {rule: v.tolist() for rule, v in violations.items()} == {
        "palm_in_object": [False, False, True],
        "table": [False, True, True],
        "from_below": [False, False, False],
        "approach_clearance": [False, False, False],
    }
    penalties = hand_clearance_penalties(gripper, poses, point, actuators, 0.005, 0.0)
    assert penalties.tolist() == [0, 1, 2]
    up = np.eye(4)
    up[2, 3] = 0.5
    below = hand_clearance_violations(gripper, up[None], np.zeros((0, 3)), actuators[:1], 0.005, 0.0)
    assert [rule for rule, v in below.items() if v[0]] == ["from_below"]


def test_lazy_scores_rank_first_what_scoring_every_candidate_ranks_first_ties_included():
    from egbench.grasp.planning import _lazy_scores

    rng = np.random.default_rng(5)
    for trial in range(200):
        n = int(rng.integers(1, 120))
        fits = [float(x) for x in rng.choice(rng.random(max(1, n // 3)) * 0.05, n)]  # many exact ties
        pen = rng.choice([0.0, 1.0, 2.0], n, p=[0.6, 0.3, 0.1]) * (trial % 3 != 0)  # some runs unpenalised

        def penalties(rows, pen=pen):
            return pen[rows]

        full = sorted(((fits[i] + float(pen[i]), i) for i in range(n)), key=lambda c: c[0])
        for top in (1, 3, 7):
            lazy = _lazy_scores(fits, penalties, top)
            ranked = sorted(lazy.items(), key=lambda c: c[1])[:top]
            assert [(s, i) for i, s in ranked] == full[:top]
    assert _lazy_scores([float("nan"), 0.1], lambda rows: np.zeros(len(rows)), 1).keys() == {0, 1}


@pytest.mark.parametrize("name", ["barrett_bh8_280", "parallel_jaw"])
def test_the_best_aligned_candidates_are_the_head_of_the_full_ranking(name):
    """``aligned_candidates(top=k)`` scores only the candidates that can rank in the first k: those must be exactly
    the first k of the full ranking, also where the best fits are penalised (a set near the sphere's base makes
    the hand reach into the table)."""
    from egbench.grasp.planning import PlanSettings, WristPlanner
    from egbench.grasp.reach import contact_plane_normal

    gripper = _gripper(name)
    cloud, T = _sphere_cloud(0.035)
    n = gripper.n_fingers
    penalised = 0
    for latitude, turn in [(0, 0), (20, 15), (-15, 40), (-50, 70), (-70, 100), (60, 10)]:
        lat, yaw = np.deg2rad(latitude), np.deg2rad(turn + np.arange(n) * 360 / n)
        normals = np.stack([np.cos(lat) * np.cos(yaw), np.cos(lat) * np.sin(yaw), np.full(n, np.sin(lat))], axis=1)
        contacts = ContactSet(apply(T, 0.035 * normals), normals, 1.0)
        n_world = contact_plane_normal(contacts.points, cloud.points.mean(axis=0))
        planner = WristPlanner(PlanSettings())
        full = planner.aligned_candidates(gripper, contacts, cloud, n_world)
        penalised += full[0][0] >= 1.0
        for top in (1, 3, 10):
            head = planner.aligned_candidates(gripper, contacts, cloud, n_world, top=top)
            assert len(head) == top
            for a, b in zip(head, full[:top], strict=True):
                assert a[0] == b[0] and a[1] == b[1] and a[2] == b[2] and np.array_equal(a[3], b[3])
    assert penalised > 0  # the case where the lazy scoring must look past the best fits was exercised


def test_the_direct_trf_call_gives_least_squares_result_bit_for_bit_on_the_ik_problem():
    """The default IK calls scipy's ``trf`` without ``least_squares``' per-evaluation layer: on the kinematics' own
    problems (fingertips to targets, some beyond reach so that bounds are active) the solution must be the same,
    to the last bit."""
    from scipy.optimize._lsq.trf import trf

    from egbench.grasp.planning import _least_squares_direct, _least_squares_public, _trf

    assert _trf() is trf  # the scipy installed here passes the self-check, so the IK takes the direct path
    gripper = _gripper("barrett_bh8_280")
    lo, hi = gripper.actuator_ranges.T
    rng = np.random.default_rng(2)
    at_bound = 0
    for _ in range(6):
        targets = gripper.fingertips_palm((lo + (hi - lo) * rng.uniform(-0.2, 1.2, len(lo)))[None])[0]

        def fun(x, targets=targets):
            return (gripper.fingertips_palm(x[None])[0] - targets).ravel()

        def jac(x, targets=targets):
            h = np.where(x + 1e-6 > hi, -1e-6, 1e-6)
            F = (gripper.fingertips_palm(np.vstack([x, x + np.diag(h)])) - targets).reshape(len(x) + 1, -1)
            return ((F[1:] - F[0]) / h[:, None]).T

        x0 = lo + (hi - lo) * rng.uniform(0, 1, len(lo))
        public = _least_squares_public(fun, jac, x0, lo, hi, 60)
        assert np.array_equal(_least_squares_direct(trf, fun, jac, x0, lo, hi, 60), public)
        at_bound += np.any(np.isclose(public, lo) | np.isclose(public, hi))
    assert at_bound > 0


def _random_sets(gripper, cloud, n: int = 16):
    from egbench_random.generator import RandomContactGenerator

    return list(RandomContactGenerator().propose(cloud, gripper, np.random.default_rng(1)))[:n]


@pytest.mark.parametrize("name", ["barrett_bh8_280", "robotiq_3f", "four_finger"])
def test_batched_planning_a_chunk_at_a_time_plans_what_one_batch_plans_bit_for_bit(name, monkeypatch):
    """``plan_many`` plans ``LAZY_CHUNKS`` sets per batched refinement: an open-chain hand's rows are refined as
    they would be in one batch of every set, so the plans are the same to the bit, and a caller that stops early
    refines no later chunk."""
    import egbench.grasp.planning as planning
    from egbench_analytic.solver import AnalyticConfig, AnalyticIKSolver

    gripper = _gripper(name)
    cloud, _ = _sphere_cloud(0.035)
    sets = _random_sets(gripper, cloud)
    ik = AnalyticIKSolver(AnalyticConfig(batched=True))
    monkeypatch.setattr(planning, "LAZY_CHUNKS", (len(sets),))
    whole = list(ik.solve_many(gripper, sets, cloud))
    monkeypatch.setattr(planning, "LAZY_CHUNKS", (3, 5))  # 3, 5, then the other 8 in one batch
    refined = []
    real = ik._refine_many
    monkeypatch.setattr(ik, "_refine_many", lambda *a: refined.append(len(a[1])) or real(*a))
    chunked = ik.solve_many(gripper, sets, cloud)
    first = next(chunked)
    assert len(refined) == 1  # the first chunk only, so far
    plans = [first, *chunked]
    assert len(refined) == 3
    assert any(p.reachable for p in whole)
    for a, b in zip(whole, plans, strict=True):
        assert a.reachable == b.reachable
        np.testing.assert_array_equal(a.T_palm_world, b.T_palm_world)
        np.testing.assert_array_equal(a.actuators, b.actuators)
        np.testing.assert_array_equal(a.residual_per_finger, b.residual_per_finger)


@pytest.mark.parametrize("name", ["barrett_bh8_280", "parallel_jaw", "robotiq_3f", "kinova_kg3", "four_finger", "ruth"])
def test_the_kept_hand_geometry_of_workspace_rows_is_what_computing_it_afresh_gives(name):
    """What the clearance rules need of a workspace row (collision points as planned and opened, the fingertips'
    back-off) is computed once per row and kept; asked for in any batch, in any order, with repeats, it is the
    batch's own computation to the bit. A closed-loop hand (ruth) keeps nothing."""
    from egbench.grasp.reach import _hand_palm, workspace_hand_palm
    from egbench.hands.workspace import workspace_index

    gripper = _gripper(name)
    index = workspace_index(gripper)
    rng = np.random.default_rng(0)
    if gripper.spec.closed_loops:
        assert workspace_hand_palm(gripper, index, np.arange(4)) is None
        return
    workspace_hand_palm(gripper, index, rng.integers(0, len(index.actuators), 300))  # some rows kept already
    for size in (1, 7, 144, 40):
        rows = rng.integers(0, len(index.actuators), size)
        rows[-1] = rows[0]  # a repeat
        kept = workspace_hand_palm(gripper, index, rows)
        afresh = _hand_palm(gripper, index.actuators[rows])
        for k, f in zip(kept, afresh, strict=True):
            np.testing.assert_array_equal(k, f)


def test_batched_least_squares_reaches_the_bounded_minimum_where_bounds_are_active():
    """64 linear least-squares problems (3 unbounded variables, as the wrist's, and 5 boxed), each with a bound
    active at its minimum: solved together, each reaches scipy's ``lsq_linear`` cost to round-off. Projected steps
    without the active set stopped up to 21 % above it (6 % with 60 iterations)."""
    from scipy.optimize import lsq_linear

    rng = np.random.default_rng(0)
    K, P, R = 64, 8, 12
    A = rng.normal(size=(K, R, P)) * np.r_[np.ones(3), rng.uniform(0.05, 3, P - 3)]
    b = rng.normal(size=(K, R)) * 3
    lo = np.r_[np.full(3, -np.inf), np.full(P - 3, -0.5)]
    hi = -lo

    def residuals(X, k):
        return np.einsum("mrp,mp->mr", A[k], X) - b[k]

    X = batched_least_squares(residuals, rng.uniform(-0.5, 0.5, (K, P)), lo, hi)
    assert np.all(X[:, 3:] >= lo[3:]) and np.all(X[:, 3:] <= hi[3:])
    for k in range(K):
        best = lsq_linear(A[k], b[k], bounds=(lo, hi), tol=1e-12)
        assert np.any(np.isclose(best.x[3:], lo[3:]) | np.isclose(best.x[3:], hi[3:]))  # a bound is active
        assert np.sum(residuals(X[k : k + 1], np.array([k])) ** 2) <= 2 * best.cost * (1 + 1e-9)


def test_batched_plans_of_random_sets_are_the_scipy_plans_where_fingers_sit_at_their_stops():
    """Random contact sets on a sphere: many of a Robotiq hand's optima hold a finger at a joint stop. The batched
    Levenberg-Marquardt holds such a variable at its bound (an active set), so it reaches the sets scipy's ``trf``
    reaches, with the same fingertips to 0.1 mm; projected steps alone stalled short of the bounded minimum (2 of
    24 sets judged otherwise, fingertips up to 3 mm off)."""
    from egbench_analytic.solver import AnalyticConfig, AnalyticIKSolver

    gripper = _gripper("robotiq_3f")
    cloud, _ = _sphere_cloud(0.035)
    sets = _random_sets(gripper, cloud, 24)
    default = list(AnalyticIKSolver(AnalyticConfig(batched=False)).solve_many(gripper, sets, cloud))
    batched = list(AnalyticIKSolver().solve_many(gripper, sets, cloud))
    assert [p.reachable for p in batched] == [p.reachable for p in default]
    assert sum(p.reachable for p in default) >= 4

    def tips_world(plan):
        tips_palm = gripper.fingertips_palm(plan.actuators[None])[0]
        return tips_palm @ plan.T_palm_world[:3, :3].T + plan.T_palm_world[:3, 3]

    for a, b in zip(default, batched, strict=True):
        if a.reachable:
            assert np.linalg.norm(tips_world(a) - tips_world(b), axis=1).max() < 1e-4
