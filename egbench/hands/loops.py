"""Closed kinematic loops: every movable joint for actuator values, the loops closed over the passive joints, and
the gaps that remain."""

from __future__ import annotations

from functools import cached_property

import numpy as np

from egbench.hands.couplings import joint_targets
from egbench.hands.sampling import sobol_actuators
from egbench.hands.spec import ClosedLoopSpec
from egbench.hands.urdf import UrdfTree

LOOP_TOLERANCE = 1e-6  # m: a closed loop counts as closed below this gap


def loop_gaps_at(loops: list[ClosedLoopSpec], link_poses_world: dict[str, np.ndarray]) -> np.ndarray:
    """Distance between the two points of each closed loop for link poses a scene reports (any frame): (L,)."""
    gaps = []
    for loop in loops:
        TA, TB = link_poses_world[loop.link_a], link_poses_world[loop.link_b]
        gaps.append(np.linalg.norm(TA[:3, :3] @ loop.point_a + TA[:3, 3] - TB[:3, :3] @ loop.point_b - TB[:3, 3]))
    return np.array(gaps)


class LoopSolver:
    """The joint values of one gripper: driven joints from the couplings, passive ones solved by Gauss-Newton so
    that every closed loop closes."""

    def __init__(
        self,
        tree: UrdfTree,
        loops: list[ClosedLoopSpec],
        driven_joints: list[str],
        passive_joints: list[str],
        actuator_ranges: np.ndarray,
        coupling: tuple[np.ndarray, np.ndarray],
    ):
        self.tree = tree
        self.loops = loops
        self.passive_joints = passive_joints
        self.actuator_ranges = actuator_ranges
        self.coupling = coupling
        index = {name: i for i, name in enumerate(tree.movable_joints)}
        self._driven = [index[j] for j in driven_joints]
        self._passive = [index[j] for j in passive_joints]
        # the driven columns as a slice where they are consecutive (the usual case): a view, not a fancy index
        d = self._driven
        self._driven_columns = slice(d[0], d[-1] + 1) if d and d == list(range(d[0], d[-1] + 1)) else d
        self._n_movable = len(tree.movable_joints)

    def joint_values(self, actuators: np.ndarray) -> np.ndarray:
        """Every movable joint (``movable_joints`` order) for actuator values (B, A) → (B, M), closed loops
        closed by Gauss-Newton over the passive joints."""
        if not isinstance(actuators, np.ndarray) or actuators.ndim != 2 or actuators.dtype != np.float64:
            actuators = np.atleast_2d(np.asarray(actuators, float))
        q = self._open_chain(actuators)
        if self.loops and self.passive_joints:
            passive = self._passive
            seed_q, tree = self._seeds
            _, nearest = tree.query(self._normalised(actuators))
            target = q
            q = self._continuation(seed_q[nearest], target, passive, steps=2)
            gap = np.linalg.norm(self._residual(q).reshape(len(q), -1, 3), axis=2).max(axis=1)
            if np.any(gap > LOOP_TOLERANCE):  # far from every seed: the long way, from the zero pose
                stuck = gap > LOOP_TOLERANCE
                q[stuck] = self._continuation(np.zeros_like(q[stuck]), target[stuck], passive, steps=16)
            q[:, passive] = self._wrap_into_limits(q[:, passive])
        return q

    def loop_gap(self, actuators: np.ndarray) -> np.ndarray:
        """Largest distance between the two points of any closed loop, per configuration: (B, A) → (B,)."""
        q = self.joint_values(actuators)
        if not self.loops:
            return np.zeros(len(q))
        r = self._residual(q).reshape(len(q), -1, 3)
        return np.linalg.norm(r, axis=2).max(axis=1)

    def _open_chain(self, actuators: np.ndarray) -> np.ndarray:
        """Driven joints at their coupling targets, passive joints at zero: (B, A) → (B, M)."""
        q = np.zeros((len(actuators), self._n_movable))
        q[:, self._driven_columns] = joint_targets(self.coupling, actuators)
        return q

    def _wrap_into_limits(self, q_passive: np.ndarray) -> np.ndarray:
        """Limited revolute passive angles moved by whole turns to just above their lower limit, so a backend that
        enforces the URDF limits starts them inside (the loop solution is the same modulo 2π)."""
        by_name = {j.name: j for j in self.tree.joints}
        out = q_passive.copy()
        for k, name in enumerate(self.passive_joints):
            joint = by_name[name]
            if joint.kind == "revolute":
                lo = joint.limits[0]
                out[:, k] = np.mod(out[:, k] - lo, 2 * np.pi) + lo
        return out

    def _normalised(self, actuators: np.ndarray) -> np.ndarray:
        lo, hi = self.actuator_ranges.T
        return (actuators - lo) / (hi - lo)

    @cached_property
    def _seeds(self):
        """Closed configurations on a coarse low-discrepancy set of actuator values, each reached from the zero pose
        by continuation, with a KD-tree over their (normalised) actuators."""
        from scipy.spatial import cKDTree

        actuators = sobol_actuators(self.actuator_ranges, 256, seed=0)
        q = self._open_chain(actuators)
        q = self._continuation(np.zeros_like(q), q, self._passive, steps=16)
        return q, cKDTree(self._normalised(actuators))

    def _residual(self, q: np.ndarray) -> np.ndarray:
        frames = self.tree.frames(q)
        parts = []
        for loop in self.loops:
            TA, TB = frames[loop.link_a], frames[loop.link_b]
            pA = TA[:, :3, :3] @ np.array(loop.point_a) + TA[:, :3, 3]
            pB = TB[:, :3, :3] @ np.array(loop.point_b) + TB[:, :3, 3]
            parts.append(pA - pB)
        return np.concatenate(parts, axis=1)

    def _continuation(self, start: np.ndarray, target: np.ndarray, passive: list[int], steps: int) -> np.ndarray:
        """Close the loops at ``target``'s driven joints by moving them from a closed ``start`` in small steps, each
        solve warm-started by the last: the linkage keeps its assembly mode, as the real one does, where one jump
        to the target may land in the mirror-image mode."""
        path = start.copy()
        for t in np.linspace(1.0 / steps, 1.0, steps):
            solved = path[:, passive]
            path = start + t * (target - start)
            path[:, passive] = solved
            path = self._gauss_newton(path, passive)
        return path

    def _gauss_newton(self, q: np.ndarray, passive: list[int], iterations: int = 30) -> np.ndarray:
        """Damped Gauss-Newton on the passive joints, all configurations at once (the kinematics are batched)."""
        B, P, h = len(q), len(passive), 1e-7
        for _ in range(iterations):
            r = self._residual(q)
            if np.abs(r).max() < 1e-10:
                break
            probes = np.repeat(q[:, None], P, axis=1)
            probes[:, np.arange(P), passive] += h
            J = (self._residual(probes.reshape(B * P, -1)).reshape(B, P, -1) - r[:, None]) / h  # (B, P, R)
            JJt = J @ np.swapaxes(J, 1, 2) + 1e-9 * np.eye(P)
            step = np.linalg.solve(JJt, -(J @ r[:, :, None]))[..., 0]
            q[:, passive] += np.clip(step, -0.5, 0.5)
        return q
