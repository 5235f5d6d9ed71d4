"""Rigid transforms (4×4 homogeneous, ``T_child_parent`` maps child-frame points into the parent frame)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def make_transform(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rotation
    T[:3, 3] = translation
    return T


def invert(T: np.ndarray) -> np.ndarray:
    R, t = T[..., :3, :3], T[..., :3, 3]
    out = np.zeros_like(T)
    Rt = np.swapaxes(R, -1, -2)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, t)
    out[..., 3, 3] = 1.0
    return out


def apply(T: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Transform (..., 3) points by a 4×4 transform."""
    return points @ T[:3, :3].T + T[:3, 3]


def rpy_matrix(rpy) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    return Rotation.from_euler("xyz", rpy).as_matrix()


def quat_wxyz(R: np.ndarray) -> np.ndarray:
    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return np.array([w, x, y, z])


def matrix_from_wxyz(q) -> np.ndarray:
    w, x, y, z = q
    return Rotation.from_quat([x, y, z, w]).as_matrix()


def transform_from_wxyz(q_wxyz, position) -> np.ndarray:
    """A pose read back from a physics engine; all NaN when the engine has blown up (a zero or non-finite
    quaternion), so the protocol's instability check sees it instead of a crash."""
    q = np.asarray(q_wxyz, float)
    norm = np.linalg.norm(q)
    if not np.isfinite(norm) or norm < 1e-9:
        return np.full((4, 4), np.nan)
    return make_transform(matrix_from_wxyz(q / norm), np.asarray(position, float))


def axis_angle_matrices(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rotations about one unit axis by a batch of angles: (B,) → (B, 3, 3), Rodrigues' formula."""
    kx, ky, kz = axis
    K = np.array([[0, -kz, ky], [kz, 0, -kx], [-ky, kx, 0]])
    s = np.sin(angles)[:, None, None]
    c = np.cos(angles)[:, None, None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def kabsch(source: np.ndarray, target: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """Proper rigid transform T (no reflection) minimising Σ wᵢ‖T·sᵢ − tᵢ‖²; batched over leading axes:
    (..., M, 3) → (..., 4, 4)."""
    source, target = np.asarray(source, float), np.asarray(target, float)
    w = np.ones(source.shape[-2]) if weights is None else np.asarray(weights, float)
    w = w / w.sum(axis=-1, keepdims=True)
    mu_s = np.einsum("...m,...mi->...i", w, source)
    mu_t = np.einsum("...m,...mi->...i", w, target)
    H = np.einsum("...mi,...m,...mj->...ij", source - mu_s[..., None, :], w, target - mu_t[..., None, :])
    U, _, Vt = np.linalg.svd(H)
    V, Ut = np.swapaxes(Vt, -1, -2), np.swapaxes(U, -1, -2)
    d = np.sign(np.linalg.det(V @ Ut))
    D = np.broadcast_to(np.eye(3), H.shape).copy()
    D[..., 2, 2] = np.where(d == 0, 1.0, d)
    R = V @ D @ Ut
    T = np.broadcast_to(np.eye(4), (*H.shape[:-2], 4, 4)).copy()
    T[..., :3, :3] = R
    T[..., :3, 3] = mu_t - np.einsum("...ij,...j->...i", R, mu_s)
    return T


def rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector a onto unit vector b."""
    a = a / np.linalg.norm(a)
    b = b / np.linalg.norm(b)
    v = np.cross(a, b)
    c = float(a @ b)
    if c < -1 + 1e-9:
        perp = np.cross(a, [1.0, 0, 0])
        if np.linalg.norm(perp) < 1e-6:
            perp = np.cross(a, [0, 1.0, 0])
        return Rotation.from_rotvec(np.pi * perp / np.linalg.norm(perp)).as_matrix()
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + K + K @ K / (1 + c)


def interpolate_poses(T0: np.ndarray, T1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Poses at fractions s ∈ [0, 1] between two poses: linear in position, slerp in rotation → (K, 4, 4)."""
    from scipy.spatial.transform import Slerp

    s = np.asarray(s, float)
    rots = Rotation.from_matrix(np.stack([T0[:3, :3], T1[:3, :3]]))
    out = np.zeros((len(s), 4, 4))
    out[:, :3, :3] = Slerp([0.0, 1.0], rots)(s).as_matrix()
    out[:, :3, 3] = (1 - s)[:, None] * T0[:3, 3] + s[:, None] * T1[:3, 3]
    out[:, 3, 3] = 1.0
    return out


def min_jerk(s):
    """Minimum-jerk time scaling of s ∈ [0, 1]: smooth start and stop (light linkages open up under a step)."""
    s = np.clip(s, 0.0, 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5
