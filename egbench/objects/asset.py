"""A rigid object as every backend simulates it: its mesh, and the collision hull, inertia and rest poses derived
from it once so that all engines take the same shape. Metres, kilograms."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

MAX_HULL_VERTICES = 128
SUPPORT_MARGIN = 0.002  # m


def collision_hull(vertices: np.ndarray, max_vertices: int = MAX_HULL_VERTICES) -> np.ndarray:
    """Vertices of the convex hull, at most ``max_vertices`` of them (farthest-point sampled, deterministically):
    engines cook hulls their own way (PhysX drops vertices past ~130, and merges near-coplanar ones on small
    objects), so the harness fixes one shape that every backend can take as it is."""
    from scipy.spatial import ConvexHull

    from egbench.grasp.pointcloud import farthest_point_sampling

    hull = vertices[ConvexHull(vertices).vertices]
    if len(hull) > max_vertices:
        subset = hull[farthest_point_sampling(hull, max_vertices, np.random.default_rng(0))]
        hull = subset[ConvexHull(subset).vertices]
    return hull


REST_POSES_VERSION = 1  # bump when the rest-pose analysis changes: old cache files are then ignored


def _rest_poses_path(hull_vertices: np.ndarray):
    """Where the rest poses of a hull are cached: by the hull's exact vertices and what computes them (trimesh's
    and scipy's versions, the support margin), next to the workspace cache (``EGBENCH_CACHE``)."""
    import hashlib

    import scipy
    import trimesh

    from egbench.hands.workspace import cache_dir

    digest = hashlib.sha256(np.ascontiguousarray(hull_vertices, dtype=float).tobytes()).hexdigest()[:24]
    tag = f"trimesh{trimesh.__version__}-scipy{scipy.__version__}-margin{SUPPORT_MARGIN}-v{REST_POSES_VERSION}"
    return cache_dir().parent / "rest_poses" / f"{digest}-{tag}.npz"


def _load_rest_poses(hull_vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    try:
        with np.load(_rest_poses_path(hull_vertices)) as data:
            return data["rotations"], data["probabilities"]
    except (OSError, KeyError, ValueError):  # not cached yet, or unreadable: computed again
        return None


def _store_rest_poses(hull_vertices: np.ndarray, rest: tuple[np.ndarray, np.ndarray]) -> None:
    """Written whole or not at all (a temporary file renamed), so concurrent workers never read half a file."""
    import os
    import tempfile

    path = _rest_poses_path(hull_vertices)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path.parent, suffix=".npz", delete=False) as tmp:
            np.savez(tmp, rotations=rest[0], probabilities=rest[1])
        os.replace(tmp.name, path)
    except OSError:  # a read-only cache: computed each time
        pass


_PROTOCOL_MASS: dict[int, tuple[ObjectAsset, ObjectAsset]] = {}  # one re-massed copy per asset: backends key on it


@dataclasses.dataclass(frozen=True)
class ObjectAsset:
    """A rigid object as a triangle mesh in its own frame (metres)."""

    name: str
    vertices: np.ndarray  # (V, 3)
    faces: np.ndarray  # (F, 3) int
    mass: float
    source: str  # object set name
    friction: float = 0.8
    known_mass: float | None = None  # the object set's own mass (YCB's URDFs), scaled with the mesh; None: unknown

    def with_protocol_mass(self, object_mass: str) -> ObjectAsset:
        """The asset a trial simulates under a protocol's ``object_mass`` rule: the object set's mass where it is
        known (``"object_set"``), else the hull-density mass the asset carries (``"density"``)."""
        if object_mass != "object_set" or self.known_mass is None or self.known_mass == self.mass:
            return self
        cached = _PROTOCOL_MASS.get(id(self))
        if cached is None or cached[0] is not self:
            cached = (self, dataclasses.replace(self, mass=self.known_mass))
            _PROTOCOL_MASS[id(self)] = cached
        return cached[1]

    @property
    def extents(self) -> np.ndarray:
        return self.vertices.max(axis=0) - self.vertices.min(axis=0)

    @functools.cached_property
    def hull_vertices(self) -> np.ndarray:
        """The collision shape every backend simulates: see ``collision_hull``."""
        return collision_hull(self.vertices)

    @functools.cached_property
    def hull_inertia(self) -> tuple[np.ndarray, np.ndarray]:
        """Principal moments (3,) (kg m²) and axes (3, 3, columns) about the centre of mass of the convex hull at
        uniform density: the rigid body every backend simulates."""
        import trimesh

        hull = trimesh.convex.convex_hull(self.hull_vertices)
        hull.density = self.mass / hull.volume
        moments, axes = np.linalg.eigh(hull.moment_inertia)
        if np.linalg.det(axes) < 0:
            axes[:, 0] = -axes[:, 0]
        return moments, axes

    @functools.cached_property
    def stable_rest_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """Orientations (K, 3, 3) in which the convex hull rests on a table, and their probabilities (K,), most
        probable first (trimesh's quasi-static analysis of a drop from a random orientation). Poses whose centre
        of mass lies within ``SUPPORT_MARGIN`` of the support polygon's edge are left out (for a rounded object,
        those nearest that margin are kept): on those, engines' different contact models tip the object one way
        or the other, and the same seed would not give the same rest pose. Cached on disk by the hull's vertices
        (``EGBENCH_CACHE``): every worker of every run needs them for each object it meets."""
        cached = _load_rest_poses(self.hull_vertices)
        if cached is not None:
            return cached
        rest = self._compute_rest_poses()
        _store_rest_poses(self.hull_vertices, rest)
        return rest

    def _compute_rest_poses(self) -> tuple[np.ndarray, np.ndarray]:
        import trimesh
        from scipy.spatial import ConvexHull

        hull = trimesh.convex.convex_hull(self.hull_vertices)
        transforms, probabilities = trimesh.poses.compute_stable_poses(hull, center_mass=np.zeros(3))
        rotations = transforms[:, :3, :3]
        margins = np.zeros(len(rotations))
        for i, R in enumerate(rotations):
            v = self.hull_vertices @ R.T
            support = v[v[:, 2] < v[:, 2].min() + 1e-6, :2]
            if len(support) >= 3:  # distance from the centre of mass (the origin) to the polygon's nearest edge
                margins[i] = float(np.min(-ConvexHull(support).equations[:, 2]))
        keep = margins >= min(SUPPORT_MARGIN, 0.8 * margins.max())
        return rotations[keep], probabilities[keep] / probabilities[keep].sum()
