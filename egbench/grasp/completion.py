"""Completing an observed cloud with the side the camera does not see: its reflection through the object's
estimated vertical axis (where the normals' lines meet). Generators offer it as ``complete: mirror``."""

from __future__ import annotations

from typing import Literal

import numpy as np

from egbench.interfaces import ObjectCloud

Completion = Literal["none", "mirror"]


def vertical_axis(points: np.ndarray, normals: np.ndarray, regularise: float = 1e-3) -> np.ndarray:
    """(x, y) of the vertical line closest, in least squares, to every point's normal line (projected on the
    table plane): a cylinder's or sphere's axis, a box's centre when two of its sides are seen; pulled towards the
    centroid where the normals do not decide it (one flat face)."""
    n = np.asarray(normals, float)[:, :2]
    w = np.linalg.norm(n, axis=1)
    keep = w > 0.2  # normals nearly vertical say nothing about the axis
    centroid = points[:, :2].mean(axis=0)
    if keep.sum() < 3:
        return centroid
    u = n[keep] / w[keep, None]
    p = points[keep, :2]
    P = np.eye(2)[None] - u[:, :, None] * u[:, None, :]  # projectors onto each line's normal direction
    A = P.sum(axis=0) + regularise * len(p) * np.eye(2)
    b = np.einsum("kij,kj->i", P, p) + regularise * len(p) * centroid
    return np.linalg.solve(A, b)


def mirror_complete(points: np.ndarray, normals: np.ndarray, rng: np.random.Generator | None = None):
    """The observed cloud and its reflection through the estimated vertical axis, down-sampled (farthest point
    sampling) to the observed count: (points, normals, how many of the first rows are observed points)."""
    from egbench.grasp.pointcloud import farthest_point_sampling

    c = vertical_axis(points, normals)
    mirrored = points.copy()
    mirrored[:, :2] = 2 * c - points[:, :2]
    mirrored_normals = normals.copy()
    mirrored_normals[:, :2] *= -1
    both = np.concatenate([points, mirrored])
    keep = np.sort(farthest_point_sampling(both, len(points), rng or np.random.default_rng(0)))
    return both[keep], np.concatenate([normals, mirrored_normals])[keep]


def complete_cloud(cloud: ObjectCloud, completion: Completion) -> ObjectCloud:
    """The cloud a generator plans on: the observed one (``none``), or with its mirror image (``mirror``)."""
    if completion == "none":
        return cloud
    points, normals = mirror_complete(np.asarray(cloud.points, float), np.asarray(cloud.normals, float))
    return ObjectCloud(points, normals)
