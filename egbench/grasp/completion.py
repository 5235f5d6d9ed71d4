"""Completing an observed cloud with the side the camera does not see: its reflection through the object's
estimated vertical axis (where the normals' lines meet). Generators offer it as ``complete: mirror``; as
``complete: mirror_top``, the axis at the centroid of the seen top (``top_axis``); and as
``complete: mirror_footprint``, which keeps only the mirrored points that lie over the object's footprint as seen
(``FOOTPRINT_MARGIN``). Both put the mirrored points closer to the object's surface than ``mirror`` without
(yet) lifting measurably more objects in trials (docs/efficientgrasp.md, "Where the mirrored side is wrong")."""

from __future__ import annotations

from typing import Literal

import numpy as np

from egbench.interfaces import ObjectCloud

Completion = Literal["none", "mirror", "mirror_top", "mirror_footprint"]
# what a generator's ``complete`` option offers, for its description (each generator says its own default)
COMPLETION_CHOICES = (
    "'none': the observed cloud alone; 'mirror': with the observed points reflected through the object's estimated "
    "vertical axis (where the normals' lines meet), so contacts can lie on the side the camera does not see; "
    "'mirror_top': the axis at the centroid of the upward-facing points (the seen top); 'mirror_footprint': only the "
    "mirrored points over the (x, y) outline of the observed ones (within 10 mm)"
)

# ``mirror_top``'s axis: the camera looks down on the object, so it sees the whole of a box's or a standing can's
# top, whose centroid is on the axis, where the normals' lines give it only as well as the sides are seen (one side of
# a box: not at all along its normal). Points whose normal is this close to vertical are the top.
TOP_NORMAL_Z = 0.9
TOP_MIN_POINTS = 20  # fewer: no top seen, the normals' lines decide (``vertical_axis``)

# The camera looks down on the object, so the (x, y) outline of what it sees is close to the object's own (x, y)
# outline: a mirrored point outside it by more than this lies where the object is not (a bad axis, or an object
# the 180° turn does not map onto itself, e.g. a banana). On the 20 YCB views of seed 0 this drops 10.6k of the 18.0k
# mirrored points farther than 5 mm from the object's hull and 0.5k of the 23.0k within it (docs/efficientgrasp.md).
FOOTPRINT_MARGIN = 0.01  # m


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


def top_axis(points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """(x, y) of the centroid of the points facing up (the object's top as seen), or ``vertical_axis`` where fewer
    than ``TOP_MIN_POINTS`` face up."""
    up = np.asarray(normals, float)[:, 2] > TOP_NORMAL_Z
    if up.sum() < TOP_MIN_POINTS:
        return vertical_axis(points, normals)
    return np.asarray(points, float)[up, :2].mean(axis=0)


def outside_footprint(points_xy: np.ndarray, query_xy: np.ndarray) -> np.ndarray:
    """How far (m) each query point lies outside the convex hull of ``points_xy`` in the table plane (negative:
    inside, as deep as the nearest edge)."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(points_xy)
    except QhullError:  # the points on one line: no area to lie in
        return np.full(len(query_xy), np.inf)
    return (query_xy @ hull.equations[:, :2].T + hull.equations[:, 2]).max(axis=1)


def mirror_complete(
    points: np.ndarray,
    normals: np.ndarray,
    rng: np.random.Generator | None = None,
    footprint_margin: float | None = None,
    axis: Literal["normals", "top"] = "normals",
):
    """The observed cloud and its reflection through the estimated vertical axis (``normals``: ``vertical_axis``;
    ``top``: ``top_axis``), down-sampled (farthest point sampling) to the observed count: (points, normals). With
    ``footprint_margin`` (m), only the mirrored points within that distance of the observed points' (x, y) convex
    hull are added."""
    from egbench.grasp.pointcloud import farthest_point_sampling

    c = top_axis(points, normals) if axis == "top" else vertical_axis(points, normals)
    mirrored = points.copy()
    mirrored[:, :2] = 2 * c - points[:, :2]
    mirrored_normals = normals.copy()
    mirrored_normals[:, :2] *= -1
    if footprint_margin is not None:
        inside = outside_footprint(points[:, :2], mirrored[:, :2]) <= footprint_margin
        mirrored, mirrored_normals = mirrored[inside], mirrored_normals[inside]
    both = np.concatenate([points, mirrored])
    keep = np.sort(farthest_point_sampling(both, len(points), rng or np.random.default_rng(0)))
    return both[keep], np.concatenate([normals, mirrored_normals])[keep]


def complete_cloud(cloud: ObjectCloud, completion: Completion) -> ObjectCloud:
    """The cloud a generator plans on: the observed one (``none``), or with its mirror image through the normals'
    axis (``mirror``) or the top's centroid (``mirror_top``), or with the part of the former over the seen footprint
    (``mirror_footprint``)."""
    if completion == "none":
        return cloud
    margin = FOOTPRINT_MARGIN if completion == "mirror_footprint" else None
    points, normals = mirror_complete(
        np.asarray(cloud.points, float),
        np.asarray(cloud.normals, float),
        footprint_margin=margin,
        axis="top" if completion == "mirror_top" else "normals",
    )
    return ObjectCloud(points, normals)
