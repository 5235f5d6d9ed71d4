"""Grasp quality metrics, vectorised over many contact sets.

``gqs-v1`` is the paper's Eq. 5 read as a map of the force-closure error E to (0, 1]:
``GQS = 2 − 2 / (1 + exp(−E))``, with E the differentiable force-closure estimator of Liu et al. (2021):
``E = ‖G c‖² + Σₖ relu(ε − λₖ(G Gᵀ))``, G = [I₃ … I₃ ; [x₁]× … [x_N]×] (6 × 3N), x object-centred and scaled by a
characteristic length, c the inward unit normals, ε = 0.01.
"""

from __future__ import annotations

import numpy as np

GQS_VERSION = "gqs-v1"
FORCE_CLOSURE_GQS = 0.75
_EPSILON = 0.01


def _skew(x: np.ndarray) -> np.ndarray:
    """(..., 3) → (..., 3, 3) cross-product matrices."""
    out = np.zeros((*x.shape, 3))
    out[..., 0, 1], out[..., 0, 2] = -x[..., 2], x[..., 1]
    out[..., 1, 0], out[..., 1, 2] = x[..., 2], -x[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -x[..., 1], x[..., 0]
    return out


def force_closure_error(
    points: np.ndarray, outward_normals: np.ndarray, centre: np.ndarray, scale: float
) -> np.ndarray:
    """E for K sets of N contacts: points, normals (K, N, 3) → (K,)."""
    points = np.asarray(points, float)
    x = (points - centre) / scale
    c = -np.asarray(outward_normals, float)
    c = c / np.linalg.norm(c, axis=-1, keepdims=True)
    K, N, _ = x.shape
    G = np.zeros((K, 6, 3 * N))
    for i in range(N):
        G[:, :3, 3 * i : 3 * i + 3] = np.eye(3)
        G[:, 3:, 3 * i : 3 * i + 3] = _skew(x[:, i])
    wrench = np.einsum("kij,kj->ki", G, c.reshape(K, 3 * N))
    eig = np.linalg.eigvalsh(G @ np.swapaxes(G, 1, 2))
    return np.sum(wrench**2, axis=1) + np.sum(np.maximum(_EPSILON - eig, 0.0), axis=1)


def gqs(points: np.ndarray, outward_normals: np.ndarray, centre: np.ndarray, scale: float) -> np.ndarray:
    """Grasp Quality Score in (0, 1] for K sets: (K, N, 3) → (K,); 1 is perfect force closure."""
    E = force_closure_error(points, outward_normals, centre, scale)
    return 2.0 - 2.0 / (1.0 + np.exp(-E))


def cloud_frame(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre and characteristic length (max radius) of an object cloud, for GQS."""
    centre = points.mean(axis=0)
    return centre, float(np.max(np.linalg.norm(points - centre, axis=1)))
