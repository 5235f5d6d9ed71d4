"""Data classes passed between the trial protocol and the plugins.

Frames are named in fields: ``*_world`` is the world frame (table top at z = 0), ``*_palm`` the gripper's palm
frame. Units are SI: metres, radians, seconds, kilograms.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import json
from typing import Any

import numpy as np


class FailureReason(enum.StrEnum):
    """The closed set of reasons a trial fails (``error:<type>`` carries an exception class name)."""

    IK_UNREACHABLE = "ik_unreachable"
    COLLISION_ON_APPROACH = "collision_on_approach"
    NO_CONTACT = "no_contact"
    SLIPPED = "slipped"
    SIM_UNSTABLE = "sim_unstable"
    GENERATOR_EMPTY = "generator_empty"

    @staticmethod
    def error(exc: BaseException) -> str:
        return f"error:{type(exc).__name__}"


MAX_HULL_VERTICES = 128
SUPPORT_MARGIN = 0.002  # m


def collision_hull(vertices: np.ndarray, max_vertices: int = MAX_HULL_VERTICES) -> np.ndarray:
    """Vertices of the convex hull, at most ``max_vertices`` of them (farthest-point sampled, deterministically):
    engines cook hulls their own way (PhysX drops vertices past ~130, and merges near-coplanar ones on small
    objects), so the harness fixes one shape that every backend can take as it is."""
    from scipy.spatial import ConvexHull

    from egbench.pointcloud import farthest_point_sampling

    hull = vertices[ConvexHull(vertices).vertices]
    if len(hull) > max_vertices:
        subset = hull[farthest_point_sampling(hull, max_vertices, np.random.default_rng(0))]
        hull = subset[ConvexHull(subset).vertices]
    return hull


@dataclasses.dataclass(frozen=True)
class ObjectAsset:
    """A rigid object as a triangle mesh in its own frame (metres)."""

    name: str
    vertices: np.ndarray  # (V, 3)
    faces: np.ndarray  # (F, 3) int
    mass: float
    source: str  # object set name
    friction: float = 0.8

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
        or the other, and the same seed would not give the same rest pose."""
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


@dataclasses.dataclass(frozen=True)
class ObjectCloud:
    """An observed, segmented object point cloud with outward unit normals."""

    points: np.ndarray  # (M, 3)
    normals: np.ndarray  # (M, 3), outward
    frame: str = "world"


@dataclasses.dataclass(frozen=True)
class ContactSet:
    """N contact points on the object, with outward normals, and the generator's score."""

    points: np.ndarray  # (N, 3)
    normals: np.ndarray  # (N, 3)
    score: float  # the generator's own ranking value; the harness computes GQS itself


@dataclasses.dataclass(frozen=True)
class GraspPlan:
    """What the IK solver decided: wrist pose, actuator targets and the predicted fit per finger."""

    T_palm_world: np.ndarray  # (4, 4)
    actuators: np.ndarray  # (A,) actuator targets
    targets_world: np.ndarray  # (N, 3) the contact points, in finger order
    predicted_tips_world: np.ndarray  # (N, 3) fingertips the model predicts for this plan
    residual_per_finger: np.ndarray  # (N,) metres
    reachable: bool
    approach_world: np.ndarray  # (3,) unit vector the palm moves along to reach the object
    solve_time_s: float = 0.0


@dataclasses.dataclass
class ExecutionOutcome:
    """What the simulator observed while executing a plan (judged by ``egbench.judge``)."""

    object_displacement_on_approach_m: float
    fingers_in_contact_after_close: int
    fingers_in_contact_at_end: int
    object_lift_m: float  # rise of the object's lowest point above the table at the end of the hold
    unstable: bool
    achieved_tips_world: np.ndarray  # (N, 3) fingertips after closing
    sim_steps: int
    trace: dict[str, Any] = dataclasses.field(default_factory=dict)  # time series for the recorder


@dataclasses.dataclass(frozen=True)
class TrialSpec:
    """One trial: the coordinates in a suite's product and the seed derived from them."""

    suite: str
    simulator: str
    gripper: str
    arm: str
    generator: str
    ik_solver: str
    object_set: str
    object_name: str
    trial_index: int
    seed: int
    suite_seed: int
    protocol: dict[str, Any]
    plugin_options: dict[str, dict[str, Any]]

    @property
    def trial_id(self) -> str:
        """Stable, filename-safe id: the coordinates plus a short hash of everything else."""
        import hashlib

        digest = hashlib.sha256(self.canonical_json().encode()).hexdigest()[:10]
        obj = self.object_name.replace("/", "-")
        return (
            f"{self.simulator}.{self.gripper}.{self.generator}.{self.ik_solver}."
            f"{self.object_set}-{obj}.{self.trial_index:03d}.{digest}"
        )

    def canonical_json(self) -> str:
        return json.dumps(dataclasses.asdict(self), sort_keys=True, separators=(",", ":"))

    @staticmethod
    def from_json(text: str) -> TrialSpec:
        return TrialSpec(**json.loads(text))


@dataclasses.dataclass
class TrialResult:
    """One finished trial, as stored: success, failure reason, scores, timings."""

    trial_id: str
    spec: TrialSpec
    success: bool
    failure: str | None
    gqs: float | None
    ik_error_mm: float | None  # mean per-finger distance between achieved fingertip and target
    ik_residual_mm: float | None  # the solver's own prediction of that
    timings_s: dict[str, float]
    recording: str | None
    backend: dict[str, Any]
    details: dict[str, Any] = dataclasses.field(default_factory=dict)

    def payload_json(self) -> str:
        payload = dataclasses.asdict(self)
        payload.pop("spec")
        return json.dumps(payload, sort_keys=True, default=_json_default)


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON-serialisable: {type(value).__name__}")
