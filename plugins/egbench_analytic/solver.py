"""Analytic (model-based) IK solver: the core's wrist planner (``egbench.grasp.planning``), each aligned candidate
refined, wrist pose and actuators together, against the kinematic model by bounded least squares. The plan reports
the per-finger residual; past ``tolerance`` it is marked unreachable.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import ClassVar

import numpy as np
from pydantic import Field
from scipy.spatial.transform import Rotation

from egbench.geometry import make_transform, rotvec_matrices
from egbench.grasp.planning import PlanSettings, WristPlanner, batched_least_squares, bounded_least_squares
from egbench.hands.gripper import Gripper
from egbench.hands.workspace import workspace_index
from egbench.interfaces import ContactSet, GraspPlan, ObjectCloud

# Levenberg-Marquardt iterations of a batched refinement: on 120 recorded plan calls (YCB, 3 hands) 60 chose the
# scipy refinement's set in 119 and reached as many sets (106), 40 in 117 (104); 100 changed nothing more.
BATCHED_ITERATIONS = 60


class AnalyticConfig(PlanSettings):
    # The batched refinement is the default since it plans the sets the scipy one plans, about twice as fast (see
    # ``PlanSettings.batched``). ``batched`` is always in the dump, so a trial id says which refinement planned it:
    # trials stored while scipy's was the default (no ``batched`` in their spec) are other trials, never reused.
    ADDED: ClassVar[tuple[str, ...]] = tuple(name for name in PlanSettings.ADDED if name != "batched")
    batched: bool = Field(
        True,
        description="plan every attempted contact set at once, all their candidates refined together by one "
        "batched Levenberg-Marquardt (egbench.grasp.planning.batched_least_squares); false: one scipy least-squares "
        "solve per candidate, as before December 2026 (about half as fast; nearly always the same plans)",
    )


class AnalyticIKSolver:
    Config = AnalyticConfig

    def __init__(self, config: AnalyticConfig | None = None):
        self.config = config or AnalyticConfig()
        self.planner = WristPlanner(self.config)

    def solve(self, gripper: Gripper, contacts: ContactSet, cloud: ObjectCloud) -> GraspPlan:
        """One set's plan, by the refinement ``batched`` names: the plan ``solve_many`` gives for it alone."""
        if self.config.batched:
            return next(iter(self.solve_many(gripper, [contacts], cloud)))
        actuators = workspace_index(gripper, self.config.workspace_rows).actuators

        def refine(target, outward, n_world, row, T0):
            return self._refine(gripper, target, outward, n_world, T0, actuators[row])

        return self.planner.plan(gripper, contacts, cloud, refine)

    def solve_many(self, gripper: Gripper, sets: list[ContactSet], cloud: ObjectCloud) -> Iterable[GraspPlan]:
        """Plans for contact sets, in order, lazily, so a caller that stops at the first reachable plans pays for no
        more: with ``batched`` a chunk of sets at a time (one batched refinement each, ``WristPlanner.plan_many``),
        else one by one."""
        if not self.config.batched:
            return (self.solve(gripper, contacts, cloud) for contacts in sets)
        actuators = workspace_index(gripper, self.config.workspace_rows).actuators

        def refine_many(targets, outwards, n_worlds, rows, T0s):
            return self._refine_many(gripper, targets, outwards, n_worlds, T0s, actuators[rows])

        return self.planner.plan_many(gripper, sets, cloud, refine_many)

    def solve_actuators(self, gripper: Gripper, targets_palm: np.ndarray) -> np.ndarray:
        """Actuator values whose fingertips (kinematic model) reach palm-frame targets (N, 3), the wrist fixed: the
        nearest workspace row refined by bounded least squares. → (A,)"""
        index = workspace_index(gripper, self.config.workspace_rows)
        flat = index.tips_palm.reshape(len(index.tips_palm), -1)
        row = int(np.argmin(np.sum((flat - np.ravel(targets_palm)) ** 2, axis=1)))
        lo, hi = gripper.actuator_ranges.T

        def residuals_batch(X: np.ndarray) -> np.ndarray:
            return (gripper.fingertips_palm(X) - targets_palm).reshape(len(X), -1)

        return bounded_least_squares(residuals_batch, index.actuators[row], lo, hi)

    def _refine_many(self, gripper: Gripper, targets, outwards, n_worlds, T0s, a0s):
        """``_refine``'s problem for K candidates at once, by ``batched_least_squares``: → ((K, 4, 4), (K, A))."""
        lo, hi = gripper.actuator_ranges.T
        w, wn = self.config.approach_weight, self.config.normal_weight
        approach_palm = gripper.approach_palm

        def residuals(X: np.ndarray, k: np.ndarray) -> np.ndarray:
            R = rotvec_matrices(X[:, :3])  # Rotation.from_rotvec(...).as_matrix(), bit for bit
            tips_palm, pads_palm = gripper.fingertip_frames_palm(X[:, 6:])
            tips = np.einsum("bij,bnj->bni", R, tips_palm) + X[:, None, 3:6]
            pads = np.einsum("bij,bnj->bni", R, pads_palm)
            facing = R @ approach_palm + n_worlds[k]
            return np.concatenate(
                [(tips - targets[k]).reshape(len(X), -1), wn * (pads + outwards[k]).reshape(len(X), -1), w * facing],
                axis=1,
            )

        x0 = np.concatenate([Rotation.from_matrix(T0s[:, :3, :3]).as_rotvec(), T0s[:, :3, 3], a0s], axis=1)
        big = np.full(6, np.inf)
        x = batched_least_squares(residuals, x0, np.r_[-big, lo], np.r_[big, hi], iterations=BATCHED_ITERATIONS)
        T = np.tile(np.eye(4), (len(x), 1, 1))
        T[:, :3, :3] = Rotation.from_rotvec(x[:, :3]).as_matrix()
        T[:, :3, 3] = x[:, 3:6]
        return T, x[:, 6:]

    def _refine(self, gripper: Gripper, target, outward, n_world, T0, a0):
        lo, hi = gripper.actuator_ranges.T
        w, wn = self.config.approach_weight, self.config.normal_weight
        approach_palm = gripper.approach_palm

        def residuals_batch(X: np.ndarray) -> np.ndarray:
            R = rotvec_matrices(X[:, :3])  # Rotation.from_rotvec(...).as_matrix(), bit for bit
            tips_palm, pads_palm = gripper.fingertip_frames_palm(X[:, 6:])
            tips = np.einsum("bij,bnj->bni", R, tips_palm) + X[:, None, 3:6]
            pads = np.einsum("bij,bnj->bni", R, pads_palm)
            facing = R @ approach_palm + n_world  # the approach axis points against the plane normal
            return np.concatenate(
                [(tips - target).reshape(len(X), -1), wn * (pads + outward).reshape(len(X), -1), w * facing], axis=1
            )

        x0 = np.concatenate([Rotation.from_matrix(T0[:3, :3]).as_rotvec(), T0[:3, 3], a0])
        big = np.full(6, np.inf)
        x = bounded_least_squares(residuals_batch, x0, np.r_[-big, lo], np.r_[big, hi])
        return make_transform(Rotation.from_rotvec(x[:3]).as_matrix(), x[3:6]), x[6:]
