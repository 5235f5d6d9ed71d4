"""UniGrasp's gripper feature (Shao et al. 2020; DESIGN §6), the one thing the baseline changes.

- Operation modes: every joint-limit corner of the gripper's D actuators plus the centre configuration, 2^D + 1
  configurations (``operation_modes``). The D here are egbench's actuators (a gripper's independent inputs):
  coupled joints follow their actuator, so a corner of the coupled joints' own limits is not a configuration the
  hand can take. The original counted modelled joints (257 for the Barrett, 33 for the Robotiq-3F, 9 for the
  Kinova); with egbench's models that is 17, 17 and 9.
- The "insufficient input" variant (the paper's *I* row, ``unigrasp-insufficient``): three of those
  configurations only, the centre and the two corners with every actuator at its lower or every one at its upper
  limit (the hand fully one way and fully the other), so the feature sees the extremes but not how the fingers
  move independently.
- Each configuration's cloud: 2048 points sampled once, area-weighted, on the link geometry (the URDF's collision
  shapes: boxes, spheres, cylinders, meshes) in each link's frame, posed by forward kinematics and expressed in
  the palm frame (``gripper_clouds``); deterministic (fixed seed).
- ``PointCloudAutoencoder``: a PointNet encoder (shared per-point 1×1 convolutions 64-128-128-256 with BatchNorm
  and ReLU, max-pooled → 256-d) and a fully connected decoder (256 → 512 → 1024 → P·3) trained with the Chamfer
  distance; the gripper feature is concat(mean, max, min) of the 256-d codes over the configurations → 768-d.
- Closed-loop grippers (``closed_loops`` in gripper.yaml, e.g. RUTH) cannot be represented by this tree model:
  ``gripper_input`` raises ``UnsupportedGripperError``, which a trial records as ``unsupported_gripper``.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import torch
from torch import nn

from egbench.errors import UnsupportedGripperError
from egbench.hands.gripper import Gripper

CLOUD_POINTS = 2048
SAMPLING_SEED = 0
FEATURES = {"unigrasp": "all", "unigrasp-insufficient": "insufficient"}


def operation_modes(gripper: Gripper, subset: str = "all") -> np.ndarray:
    """(C, A) actuator values: every corner of the actuator ranges (2^A, in binary order, the first actuator the
    most significant bit) then the centre; ``subset="insufficient"``: all-lower, all-upper and the centre (3)."""
    ranges = gripper.actuator_ranges
    lo, hi = ranges[:, 0], ranges[:, 1]
    centre = (lo + hi) / 2
    if subset == "insufficient":
        return np.stack([lo, hi, centre])
    if subset != "all":
        raise ValueError(f"operation-mode subset {subset!r}: all or insufficient")
    corners = [np.where(np.array(bits, bool), hi, lo) for bits in itertools.product((0, 1), repeat=len(lo))]
    return np.stack([*corners, centre])


def _shape_triangles(kind: str, size: list[float], mesh_file: str) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    if kind == "box":
        mesh = trimesh.creation.box(extents=size)
    elif kind == "sphere":
        mesh = trimesh.creation.icosphere(subdivisions=2, radius=size[0])
    elif kind == "cylinder":
        mesh = trimesh.creation.cylinder(radius=size[0], height=size[1], sections=24)
    elif kind == "mesh":
        mesh = trimesh.load(mesh_file, force="mesh")
        mesh.apply_scale(np.asarray(size if size else [1.0, 1.0, 1.0], float))
    else:
        raise ValueError(f"collision shape {kind!r}")
    return np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64)


def link_surface_points(gripper: Gripper, n: int = CLOUD_POINTS, seed: int = SAMPLING_SEED):
    """``n`` points on the hand's collision geometry, area-weighted: (link names (n,), points (n, 3) in their
    link's frame). The same every call (fixed seed)."""
    triangles, links = [], []
    for link, kind, size, T_shape_link, mesh_file in gripper.collision_shapes:
        vertices, faces = _shape_triangles(kind, size, mesh_file)
        vertices = vertices @ T_shape_link[:3, :3].T + T_shape_link[:3, 3]
        triangles.append(vertices[faces])
        links += [link] * len(faces)
    if not triangles:
        raise UnsupportedGripperError(f"unigrasp: {gripper.name} has no collision geometry to sample a cloud from")
    tri = np.concatenate(triangles)  # (T, 3, 3)
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    rng = np.random.default_rng(seed)
    chosen = rng.choice(len(tri), size=n, p=area / area.sum())
    u, v = rng.random((2, n))
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    t = tri[chosen]
    points = t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])
    return np.asarray(links)[chosen], points


def check_supported(gripper: Gripper) -> None:
    if gripper.spec.closed_loops:
        raise UnsupportedGripperError(
            f"unigrasp: {gripper.name} has closed kinematic loops (closed_loops in gripper.yaml), which UniGrasp's "
            "tree model of the hand cannot represent"
        )


def gripper_clouds(gripper: Gripper, subset: str = "all", n: int = CLOUD_POINTS) -> np.ndarray:
    """(C, n, 3) float32: the link cloud at each operation mode, in the palm frame."""
    from egbench.geometry import invert

    check_supported(gripper)
    modes = operation_modes(gripper, subset)
    links, points = link_surface_points(gripper, n)
    frames = gripper.link_transforms(modes)
    T_root_palm = invert(gripper.T_palm_root)
    out = np.empty((len(modes), n, 3))
    for link in np.unique(links):
        rows = links == link
        T = T_root_palm @ frames[str(link)]  # (C, 4, 4)
        out[:, rows] = np.einsum("cij,kj->cki", T[:, :3, :3], points[rows]) + T[:, None, :3, 3]
    return out.astype(np.float32)


def chamfer(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Symmetric Chamfer distance (mean squared nearest-neighbour distance both ways) of (B, P, 3) and (B, Q, 3)
    → (B,)."""
    d = torch.cdist(a, b) ** 2
    return d.min(dim=2).values.mean(dim=1) + d.min(dim=1).values.mean(dim=1)


class PointCloudAutoencoder(nn.Module):
    """UniGrasp's gripper encoder: a PointNet autoencoder of link clouds; the feature pools its codes over the
    operation modes. The same interface as ``WorkspaceAutoencoder`` (``dim``, ``gripper_input``, ``ae_loss``,
    ``feature``), so the PSSN and its training are unchanged."""

    code = 256

    def __init__(self, config):
        super().__init__()
        self.config = config
        self.subset = FEATURES[config.feature]
        self.dim = 3 * self.code
        layers: list[nn.Module] = []
        previous = 3
        for width in (64, 128, 128, self.code):
            layers += [nn.Conv1d(previous, width, 1), nn.BatchNorm1d(width), nn.ReLU()]
            previous = width
        self.encoder = nn.Sequential(*layers)
        self.decoder = nn.Sequential(
            nn.Linear(self.code, 512),
            nn.ReLU(),
            nn.Linear(512, 1024),
            nn.ReLU(),
            nn.Linear(1024, config.cloud_decoder_points * 3),
        )

    def gripper_input(self, gripper: Gripper) -> tuple[torch.Tensor, ...]:
        """(C, 2048, 3) clouds at the operation modes; ``UnsupportedGripperError`` for a closed-loop hand."""
        return (torch.as_tensor(gripper_clouds(gripper, self.subset, self.config.cloud_points)),)

    def encode(self, clouds: torch.Tensor) -> torch.Tensor:
        """(B, P, 3) clouds (metres, palm frame) → (B, 256) codes."""
        x = clouds * self.config.workspace_scale
        return self.encoder(x.transpose(1, 2)).max(dim=2).values

    def decode(self, code: torch.Tensor) -> torch.Tensor:
        return self.decoder(code).reshape(len(code), -1, 3) / self.config.workspace_scale

    def feature(self, inputs: tuple[torch.Tensor, ...]) -> torch.Tensor:
        """concat(mean, max, min) over the operation modes of the codes → (768,)."""
        codes = torch.cat([self.encode(chunk) for chunk in inputs[0].split(64)])
        return torch.cat([codes.mean(dim=0), codes.max(dim=0).values, codes.min(dim=0).values])

    def ae_loss(
        self, inputs: list[tuple[torch.Tensor, ...]], rng: np.random.Generator, rows: int, n_clouds: int
    ) -> torch.Tensor:
        """One step: ``n_clouds`` random operation modes of every gripper, ``rows`` random points of each,
        reconstructed; Chamfer in the scaled units (dm²), mean over the batch."""
        clouds = []
        for (c,) in inputs:
            modes = rng.choice(len(c), size=min(n_clouds, len(c)), replace=False)
            for m in modes:
                points = torch.as_tensor(rng.choice(c.shape[1], size=min(rows, c.shape[1]), replace=False))
                clouds.append(c[int(m)][points])
        batch = torch.stack(clouds)
        s = self.config.workspace_scale
        return chamfer(self.decode(self.encode(batch)) * s, batch * s).mean()


def describe(gripper: Gripper, subset: str = "all") -> dict[str, Any]:
    """Input size of the feature for a gripper: clouds and points (Table I)."""
    check_supported(gripper)
    return {"clouds": len(operation_modes(gripper, subset)), "points_per_cloud": CLOUD_POINTS}
