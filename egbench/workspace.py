"""Fingertip-workspace lookups shared by generators and solvers: pairwise-distance signatures in a KD-tree.

A row's signature (distances between every pair of fingertips) is invariant to the wrist pose, so a contact set
can be matched to workspace rows before any alignment.
"""

from __future__ import annotations

import dataclasses
import itertools
from functools import lru_cache

import numpy as np

from egbench.gripper import Gripper


@dataclasses.dataclass(frozen=True)
class WorkspaceIndex:
    tips_palm: np.ndarray  # (L, N, 3)
    pads_palm: np.ndarray  # (L, N, 3) unit pad normals
    actuators: np.ndarray  # (L, A)
    pairs: list[tuple[int, int]]
    tree: object  # scipy.spatial.cKDTree over (L, P) signatures

    def signature(self, points: np.ndarray) -> np.ndarray:
        """(..., N, 3) → (..., P) pairwise distances in the index's pair order."""
        return np.stack([np.linalg.norm(points[..., i, :] - points[..., j, :], axis=-1) for i, j in self.pairs], -1)

    def signature_distance(self, points: np.ndarray) -> np.ndarray:
        """Distance from each set's signature to the nearest row, over every finger assignment: (K, N, 3) → (K,)."""
        n = points.shape[-2]
        best = np.full(points.shape[0], np.inf)
        for perm in itertools.permutations(range(n)):
            d, _ = self.tree.query(self.signature(points[:, list(perm)]), k=1)
            best = np.minimum(best, d)
        return best


@lru_cache(maxsize=32)
def workspace_index(gripper: Gripper, rows: int = 4096, seed: int = 0) -> WorkspaceIndex:
    from scipy.spatial import cKDTree

    tips, actuators = gripper.workspace(rows, seed)
    pads = gripper.fingertip_normals_palm(actuators)
    pairs = list(itertools.combinations(range(gripper.n_fingers), 2))
    index = WorkspaceIndex(tips, pads, actuators, pairs, None)
    return dataclasses.replace(index, tree=cKDTree(index.signature(tips)))
