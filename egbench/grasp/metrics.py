"""Grasp quality metrics, vectorised over many contact sets.

``gqs-v1`` is the paper's Eq. 5 read as a map of the force-closure error E to (0, 1]:
``GQS = 2 − 2 / (1 + exp(−E))``, with E the differentiable force-closure estimator of Liu et al. (2021):
``E = ‖G c‖² + Σₖ relu(ε − λₖ(G Gᵀ))``, G = [I₃ … I₃ ; [x₁]× … [x_N]×] (6 × 3N), x object-centred and scaled by a
characteristic length, c the inward unit normals, ε = 0.01.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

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


def top_gqs(
    points: np.ndarray,
    outward_normals: np.ndarray,
    centre: np.ndarray,
    scale: float,
    k: int,
    accept: Callable[[np.ndarray], np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The ``k`` best of K sets by GQS, as ``np.argsort(-gqs(...), kind="stable")[:k]`` ranks them (ties in index
    order), and their scores: (indices (≤ k,), scores), bit for bit what scoring every set gives.

    Most sets of a random draw are far from force closure and never reach the top: E ≥ ‖G c‖² (the eigenvalue term
    is ≥ 0), and ‖G c‖² — the net force and torque of the unit normals — costs a fraction of E's 6 × 6 eigenvalues.
    So E is computed exactly only for the sets with the smallest bound, more of them until every other set's bound
    scores strictly below the k-th best exact score; each set's score is computed row by row as in ``gqs``.

    ``accept`` (indices (M,) → bools (M,)): rank only the sets it accepts, as if the others had been dropped first
    (indices still into all K). It is asked only about the sets scored in full, each once, so a costly filter (the
    workspace signature) runs on the few hundred sets that can reach the top instead of on every one."""
    n = len(points)
    verdict = np.zeros(n, dtype=np.int8)  # 0 not asked, 1 accepted, -1 refused

    def accepted(chosen: np.ndarray) -> np.ndarray:
        if accept is None:
            return np.ones(len(chosen), dtype=bool)
        ask = chosen[verdict[chosen] == 0]
        if len(ask):
            verdict[ask] = np.where(np.asarray(accept(ask), dtype=bool), 1, -1)
        return verdict[chosen] == 1

    if n <= 4 * k + 256:
        keep = np.flatnonzero(accepted(np.arange(n)))
        scores = gqs(points[keep], outward_normals[keep], centre, scale)
        best = np.argsort(-scores, kind="stable")[:k]
        return keep[best], scores[best]
    # coordinates as (3, K, N) planes: every product below is one pass over contiguous (K, N) arrays
    x, y, z = (np.moveaxis(np.asarray(points, float), -1, 0) - np.asarray(centre, float)[:, None, None]) / scale
    o = np.moveaxis(np.asarray(outward_normals, float), -1, 0)
    cx, cy, cz = -o / np.sqrt(o[0] ** 2 + o[1] ** 2 + o[2] ** 2)
    force = cx.sum(axis=1) ** 2 + cy.sum(axis=1) ** 2 + cz.sum(axis=1) ** 2
    torque = (
        (y * cz - z * cy).sum(axis=1) ** 2 + (z * cx - x * cz).sum(axis=1) ** 2 + (x * cy - y * cx).sum(axis=1) ** 2
    )
    bound = force + torque
    # A lower bound of the E that ``gqs`` computes, whatever its rounding (components of order 1, errors ~1e-15),
    # and the highest score it allows, with room for exp's last-place error.
    bound = bound * (1 - 1e-9) - 1e-12
    highest = 2.0 - 2.0 / (1.0 + np.exp(-bound)) + 1e-12
    m = 4 * k + 256
    while True:
        # the m smallest bounds, ties in any order: whichever sets are scored, the ones left out score strictly
        # below the k-th best when the loop ends, so they cannot change the top k or its order
        order = np.argpartition(bound, m - 1) if m < n else np.arange(n)
        chosen = np.sort(order[:m])
        chosen = chosen[accepted(chosen)]
        scores = gqs(points[chosen], outward_normals[chosen], centre, scale)
        best = np.argsort(-scores, kind="stable")[:k]
        # NaN anywhere compares False: then every set is scored
        if m >= n or (len(best) == k and np.all(highest[order[m:]] < scores[best[-1]])):
            return chosen[best], scores[best]
        m *= 4


def cloud_frame(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre and characteristic length (max radius) of an object cloud, for GQS."""
    centre = points.mean(axis=0)
    return centre, float(np.max(np.linalg.norm(points - centre, axis=1)))


def object_frame(vertices_world: np.ndarray, T_object_world: np.ndarray, about: str) -> tuple[np.ndarray, float]:
    """Centre and characteristic length GQS is scored in, from the object's true pose (not a partial cloud): the
    same contacts on the object score the same from any view. ``about``: ``"mesh_mean"`` (the mean of the mesh
    vertices and their largest distance from it) or ``"centre_of_mass"`` (the object frame's origin, which
    ``make_asset`` puts at the centre of mass, and the largest vertex distance from it)."""
    if about == "mesh_mean":
        return cloud_frame(vertices_world)
    centre = T_object_world[:3, 3].copy()
    return centre, float(np.max(np.linalg.norm(vertices_world - centre, axis=1)))


EPSILON_VERSION = "epsilon-q1-v1"


def friction_cone_wrenches(
    points: np.ndarray,
    outward_normals: np.ndarray,
    centre: np.ndarray,
    scale: float,
    mu: float,
    edges: int = 8,
    torsion: float = 0.0,
) -> np.ndarray:
    """Unit contact forces on the edges of linearised friction cones and their wrenches: (K, N, 3) → (K, N·edges, 6),
    or (K, N·(edges + 2), 6) with soft-finger ``torsion``.

    Torques are taken about ``centre`` and divided by ``scale`` so forces and torques are commensurate. ``torsion``
    (m) is the largest moment about the normal per unit normal force (MuJoCo's condim-4 torsional friction); with it
    two opposed contacts can resist twist about their axis.
    """
    n = -np.asarray(outward_normals, float)  # forces push into the object
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    helper = np.where(np.abs(n[..., :1]) < 0.9, np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))
    t1 = np.cross(n, helper)
    t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
    t2 = np.cross(n, t1)
    angles = 2 * np.pi * np.arange(edges) / edges
    forces = n[..., None, :] + mu * (
        np.cos(angles)[:, None] * t1[..., None, :] + np.sin(angles)[:, None] * t2[..., None, :]
    )  # (K, N, E, 3)
    forces /= np.linalg.norm(forces, axis=-1, keepdims=True)
    arms = (np.asarray(points, float) - centre) / scale
    torques = np.cross(arms[..., None, :], forces)
    K = forces.shape[0]
    wrenches = np.concatenate([forces, torques], axis=-1)
    if torsion > 0:
        # The pure normal force with the largest twist either way: two wrenches per contact instead of doubling
        # every edge, a slightly smaller (conservative) hull that keeps qhull fast.
        normal_torque = np.cross(arms, n)
        twist = torsion / scale * n
        twisted = [np.concatenate([n, normal_torque + sign * twist], axis=-1) for sign in (1.0, -1.0)]
        wrenches = np.concatenate([wrenches, np.stack(twisted, axis=-2)], axis=-2)
    return wrenches.reshape(K, -1, 6)


class EpsilonQhullWarning(RuntimeWarning):
    """ε could not be computed for a contact set (qhull failed, or its wrenches are not finite): it is NaN."""


def epsilon_quality(
    points: np.ndarray,
    outward_normals: np.ndarray,
    centre: np.ndarray,
    scale: float,
    mu: float = 0.5,
    edges: int = 8,
    torsion: float = 0.0,
) -> np.ndarray:
    """Ferrari–Canny Q1 for K contact sets (K, N, 3) → (K,): the radius of the largest ball around the origin inside
    the convex hull of the contact wrenches (0 when the origin is outside: no force closure, or when the wrenches
    span less than 6-D: a degenerate set).

    NaN where qhull fails on a set whose wrenches do span 6-D (after a second try with joggled input): its quality
    is unknown, not 0, and an ``EpsilonQhullWarning`` names the set and qhull's message. NaN is never ``> 0``, so
    such a set never counts as force closure."""
    from scipy.spatial import ConvexHull, QhullError

    wrenches = friction_cone_wrenches(points, outward_normals, centre, scale, mu, edges, torsion)
    out = np.zeros(len(wrenches))
    for k, w in enumerate(wrenches):
        if not np.all(np.isfinite(w)):
            out[k] = np.nan
            warnings.warn(EpsilonQhullWarning(f"contact set {k}: wrenches not finite; ε is NaN"), stacklevel=2)
            continue
        if np.linalg.matrix_rank(w, tol=1e-9) < 6:
            continue  # the wrenches span less than the 6-D space: a disturbance in the missing direction wins
        try:
            hull = ConvexHull(w)
        except QhullError:
            try:
                hull = ConvexHull(w, qhull_options="QJ")  # joggled: qhull's answer to precision trouble
            except QhullError as exc:
                out[k] = np.nan
                message = next((line for line in str(exc).splitlines() if line.strip()), "qhull error")
                warnings.warn(
                    EpsilonQhullWarning(f"contact set {k}: qhull failed ({message}); ε is NaN (unknown), not 0"),
                    stacklevel=2,
                )
                continue
        # Facets are a·x + b ≤ 0 with unit a; the origin's distance to each is -b, all positive iff it is inside.
        out[k] = max(0.0, float(np.min(-hull.equations[:, -1])))
    return out


def force_closure_share(
    points: np.ndarray,
    outward_normals: np.ndarray,
    centre: np.ndarray,
    scale: float,
    mus: tuple[float, ...] = (0.2, 0.4, 0.6, 0.8, 1.0, 1.2),
    edges: int = 8,
    torsion: float = 0.0,
) -> dict[float, float]:
    """Share of the K sets in force closure (ε > 0) for each friction coefficient (graspnetAPI's μ sweep)."""
    return {
        mu: float(np.mean(epsilon_quality(points, outward_normals, centre, scale, mu, edges, torsion) > 0))
        for mu in mus
    }
