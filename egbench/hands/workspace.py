"""Fingertip-workspace lookups shared by generators and solvers: pairwise-distance signatures in a KD-tree.

A row's signature (distances between every pair of fingertips) is invariant to the wrist pose, so a contact set
can be matched to workspace rows before any alignment.
"""

from __future__ import annotations

import dataclasses
import itertools
import os
from collections.abc import Iterator
from functools import cached_property, lru_cache
from pathlib import Path

import numpy as np

from egbench.hands.gripper import Gripper


@dataclasses.dataclass
class HandPalmRows:
    """Each workspace row's ``egbench.grasp.reach.HandPalm`` (collision points (L, 2C, 3), fingertip back-off
    (L, N)), filled as rows are asked for: ``known`` (L,) says which rows hold theirs (None: none yet)."""

    known: np.ndarray | None = None
    corners: np.ndarray | None = None
    backed_off: np.ndarray | None = None


@dataclasses.dataclass(frozen=True)
class WorkspaceIndex:
    tips_palm: np.ndarray  # (L, N, 3)
    pads_palm: np.ndarray  # (L, N, 3) unit pad normals
    actuators: np.ndarray  # (L, A)
    pairs: list[tuple[int, int]]
    tree: object  # scipy.spatial.cKDTree over (L, P) signatures

    @cached_property
    def sorted_tree(self) -> object:
        """A KD-tree over each row's signature sorted: rows near a contact set whatever the finger assignment."""
        from scipy.spatial import cKDTree

        return cKDTree(np.sort(self.signature(self.tips_palm), axis=1))

    def signature(self, points: np.ndarray) -> np.ndarray:
        """(..., N, 3) → (..., P) pairwise distances in the index's pair order."""
        return np.stack([np.linalg.norm(points[..., i, :] - points[..., j, :], axis=-1) for i, j in self.pairs], -1)

    def finger_orders(self, n: int) -> Iterator[list[int]]:
        """For every assignment of a set's N points to the fingers, the signature columns in the index's pair order:
        one set's pairs in another finger order are the same distances permuted."""
        column = {pair: k for k, pair in enumerate(self.pairs)}
        for perm in itertools.permutations(range(n)):
            yield [column[tuple(sorted((perm[i], perm[j])))] for i, j in self.pairs]

    def signature_distance(self, points: np.ndarray, within: float | None = None) -> np.ndarray:
        """Distance from each set's signature to the nearest row, over every finger assignment: (K, N, 3) → (K,).
        With ``within``, distances beyond it come back as inf (the tree search stops early there)."""
        best = np.full(points.shape[0], np.inf)
        signature = self.signature(points)
        bound = np.inf if within is None else _search_bound(within)
        for permuted in self.finger_orders(points.shape[-2]):
            d, _ = self.tree.query(signature[:, permuted], k=1, distance_upper_bound=bound)
            best = np.minimum(best, d)
        return best

    @cached_property
    def hand_palm_rows(self) -> HandPalmRows:
        """Per row, the hand's palm-frame geometry the clearance rules need, filled as rows are asked for
        (``egbench.grasp.reach.workspace_hand_palm``)."""
        return HandPalmRows()

    @cached_property
    def row_signatures(self) -> np.ndarray:
        """(L, P) every workspace row's signature, in the index's pair order (the rows of ``tree``)."""
        return self.signature(self.tips_palm)

    def signature_within(self, points: np.ndarray, tolerance: float, signature: np.ndarray | None = None) -> np.ndarray:
        """Whether each set's ``signature_distance(points, within=tolerance)`` is ≤ ``tolerance``: (K, N, 3) → (K,)
        bools, the same decision with less work. Sorting is 1-Lipschitz (‖sort a − sort b‖ ≤ ‖a − πb‖ for any
        permutation π), so a set whose sorted signature is farther than the tolerance from every row's sorted
        signature matches no row in any finger order: one query rejects it. A set within the tolerance of the row
        that query found, in some finger order and by a margin far above rounding, is in: the tree's search in that
        order finds a row at most that far. The others are tried order by order as ``signature_distance`` does,
        each set until one order matches (the minimum is then within). ``signature``: ``self.signature(points)``
        when the caller has it already."""
        signature = self.signature(points) if signature is None else signature
        bound = _search_bound(tolerance)  # signature_distance's, so each order's distance is the same
        # margin for the sorted distances' own rounding: a set is dropped only when far beyond the tolerance
        loose = bound * (1 + 1e-6) + 1e-12
        d_sorted, nearest = self.sorted_tree.query(np.sort(signature, axis=1), k=1, distance_upper_bound=loose)
        pending = np.flatnonzero(~(d_sorted > loose))  # NaN stays pending, as signature_distance decides it
        inside = np.zeros(len(signature), dtype=bool)
        orders = list(self.finger_orders(points.shape[-2]))
        # the sure ones, against the found row alone: squared distances a millionth of the tolerance inside it
        sure_within = (tolerance * (1 - 1e-6)) ** 2
        unsure = pending[nearest[pending] < len(self.row_signatures)]
        rows = self.row_signatures[nearest[unsure]]
        for permuted in orders:
            if len(unsure) == 0:
                break
            sure = ((signature[unsure][:, permuted] - rows) ** 2).sum(axis=1) <= sure_within
            inside[unsure[sure]] = True
            unsure, rows = unsure[~sure], rows[~sure]
        pending = pending[~inside[pending]]
        for permuted in orders:
            if len(pending) == 0:
                break
            d, _ = self.tree.query(signature[pending][:, permuted], k=1, distance_upper_bound=bound)
            hit = d <= tolerance
            inside[pending[hit]] = True
            pending = pending[~hit]
        return inside


def _search_bound(tolerance: float) -> float:
    """The KD-tree's search radius for a tolerance: a hair above it, so a distance equal to it is still found."""
    return tolerance * (1 + 1e-9) + 1e-12


DEFAULT_ROWS = 4096
WORKSPACE_VERSION = 1  # bump when the sampling or the kinematics change: old cache files are then ignored


def workspace_index(gripper: Gripper, rows: int = DEFAULT_ROWS, seed: int = 0) -> WorkspaceIndex:
    """The workspace of a gripper with its signature KD-tree, built once per process (and from the disk cache)."""
    return _workspace_index(gripper, rows, seed)


@lru_cache(maxsize=32)
def _workspace_index(gripper: Gripper, rows: int, seed: int) -> WorkspaceIndex:
    from scipy.spatial import cKDTree

    workspace = fingertip_workspace(gripper, rows=rows, seed=seed)
    tips, actuators = workspace.tips_palm, workspace.actuators
    pads = gripper.fingertip_normals_palm(actuators)
    pairs = list(itertools.combinations(range(gripper.n_fingers), 2))
    index = WorkspaceIndex(tips, pads, actuators, pairs, None)
    return dataclasses.replace(index, tree=cKDTree(index.signature(tips)))


@dataclasses.dataclass(frozen=True)
class Workspace:
    """A gripper's fingertip workspace (paper §IV-A): L rows of N fingertips in the palm frame."""

    gripper: str
    content_hash: str
    backend: str  # "kinematic" (egbench's model) or a simulator plugin name
    seed: int
    tips_palm: np.ndarray  # (L, N, 3)
    actuators: np.ndarray  # (L, A)

    @property
    def flat(self) -> np.ndarray:
        """The paper's S ∈ R^{L×3N}: each row the N fingertips one after another."""
        return self.tips_palm.reshape(len(self.tips_palm), -1)

    def extents(self) -> np.ndarray:
        points = self.tips_palm.reshape(-1, 3)
        return points.max(axis=0) - points.min(axis=0)


def cache_dir() -> Path:
    root = os.environ.get("EGBENCH_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "egbench")
    return Path(root) / "workspaces"


def simulated_tips(gripper: Gripper, scene, actuators: np.ndarray, settle_s: float = 0.4) -> np.ndarray:
    """Fingertips (palm frame) after driving a simulated gripper from open to each actuator row and letting it come
    to rest, so closed loops are closed by the backend's own constraint solver: (L, A) → (L, N, 3)."""
    from egbench.geometry import apply, invert, make_transform

    T_palm_world = make_transform(np.eye(3), np.array([0.0, 0.0, 1.0]))  # high above the table
    T_world_palm = invert(T_palm_world)
    out = np.empty((len(actuators), gripper.n_fingers, 3))
    for i, a in enumerate(actuators):
        scene.set_gripper(T_palm_world, gripper.open_actuators)
        drive_to_rest(scene, T_palm_world, gripper.open_actuators, a, settle_s)
        out[i] = apply(T_world_palm, scene.fingertips_world())
    return out


def drive_to_rest(scene, T_palm_world: np.ndarray, start: np.ndarray, goal: np.ndarray, settle_s: float) -> None:
    """Ramp a simulated hand's actuator commands from ``start`` to ``goal`` (min-jerk, half of ``settle_s``) and
    hold them for the other half, the wrist held at ``T_palm_world``."""
    from egbench.geometry import min_jerk

    steps = 20
    for s in min_jerk(np.arange(1, steps + 1) / steps):  # a ramp: light linkages open up under a step change
        scene.command(T_palm_world, start + s * (goal - start))
        scene.step(settle_s / 2 / steps)
    scene.step(settle_s / 2)


def simulate_fingertips(gripper: Gripper, actuators: np.ndarray, backend: str, registry=None) -> np.ndarray:
    """``simulated_tips`` in a fresh scene of the simulator plugin ``backend``: (L, A) → (L, N, 3) palm frame."""
    from egbench.config.presets import resolve_protocol
    from egbench.registry import Registry

    registry = registry or Registry.default()
    simulator = registry.get("simulators", backend)()
    scene = simulator.make_scene(gripper, resolve_protocol("efficientgrasp-v1").camera.model_dump())
    try:
        return simulated_tips(gripper, scene, actuators)
    finally:
        scene.close()


def fingertip_workspace(
    gripper: Gripper, rows: int = 4096, seed: int = 0, backend: str = "kinematic", registry=None, use_cache=True
) -> Workspace:
    """Sample actuator space (scrambled Sobol, over each actuator's ``workspace_range``), run the model to rest,
    record the fingertips; cached on disk by the gripper folder's content hash, the backend, the row count and the
    seed."""
    path = cache_dir() / f"{gripper.name}-{gripper.content_hash}-{backend}-{rows}-{seed}-v{WORKSPACE_VERSION}.npz"
    if use_cache and path.is_file():
        with np.load(path) as data:
            return Workspace(gripper.name, gripper.content_hash, backend, seed, data["tips_palm"], data["actuators"])
    tips, actuators = gripper.workspace(rows, seed, gripper.workspace_ranges)
    if backend != "kinematic":
        tips = simulate_fingertips(gripper, actuators, backend, registry)
    workspace = Workspace(gripper.name, gripper.content_hash, backend, seed, tips, actuators)
    if use_cache:
        path.parent.mkdir(parents=True, exist_ok=True)
        import tempfile

        with tempfile.NamedTemporaryFile(dir=path.parent, suffix=".npz", delete=False) as tmp:
            np.savez_compressed(tmp, tips_palm=tips, actuators=actuators)
        Path(tmp.name).replace(path)  # atomic: concurrent writers or a crash never leave half a cache file
    return workspace


def chamfer(a: np.ndarray, b: np.ndarray) -> float:
    """Symmetric Chamfer distance between two point sets: mean nearest-neighbour distance both ways, halved."""
    from scipy.spatial import cKDTree

    da, _ = cKDTree(b).query(a)
    db, _ = cKDTree(a).query(b)
    return 0.5 * (float(da.mean()) + float(db.mean()))
