"""Point-cloud utilities: farthest point sampling, normal estimation, surface sampling."""

from __future__ import annotations

import bisect
import functools
import math

import numpy as np


def farthest_point_sampling(points: np.ndarray, m: int, rng: np.random.Generator) -> np.ndarray:
    """Indices of m points chosen greedily to be farthest from those already chosen (start seeded)."""
    n = len(points)
    if n == 0:
        return np.zeros(0, dtype=int)
    if m >= n:
        # Fewer points than asked: keep them all, repeating some so the cloud always has m points.
        extra = rng.choice(n, size=m - n, replace=True) if m > n else np.zeros(0, int)
        return np.concatenate([np.arange(n), extra])
    return farthest_points_from(np.asarray(points, float), m, int(rng.integers(n)))


def farthest_points_from(points: np.ndarray, m: int, start: int) -> np.ndarray:
    """``m`` (≤ len(points)) indices of greedy farthest point sampling from ``start``, computed in the points' own
    precision: each squared distance summed as (dx² + dy²) + dz², in that order, and the first of equal distances
    taken, so the choice is the same on every platform's numpy (and as a batched torch loop doing the same). With
    numba installed (the ``fast`` extra) and every coordinate finite, the same loop runs compiled
    (``egbench.grasp.fps_kernel``): the same choices, without the interpreter's cost per step."""
    points = np.asarray(points)
    compiled = points.dtype in (np.float32, np.float64) and _compiled_kernel() is not None
    if m > 0 and compiled and np.isfinite(points).all():
        xyz = np.ascontiguousarray(points.T)
        axis = int(np.argmax(xyz.max(axis=1) - xyz.min(axis=1)))
        return _compiled_kernel()(xyz, m, int(start), axis).astype(int)
    return farthest_points_numpy(points, m, start)


@functools.cache
def _compiled_kernel():
    """numba's farthest point sampling, or None without numba (imported once, on first use: numba's import and a
    cached kernel's load take ~0.5 s, which a process pays once)."""
    try:
        from egbench.grasp.fps_kernel import farthest_points_sorted
    except ImportError:
        return None
    return farthest_points_sorted


def farthest_points_numpy(points: np.ndarray, m: int, start: int) -> np.ndarray:
    """``farthest_points_from`` in numpy alone: the reference the compiled kernel is held to, and the path without
    numba or with non-finite coordinates."""
    n = len(points)
    # Coordinates as three contiguous rows, and every step's passes into preallocated buffers.
    xyz = np.ascontiguousarray(np.asarray(points).T)
    chosen = np.empty(m, dtype=int)
    chosen[0] = start
    dist = np.full(n, np.inf, dtype=xyz.dtype)
    squares = np.empty_like(xyz)
    d = np.empty_like(dist)
    # A step changes only the points nearer the new centre than their current distance, which is at most the
    # centre's own (the largest): none farther than that along any one axis, as each summand is at most the sum.
    # With the points sorted along their longest axis, those are a slice, found by bisection; the rest of the
    # arithmetic is the full pass's, so the choice is the same.
    finite = bool(np.isfinite(xyz).all())
    axis = int(np.argmax(xyz.max(axis=1) - xyz.min(axis=1))) if finite else 0
    order = np.argsort(xyz[axis], kind="stable")
    along = np.ascontiguousarray(xyz[:, order])
    keys = along[axis].tolist()
    # a hair wider than the largest distance, for its square root's and the subtraction's rounding in this precision
    widen = max(1e-9, 1e3 * float(np.finfo(xyz.dtype).eps))
    for i in range(m):
        if i:
            chosen[i] = int(dist.argmax())
        c = chosen[i]
        lo, hi = 0, n
        if finite:
            reach = math.sqrt(dist[c]) * (1 + widen) + 1e-12
            lo, hi = bisect.bisect_left(keys, xyz[axis, c] - reach), bisect.bisect_right(keys, xyz[axis, c] + reach)
        if hi - lo > n // 4:  # a full pass costs less than gathering most of the points
            np.subtract(xyz, xyz[:, c : c + 1], out=squares)
            np.square(squares, out=squares)
            np.add(squares[0], squares[1], out=d)
            np.add(d, squares[2], out=d)
            np.minimum(dist, d, out=dist)
            continue
        near = order[lo:hi]
        part = along[:, lo:hi] - xyz[:, c : c + 1]
        np.square(part, out=part)
        step = part[0] + part[1]
        step += part[2]
        dist[near] = np.minimum(dist[near], step)
    return chosen


def estimate_normals(
    points: np.ndarray, k: int = 16, viewpoint: np.ndarray | None = None, at: np.ndarray | None = None
) -> np.ndarray:
    """Unit normals by PCA over the k nearest neighbours, oriented towards the viewpoint.

    ``at`` (indices) limits the work to some points while their neighbours still come from the whole cloud. A
    camera sees only surfaces facing it, so orienting towards the camera gives outward normals.
    """
    from scipy.spatial import cKDTree

    k = min(k, len(points))
    query = points if at is None else points[at]
    _, idx = cKDTree(points).query(query, k=k)
    neighbours = points[idx]  # (M, k, 3)
    centred = neighbours - neighbours.mean(axis=1, keepdims=True)
    cov = np.einsum("mki,mkj->mij", centred, centred)
    _, vecs = np.linalg.eigh(cov)
    normals = vecs[:, :, 0]  # eigenvector of the smallest eigenvalue
    if viewpoint is not None:
        flip = np.einsum("mi,mi->m", normals, viewpoint - query) < 0
        normals[flip] *= -1
    return normals / np.linalg.norm(normals, axis=1, keepdims=True)


def sample_surface(
    vertices: np.ndarray, faces: np.ndarray, n: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """n points uniformly over a triangle mesh's area, with the faces' unit normals."""
    tri = vertices[faces]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = np.linalg.norm(cross, axis=1)
    face = rng.choice(len(faces), size=n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    t = tri[face]
    points = t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])
    normals = cross[face] / area[face, None]
    return points, normals
