"""Wrist planning shared by the IK solvers: contacts aligned rigidly to fingertip-workspace rows, each candidate
turned into a wrist pose and actuator values by the solver's own ``actuate``, the best kept by its largest per-finger
residual and the hand's clearance (``egbench.grasp.reach``), and marked reachable within ``tolerance``.

1. Candidate workspace rows whose pairwise-distance signature is nearest the contact set's, for every assignment of
   contacts to fingers (a KD-tree over signatures).
2. Rigid alignment (Kabsch) of each row to the contacts, with the palm placed along the contact-plane normal away
   from the object ("palm facing the contact plane"), which also fixes the free rotation of two-finger sets.
   Aligned candidates are ranked by fit, pad orientation and whether the palm clears the object and the table.
3. ``actuate``: the analytic solver refines wrist and actuators against the kinematic model, the SAC solver asks its
   policy for the actuators.
4. With ``rigid_candidates``, the aligned rows themselves (their own actuator values, unrefined) compete too. They
   are what the dataset's labels accept (``rigid_candidate``): a set a label calls reachable at a tolerance no larger
   than the planner's is then reachable for the planner by construction, whatever ``actuate`` does.

Every candidate, refined or rigid, is judged by one rule (``WristPlanner.assess``): its largest per-finger residual
plus one per violation (pads facing away from their surfaces, palm in the object, hand in the table, approach from
below); reachable when the violations are none and the residual is within ``tolerance``.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from collections.abc import Callable, Iterator
from typing import ClassVar, Literal

import numpy as np
from pydantic import ConfigDict, Field
from scipy.optimize import least_squares

from egbench.config.versioned import Versioned
from egbench.geometry import apply
from egbench.grasp.reach import (
    align_to_workspace,
    contact_plane_normal,
    hand_clearance_penalties,
    hand_clearance_penalty,
    pads_face,
    workspace_hand_palm,
)
from egbench.hands.gripper import Gripper
from egbench.hands.spec import PalmPoint
from egbench.hands.workspace import workspace_index
from egbench.interfaces import ContactSet, GraspPlan, ObjectCloud

# actuate(target (N, 3), outward normals (N, 3), plane normal (3,), workspace row, aligned T_palm_world)
#   -> (T_palm_world, actuators)
Actuate = Callable[[np.ndarray, np.ndarray, np.ndarray, int, np.ndarray], tuple[np.ndarray, np.ndarray]]
# actuate_many: the same for K candidates at once, each argument stacked: (K, N, 3), (K, N, 3), (K, 3), (K,),
#   (K, 4, 4) -> ((K, 4, 4), (K, A))
ActuateMany = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
# How many sets ``plan_many`` plans per batch, first to last (then the rest at once). A batched refinement's
# iterations cost nearly as much for few sets as for many, so chunks are not small; 8 planned fastest of 4, 6, 8, 16
# and (4, 4) on throughput.py's 56-trial suite.
LAZY_CHUNKS: tuple[int, ...] = (8,)


class PlanSettings(Versioned):
    """What decides a plan and whether it is reachable; the IK solver plugins' ``Config``s extend it. Fields in
    ``ADDED`` are dumped only when set (a suite without them keeps its trial ids)."""

    ADDED: ClassVar[tuple[str, ...]] = ("rigid_candidates", "batched", "assignment", "palm_point", "approach_clearance")
    model_config = ConfigDict(extra="forbid", frozen=True)
    workspace_rows: int = Field(4096, ge=16)
    neighbours: int = Field(24, ge=1, description="workspace rows aligned per finger assignment")
    refine: int = Field(3, ge=1, description="best aligned candidates refined by least squares")
    tolerance: float = Field(0.01, gt=0, description="largest per-finger residual of a reachable plan (m)")
    palm_clearance: float = Field(0.005, ge=0, description="object points must stay this far in front of the palm")
    table_clearance: float = Field(
        -0.01, description="lowest height of the hand's box corners above the table (m); below 0 fingers may brush it"
    )
    approach_clearance: float = Field(
        0.0,
        ge=0,
        description="every fingertip, opened for the approach, stands at least this far back from its planned "
        "position along its pad normal (m); 0: not checked. A finger planned at its open stop otherwise slides "
        "along the surface while the hand approaches and pushes the object away",
    )
    approach_weight: float = Field(0.02, ge=0, description="pull of the approach axis onto the plane normal (m)")
    normal_weight: float = Field(0.02, ge=0, description="pull of each pad normal against the surface normal (m)")
    max_pad_angle_deg: float = Field(
        90.0, gt=0, le=180, description="largest angle between a pad and the surface it pushes: 90 = not facing away"
    )
    rigid_candidates: bool = Field(
        False,
        description="let the aligned workspace rows, unrefined, compete with the refined plans: every set the "
        "dataset's labels call reachable (at a tolerance within this one) is then reachable",
    )
    assignment: Literal["permutations", "matching"] = Field(
        "permutations",
        description="how contacts are assigned to fingers: 'permutations' tries all N! ('neighbours' rows each); "
        "'matching' takes the 'neighbours' rows nearest in sorted signature, each with the one assignment a "
        "linear-sum matching of per-finger distance profiles gives (grows as N³, not N!; its plans can differ)",
    )
    palm_point: PalmPoint | None = Field(
        None,
        description="the rigid alignment's virtual palm point (egbench.grasp.reach.align_to_workspace): 'palm' pulls "
        "the approach axis onto the contact plane's normal; 'tip_plane' lays the row's own fingertip plane on the "
        "contacts' plane (hands whose fingertips do not lie across the approach, e.g. four_finger, fit ~2x closer); "
        "unset: the gripper's own (gripper.yaml planning.palm_point), else 'palm'",
    )
    batched: bool = Field(
        False,
        description="plan every attempted contact set at once: all their candidates refined together by one "
        "batched Levenberg-Marquardt (batched_least_squares) instead of one scipy solve each; several times "
        "faster, and nearly always the set and the fingertips (to a fraction of a mm) the scipy solves give. The "
        "analytic IK's default is true (its own Config); the dataset labels' and sac's planner settings leave it off",
    )

    def palm_point_for(self, gripper: Gripper) -> str:
        """The palm point a plan for ``gripper`` aligns with: these settings', else the gripper's, else 'palm'."""
        return self.palm_point or gripper.spec.planning.palm_point or "palm"


def batched_least_squares(
    residuals, X0: np.ndarray, lower: np.ndarray, upper: np.ndarray, iterations: int = 60
) -> np.ndarray:
    """K bounded least-squares problems solved together by Levenberg-Marquardt with projected steps:
    ``residuals(X (M, P), problem (M,)) -> (M, R)`` evaluates rows of any problems at once, so one iteration of all
    K problems (a forward-difference Jacobian and a trial step) costs two batched evaluations, not K × (P + 2).
    Bounds ``lower``/``upper`` are (K, P) or (P,). Deterministic; → (K, P).

    A variable at a bound that the gradient pushes outwards is held there for the step (an active set): a step
    solved with it free is mostly its own push into the bound, which the projection then cuts off, so the other
    variables barely move and the damping climbs until the solve gives up short of the bounded minimum. Many IK
    optima have a finger at a joint stop; held, the step is the free variables' own, and the solve reaches the
    bounded minimum that scipy's ``trf`` (``batched: false``) reaches."""
    K, P = X0.shape
    lower, upper = np.broadcast_to(lower, (K, P)), np.broadcast_to(upper, (K, P))
    X = np.clip(X0, lower, upper)
    F = residuals(X, np.arange(K))
    cost = np.sum(F**2, axis=1)
    lam = np.full(K, 1e-3)
    active = np.ones(K, bool)
    eye = np.eye(P)
    for _ in range(iterations):
        a = np.flatnonzero(active)
        if len(a) == 0:
            break
        x = X[a]
        h = np.where(x + 1e-6 > upper[a], -1e-6, 1e-6)  # step inwards at an upper bound, as bounded_least_squares
        probes = x[:, None, :] + h[:, :, None] * eye  # (k, P, P)
        Fp = residuals(probes.reshape(-1, P), np.repeat(a, P)).reshape(len(a), P, -1)
        J = (Fp - F[a][:, None, :]) / h[:, :, None]  # (k, P, R): row p is ∂F/∂x_p
        A = np.einsum("kpr,kqr->kpq", J, J)
        g = np.einsum("kpr,kr->kp", J, F[a])
        held = ((x <= lower[a]) & (g > 0)) | ((x >= upper[a]) & (g < 0))  # descent (−g) points out of the box
        free = ~held
        A = np.where(free[:, :, None] & free[:, None, :], A, held[:, :, None] * eye)  # held rows: step = 0
        g = np.where(held, 0.0, g)
        damping = lam[a][:, None] * np.maximum(np.diagonal(A, axis1=1, axis2=2), 1e-12)
        step = -np.linalg.solve(A + damping[:, :, None] * eye, g[:, :, None])[..., 0]
        x_new = np.clip(x + step, lower[a], upper[a])
        F_new = residuals(x_new, a)
        cost_new = np.sum(F_new**2, axis=1)
        better = cost_new < cost[a]
        moved = np.abs(x_new - x).max(axis=1)
        gain = np.where(better, cost[a] - cost_new, 0.0)
        X[a[better]], F[a[better]], cost[a[better]] = x_new[better], F_new[better], cost_new[better]
        lam[a] = np.where(better, lam[a] / 3, lam[a] * 4)
        # done: a step that no longer moves, or no longer lowers the cost by a relative 1e-10, or hopeless damping
        done = (moved < 1e-10) | (better & (gain <= 1e-10 * np.maximum(cost[a], 1e-20))) | (lam[a] > 1e10)
        active[a[done]] = False
    return X


def bounded_least_squares(residuals_batch, x0: np.ndarray, lower: np.ndarray, upper: np.ndarray, max_nfev: int = 60):
    """Bounded least squares over a residual function evaluated on a batch of parameter vectors (B, P) → (B, R):
    the kinematics are batched, so a forward-difference Jacobian costs about one evaluation."""

    def jacobian(x: np.ndarray) -> np.ndarray:
        # Step inwards at an upper bound so every probe stays inside the bounds (the actuator ranges).
        h = np.where(x + 1e-6 > upper, -1e-6, 1e-6)
        F = residuals_batch(np.vstack([x, x + np.diag(h)]))
        return ((F[1:] - F[0]) / h[:, None]).T

    return _least_squares(
        lambda x: residuals_batch(x[None])[0], jacobian, np.clip(x0, lower, upper), lower, upper, max_nfev
    )


def _least_squares_public(fun, jac, x0: np.ndarray, lower: np.ndarray, upper: np.ndarray, max_nfev: int) -> np.ndarray:
    return least_squares(fun, x0, jac=jac, bounds=(lower, upper), max_nfev=max_nfev, x_scale="jac").x


def _least_squares_direct(trf, fun, jac, x0: np.ndarray, lower: np.ndarray, upper: np.ndarray, max_nfev: int):
    """What ``least_squares(fun, x0, jac=jac, bounds=(lower, upper), max_nfev=max_nfev, x_scale="jac").x`` does for
    the IK's problems (dense Jacobian, linear loss, default tolerances, 'trf'), without the per-evaluation layer of
    scipy's ``VectorFunction`` (about a fifth of an evaluation's cost under cProfile; the default IK evaluates ~1500
    times per trial): the same checks, the same start point and the same ``trf`` call on the same numbers."""
    from scipy.optimize._lsq.common import in_bounds, make_strictly_feasible

    x0 = np.atleast_1d(np.asarray(x0, float))
    lb, ub = (np.broadcast_to(np.asarray(b, float), x0.shape) for b in (lower, upper))
    if np.any(lb >= ub):
        raise ValueError("Each lower bound must be strictly less than each upper bound.")
    if not in_bounds(x0, lb, ub):
        raise ValueError("Initial guess is outside of provided bounds")
    x0 = make_strictly_feasible(x0, lb, ub)
    f0 = np.atleast_1d(fun(x0.copy()))
    J0 = np.atleast_2d(jac(x0.copy()))
    if f0.ndim != 1 or J0.shape != (f0.size, x0.size):
        raise ValueError(f"residuals of shape {f0.shape} and a Jacobian of shape {J0.shape} for {x0.size} variables")
    if not np.all(np.isfinite(f0)):
        raise ValueError("Residuals are not finite in the initial point.")
    result = trf(
        lambda x: np.atleast_1d(fun(x)),
        lambda x: np.atleast_2d(jac(x)),
        x0,
        f0,
        J0,
        lb,
        ub,
        1e-8,  # ftol, xtol, gtol: least_squares' defaults
        1e-8,
        1e-8,
        max_nfev,
        "jac",
        None,  # the linear loss
        "exact",
        {},
        0,
    )
    return result.x


@functools.cache
def _trf():
    """scipy's ``trf`` (a private module), used where ``_least_squares_direct`` gives what ``least_squares`` gives:
    checked once, bit for bit, on bounded nonlinear problems with an active bound; else None (``least_squares``)."""
    try:
        from scipy.optimize._lsq.trf import trf

        rng = np.random.default_rng(0)
        for _ in range(3):
            a, b = rng.normal(size=(7, 4)), rng.normal(size=7)

            def fun(x, a=a, b=b):
                return np.sin(a @ x) + x[0] * x[1] - b

            def jac(x, a=a):
                J = np.cos(a @ x)[:, None] * a
                J[:, 0] += x[1]
                J[:, 1] += x[0]
                return J

            lower, upper = np.full(4, -1.0), np.array([1.0, 1.0, 0.2, np.inf])
            x0 = np.clip(rng.uniform(-0.5, 0.5, 4), lower, upper)
            public = _least_squares_public(fun, jac, x0, lower, upper, 60)
            if not np.array_equal(_least_squares_direct(trf, fun, jac, x0, lower, upper, 60), public):
                return None
        return trf
    except Exception:  # another scipy: the public API
        return None


def _least_squares(fun, jac, x0: np.ndarray, lower: np.ndarray, upper: np.ndarray, max_nfev: int) -> np.ndarray:
    """``least_squares(fun, x0, jac=jac, bounds=(lower, upper), max_nfev=max_nfev, x_scale="jac").x``, bit for bit."""
    trf = _trf()
    if trf is None:
        return _least_squares_public(fun, jac, x0, lower, upper, max_nfev)
    return _least_squares_direct(trf, fun, jac, x0, lower, upper, max_nfev)


@dataclasses.dataclass(frozen=True)
class Candidate:
    """A wrist pose and actuator values for a contact set, judged (``WristPlanner.assess``)."""

    order: list[int]  # finger i goes to contact order[i]
    row: int  # the workspace row it started from
    T_palm_world: np.ndarray
    actuators: np.ndarray
    predicted: np.ndarray  # (N, 3) model fingertips in the world
    residual: np.ndarray  # (N,) distance of each to its contact (m)
    penalty: float  # one per violation

    @property
    def key(self) -> float:
        return float(self.residual.max()) + self.penalty


class WristPlanner:
    def __init__(self, settings: PlanSettings):
        self.config = settings

    def plan(self, gripper: Gripper, contacts: ContactSet, cloud: ObjectCloud, actuate: Actuate) -> GraspPlan:
        """The best plan over the ``refine`` best aligned candidates, each turned into a wrist pose and actuator
        values by ``actuate(target, outward, n_world, row, T0) -> (T_palm_world, actuators)`` and ranked by the
        largest per-finger residual plus the penalties (each IK solver brings its own ``actuate``); with
        ``rigid_candidates``, the best aligned row as it is competes too."""
        start = time.perf_counter()
        cfg = self.config
        n_world = contact_plane_normal(contacts.points, cloud.points.mean(axis=0))
        aligned = self.aligned_candidates(gripper, contacts, cloud, n_world, top=cfg.refine)

        best = None
        for _, order, row, T0 in aligned:
            target, outward = contacts.points[order], contacts.normals[order]
            T, a = actuate(target, outward, n_world, row, T0)
            candidate = self.assess(gripper, order, row, T, a, contacts, cloud.points)
            if best is None or candidate.key < best.key:
                best = candidate
        if cfg.rigid_candidates:
            rigid = self.rigid_candidate(gripper, contacts, cloud.points, n_world)
            if best is None or rigid.key < best.key:
                best = rigid
        assert best is not None
        return self._as_plan(gripper, best, contacts, start)

    def plan_many(
        self, gripper: Gripper, sets: list[ContactSet], cloud: ObjectCloud, actuate_many: ActuateMany
    ) -> Iterator[GraspPlan]:
        """``plan`` for several contact sets, in order, lazily: the sets are planned a chunk at a time
        (``LAZY_CHUNKS``), the ``refine`` best aligned candidates of every set of a chunk turned into wrist poses and
        actuators by one ``actuate_many`` call, each set's best judged by the same rule. A caller that stops at the
        first reachable plans pays for no later chunk. Where the gripper's rows are computed independently of their
        batch (``Gripper.rows_independent``) chunking changes no plan; elsewhere every set is planned in one batch,
        as before."""
        start = 0
        chunks = iter(LAZY_CHUNKS) if gripper.rows_independent else iter(())
        while start < len(sets):
            stop = min(len(sets), start + next(chunks, len(sets)))
            yield from self._plan_batch(gripper, sets[start:stop], cloud, actuate_many)
            start = stop

    def _plan_batch(
        self, gripper: Gripper, sets: list[ContactSet], cloud: ObjectCloud, actuate_many: ActuateMany
    ) -> list[GraspPlan]:
        start = time.perf_counter()
        cfg = self.config
        jobs = []  # (set index, order, row, T0, n_world)
        normals = []
        for i, contacts in enumerate(sets):
            n_world = contact_plane_normal(contacts.points, cloud.points.mean(axis=0))
            normals.append(n_world)
            for _, order, row, T0 in self.aligned_candidates(gripper, contacts, cloud, n_world, top=cfg.refine):
                jobs.append((i, order, row, T0, n_world))
        T, a = actuate_many(
            np.stack([sets[i].points[order] for i, order, *_ in jobs]),
            np.stack([sets[i].normals[order] for i, order, *_ in jobs]),
            np.stack([job[4] for job in jobs]),
            np.array([job[2] for job in jobs]),
            np.stack([job[3] for job in jobs]),
        )
        best: list[Candidate | None] = [None] * len(sets)
        for k, (i, order, row, _, _) in enumerate(jobs):
            candidate = self.assess(gripper, order, row, T[k], a[k], sets[i], cloud.points)
            if best[i] is None or candidate.key < best[i].key:
                best[i] = candidate
        plans = []
        for i, contacts in enumerate(sets):
            if cfg.rigid_candidates:
                rigid = self.rigid_candidate(gripper, contacts, cloud.points, normals[i])
                if best[i] is None or rigid.key < best[i].key:
                    best[i] = rigid
            assert best[i] is not None
            plans.append(self._as_plan(gripper, best[i], contacts, start))
        return plans

    def rigid_candidate(
        self,
        gripper: Gripper,
        contacts: ContactSet,
        object_points: np.ndarray,
        n_world: np.ndarray,
        neighbours: int | None = None,
    ) -> Candidate:
        """The aligned workspace row with the smallest key, judged as it is: what the dataset's labels accept (with
        ``object_points`` the observed cloud and the whole surface, ``n_world`` from the observed cloud's centre,
        as the IK sees it). Rows within ``tolerance`` whose pads face are checked for clearance best fit first; the
        first clear one is the answer (any violation costs more than any fit), else the best fit. Fewer
        ``neighbours`` than the planner's look at a subset of its rows: what they accept, the planner accepts."""
        cfg = self.config
        index = workspace_index(gripper, cfg.workspace_rows)
        k = cfg.neighbours if neighbours is None else min(neighbours, cfg.neighbours)
        aligned = align_to_workspace(
            gripper,
            index,
            contacts.points,
            contacts.normals,
            n_world,
            k,
            assignment=cfg.assignment,
            palm_point=cfg.palm_point_for(gripper),
        )
        fit = np.array([c.fit for c in aligned])
        rows = np.array([c.row for c in aligned])
        T = np.stack([c.T_palm_world for c in aligned])
        pads = np.einsum("kij,knj->kni", T[:, :3, :3], index.pads_palm[rows])
        outward = contacts.normals[np.array([c.order for c in aligned])]
        facing = np.all(-np.sum(pads * outward, axis=-1) >= np.cos(np.deg2rad(cfg.max_pad_angle_deg)), axis=1)
        ranked = np.argsort(fit, kind="stable")
        hopeful = ranked[(fit[ranked] <= cfg.tolerance) & facing[ranked]]
        chosen = int(ranked[0])
        for start in range(0, len(hopeful), 16):
            batch = hopeful[start : start + 16]
            penalty = hand_clearance_penalties(
                gripper,
                T[batch],
                object_points,
                index.actuators[rows[batch]],
                cfg.palm_clearance,
                cfg.table_clearance,
                cfg.approach_clearance,
                hand_palm=workspace_hand_palm(gripper, index, rows[batch]),
            )
            if np.any(penalty == 0):
                chosen = int(batch[np.flatnonzero(penalty == 0)[0]])
                break
        c = aligned[chosen]
        return self.assess(gripper, c.order, c.row, c.T_palm_world, index.actuators[c.row], contacts, object_points)

    def assess(
        self,
        gripper: Gripper,
        order: list[int],
        row: int,
        T_palm_world: np.ndarray,
        actuators: np.ndarray,
        contacts: ContactSet,
        object_points: np.ndarray,
    ) -> Candidate:
        """The one rule every candidate is judged by: residual per finger and the violations."""
        cfg = self.config
        target, outward = contacts.points[order], contacts.normals[order]
        tips_palm, pads_palm = gripper.fingertip_frames_palm(actuators[None])
        predicted = apply(T_palm_world, tips_palm[0])
        residual = np.linalg.norm(predicted - target, axis=1)
        misaligned = float(not pads_face(pads_palm[0] @ T_palm_world[:3, :3].T, outward, cfg.max_pad_angle_deg))
        penalty = misaligned + hand_clearance_penalty(
            gripper,
            T_palm_world,
            object_points,
            actuators,
            cfg.palm_clearance,
            cfg.table_clearance,
            cfg.approach_clearance,
        )
        return Candidate(order, row, T_palm_world, actuators, predicted, residual, penalty)

    def _as_plan(self, gripper: Gripper, c: Candidate, contacts: ContactSet, start: float) -> GraspPlan:
        return GraspPlan(
            T_palm_world=c.T_palm_world,
            actuators=c.actuators,
            targets_world=contacts.points[c.order],
            predicted_tips_world=c.predicted,
            residual_per_finger=c.residual,
            reachable=bool(c.residual.max() <= self.config.tolerance and c.penalty == 0.0),
            approach_world=c.T_palm_world[:3, :3] @ gripper.approach_palm,
            solve_time_s=time.perf_counter() - start,
        )

    def aligned_candidates(
        self, gripper: Gripper, contacts: ContactSet, cloud: ObjectCloud, n_world: np.ndarray, top: int | None = None
    ) -> list[tuple[float, list[int], int, np.ndarray]]:
        """Workspace rows rigidly aligned to the contacts, best first: (score, finger order, row, T_palm_world).
        With ``top``, the first ``top`` of that list only, the same entries, computed with less work."""
        cfg = self.config
        index = workspace_index(gripper, cfg.workspace_rows)
        candidates = align_to_workspace(
            gripper,
            index,
            contacts.points,
            contacts.normals,
            n_world,
            cfg.neighbours,
            assignment=cfg.assignment,
            palm_point=cfg.palm_point_for(gripper),
        )
        fits = [float(c.fit + cfg.normal_weight * c.misfit) for c in candidates]
        T = np.stack([c.T_palm_world for c in candidates])
        workspace_rows = np.array([c.row for c in candidates])
        actuators = index.actuators[workspace_rows]

        def penalties(rows: np.ndarray) -> np.ndarray:
            # the clearance of many candidates in one batched pass (the same rule as ``penalty``, per candidate)
            return hand_clearance_penalties(
                gripper,
                T[rows],
                cloud.points,
                actuators[rows],
                cfg.palm_clearance,
                cfg.table_clearance,
                cfg.approach_clearance,
                hand_palm=workspace_hand_palm(gripper, index, workspace_rows[rows]),
            )

        # A closed-loop hand's joint values are solved for the whole batch together (one convergence test for all
        # rows), so a row's penalty can depend on which rows share its batch: there, every candidate, as before.
        scores = _lazy_scores(fits, penalties, top if gripper.rows_independent else None)
        aligned = [(scores[i], candidates[i].order, candidates[i].row, candidates[i].T_palm_world) for i in scores]
        aligned.sort(key=lambda c: c[0])
        return aligned if top is None else aligned[:top]

    def penalty(self, gripper: Gripper, T_palm_world: np.ndarray, cloud: ObjectCloud, actuators: np.ndarray) -> float:
        """Positive when the palm would sit in the object, the hand (as planned and as opened for the approach)
        would reach into the table, or the approach comes from below."""
        cfg = self.config
        return hand_clearance_penalty(
            gripper,
            T_palm_world,
            cloud.points,
            actuators,
            cfg.palm_clearance,
            cfg.table_clearance,
            cfg.approach_clearance,
        )


def _lazy_scores(fits: list[float], penalties: Callable[[np.ndarray], np.ndarray], top: int | None) -> dict[int, float]:
    """Score fit + penalty of the candidates a stable sort by score puts first: {index: score}, every candidate
    without ``top``, else at least those ``top`` (in index order, so a stable sort of the items ranks them as a
    stable sort of all). Penalties (each ≥ 0, the clearance checks, most of a candidate's cost) are computed best fit
    first, a batch at a time, until the ``top``-th best score so far is below every remaining fit: a candidate's
    score is never below its fit (fit + p ≥ fit in floating point for p ≥ 0), so none of the rest can rank in front
    of it; strictly below, so none can even tie with it. The scores are those of evaluating all: each candidate's
    penalty is computed on its own row of a batch, whichever rows share it."""
    n = len(fits)
    if top is None or top >= n or any(f != f for f in fits):  # NaN: no order to rely on, so everything
        rows = np.arange(n)
        return {int(i): fit + float(p) for i, fit, p in zip(rows, fits, penalties(rows), strict=True)}
    by_fit = sorted(range(n), key=fits.__getitem__)  # stable: ties in index order
    scores: dict[int, float] = {}
    done, batch = 0, max(16, 2 * top)
    while done < n:
        rows = np.array(by_fit[done : done + batch])
        for i, p in zip(rows.tolist(), penalties(rows), strict=True):
            scores[i] = fits[i] + float(p)
        done += len(rows)
        batch *= 4
        if done < n and sorted(scores.values())[top - 1] < fits[by_fit[done]]:
            break
    return dict(sorted(scores.items()))
