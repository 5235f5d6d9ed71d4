"""Farthest point sampling compiled by numba (the optional ``fast`` extra): the numpy loop of
``egbench.grasp.pointcloud.farthest_points_from`` step for step, without its per-step interpreter cost. Imported only
when numba is installed; the numpy loop is the reference and the fallback (``tests/test_pointcloud.py`` holds the two
to the same choices)."""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def farthest_points_sorted(xyz: np.ndarray, m: int, start: int, axis: int) -> np.ndarray:
    """``m`` indices of farthest point sampling from ``start`` over finite coordinates ``xyz`` (3, n), with the same
    arithmetic and ties as the numpy loop: squared distances summed (dx² + dy²) + dz², the first of equal distances
    taken, and each step's update limited to the slab along ``axis`` that the current largest distance can reach (the
    points sorted along it, stably), which changes no choice."""
    n = xyz.shape[1]
    chosen = np.empty(m, np.int64)
    dist = np.full(n, np.inf, xyz.dtype)
    order = np.argsort(xyz[axis], kind="mergesort")
    along = np.empty((3, n), xyz.dtype)
    for j in range(n):
        for a in range(3):
            along[a, j] = xyz[a, order[j]]
    keys = along[axis]
    # the numpy loop's margin for the square root's and the subtraction's rounding
    widen = max(1e-9, 1e3 * np.finfo(xyz.dtype).eps)
    c = start
    for i in range(m):
        if i:
            largest = -np.inf
            for j in range(n):
                if dist[j] > largest:
                    largest = dist[j]
                    c = j
        chosen[i] = c
        reach = math.sqrt(dist[c]) * (1 + widen) + 1e-12
        cx, cy, cz = xyz[0, c], xyz[1, c], xyz[2, c]
        lo = np.searchsorted(keys, xyz[axis, c] - reach, side="left")
        hi = np.searchsorted(keys, xyz[axis, c] + reach, side="right")
        for j in range(lo, hi):
            dx = along[0, j] - cx
            dy = along[1, j] - cy
            dz = along[2, j] - cz
            d = (dx * dx + dy * dy) + dz * dz
            k = order[j]
            if d < dist[k]:
                dist[k] = d
    return chosen
