"""Random contact N-tuples on an observed cloud that a gripper could span (shared by contact generators and the
dataset generator, so both draw candidates the same way)."""

from __future__ import annotations

import itertools
from collections.abc import Callable
from functools import lru_cache

import numpy as np

from egbench.hands.gripper import Gripper
from egbench.hands.workspace import workspace_index


def candidate_tuples(
    points: np.ndarray,
    gripper: Gripper,
    rng: np.random.Generator,
    count: int,
    min_separation: float,
    span_filter: bool = True,
    signature_tolerance: float | None = None,
) -> np.ndarray:
    """Indices (K, N) of up to ``count`` random N-tuples of ``points``, N the gripper's fingers: contacts at least
    ``min_separation`` apart, no wider than the fingertip workspace, and (with ``signature_tolerance``) whose
    pairwise distances match a workspace row that closely."""
    idx = rng.integers(len(points), size=(count, gripper.n_fingers))
    return spannable(points, idx, gripper, min_separation, span_filter, signature_tolerance)


def spannable(
    points: np.ndarray,
    idx: np.ndarray,
    gripper: Gripper,
    min_separation: float,
    span_filter: bool = True,
    signature_tolerance: float | None = None,
) -> np.ndarray:
    """The index tuples (K, N) of ``idx`` that the gripper could span, by ``candidate_tuples``' rules."""
    if len(idx) == 0:
        return idx
    n = idx.shape[1]
    index = workspace_index(gripper) if span_filter or signature_tolerance is not None else None
    pairs = index.pairs if index is not None else list(itertools.combinations(range(n), 2))
    # each pair's distance once, computed as ``WorkspaceIndex.signature`` does, so it is the signature too
    first, second = (list(column) for column in zip(*pairs, strict=True)) if pairs else ([], [])
    p = points[idx]
    pairwise = np.linalg.norm(p[:, first] - p[:, second], axis=-1)  # (K, P)
    keep = (pairwise >= min_separation).all(axis=1)
    if span_filter:
        keep &= pairwise.max(axis=1, initial=0.0) <= gripper_span(gripper)
    idx, pairwise = idx[keep], pairwise[keep]
    if signature_tolerance is not None and len(idx):
        idx = idx[index.signature_within(points[idx], signature_tolerance, pairwise)]
    return idx


def signature_accept(
    points: np.ndarray, idx: np.ndarray, gripper: Gripper, signature_tolerance: float | None
) -> Callable[[np.ndarray], np.ndarray] | None:
    """``top_gqs``'s ``accept`` for the index sets ``idx`` (K, N) of ``points``: whether each asked set's pairwise
    distances match a workspace row within ``signature_tolerance``, as ``spannable`` decides it (None: no such
    rule). Ranking the span-filtered sets with it gives what filtering all of them first gives, while the
    signature's KD-tree queries run only on the sets that can reach the top."""
    if signature_tolerance is None:
        return None
    index = workspace_index(gripper)
    return lambda chosen: index.signature_within(points[idx[chosen]], signature_tolerance)


@lru_cache(maxsize=32)
def gripper_span(gripper: Gripper) -> float:
    """Largest distance between two fingertips anywhere in the workspace (computed once per gripper)."""
    tips = workspace_index(gripper).tips_palm
    d = np.linalg.norm(tips[:, :, None] - tips[:, None, :], axis=-1)
    return float(d.max())
