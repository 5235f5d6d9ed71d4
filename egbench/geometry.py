"""Rigid transforms (4×4 homogeneous, ``T_child_parent`` maps child-frame points into the parent frame)."""

from __future__ import annotations

import functools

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
    kernels = _rotation_kernels()
    if kernels is None:
        x, y, z, w = Rotation.from_matrix(R).as_quat()
    else:
        x, y, z, w = kernels.as_quat(kernels.from_matrix(np.asarray(R, float)[None], False), False)[0]
    return np.array([w, x, y, z])


def quats_wxyz(R: np.ndarray) -> np.ndarray:
    """``quat_wxyz`` of each rotation of (K, 3, 3) → (K, 4): one call of scipy's kernels for all K where that gives
    every row what one call per row gives, bit for bit (checked once, at first use); else row by row. A wrist path
    is converted once per control tick instead of once per physics step."""
    R = np.asarray(R, float)
    kernels = _rotation_kernels() if _batched_quats_exact() else None
    if kernels is None:
        return np.array([quat_wxyz(r) for r in R]).reshape(len(R), 4)
    xyzw = np.asarray(kernels.as_quat(kernels.from_matrix(np.ascontiguousarray(R), False), False))
    return xyzw[:, [3, 0, 1, 2]]


@functools.cache
def _batched_quats_exact() -> bool:
    kernels = _rotation_kernels()
    if kernels is None:
        return False
    rng = np.random.default_rng(1)
    for size in (1, 2, 7, 40):
        R0, R1 = Rotation.random(2, random_state=rng).as_matrix()
        path = _slerp_public(R0, R1, np.arange(1, size + 1) / size)
        batched = np.asarray(kernels.as_quat(kernels.from_matrix(np.ascontiguousarray(path), False), False))
        if not all(np.array_equal(batched[k][[3, 0, 1, 2]], quat_wxyz(path[k])) for k in range(size)):
            return False
    return True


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


def pose_difference(T_a: np.ndarray, T_b: np.ndarray) -> tuple[float, float]:
    """Distance (m) between two poses' origins and the angle (rad) of the rotation from one to the other."""
    cos = (np.trace(T_a[:3, :3].T @ T_b[:3, :3]) - 1) / 2
    return float(np.linalg.norm(T_b[:3, 3] - T_a[:3, 3])), float(np.arccos(np.clip(cos, -1.0, 1.0)))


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


def _slerp_public(R0: np.ndarray, R1: np.ndarray, s: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Slerp

    return Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([R0, R1])))(s).as_matrix()


def _slerp_kernels(kernels, R0: np.ndarray, R1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``_slerp_public`` as the same calls of scipy's Cython kernels that ``Rotation`` and ``Slerp`` make, in the
    same order on the same arrays, without their Python layer (which costs ~0.5 ms a call)."""
    if len(s) and not (s.min() >= 0.0 and s.max() <= 1.0):
        return _slerp_public(R0, R1, s)  # its error message
    q = np.stack([_matrix_quat(kernels, R0), _matrix_quat(kernels, R1)])  # from_matrix of both, row by row
    q0 = kernels.from_quat(q[:1], normalize=False, copy=True, scalar_first=False)
    q1 = kernels.from_quat(q[1:], normalize=False, copy=True, scalar_first=False)
    relative = kernels.from_quat(
        np.asarray(kernels.compose_quat(kernels.inv(q0), q1)), normalize=True, copy=False, scalar_first=False
    )
    rotvec = np.asarray(kernels.as_rotvec(relative, False))
    ind = np.zeros(len(s), dtype=np.intp)  # Slerp's interval of every s in [0, 1]: the one
    alpha = (s - 0.0) / 1.0  # (s - times[0]) / timedelta[0]
    start = kernels.from_quat(np.take(np.asarray(q0), ind, axis=0), normalize=False, copy=True, scalar_first=False)
    steps = kernels.from_rotvec(rotvec[ind[:, None], np.arange(3)] * alpha[:, None], False)
    composed = kernels.from_quat(
        np.asarray(kernels.compose_quat(start, steps)), normalize=True, copy=False, scalar_first=False
    )
    return np.asarray(kernels.as_matrix(composed))


_RECENT_QUATS: dict[bytes, np.ndarray] = {}


def _matrix_quat(kernels, R: np.ndarray) -> np.ndarray:
    """``from_matrix`` of one rotation matrix (its checks cost ~80 µs), remembered for the last few matrices: a
    wrist moved tick by tick slerps from the pose it was last sent to, whose quaternion is then already known."""
    key = R.tobytes()
    q = _RECENT_QUATS.get(key)
    if q is None:
        if len(_RECENT_QUATS) >= 8:
            _RECENT_QUATS.pop(next(iter(_RECENT_QUATS)))
        q = _RECENT_QUATS[key] = np.asarray(kernels.from_matrix(R[None], False))[0]
    return q


@functools.cache
def _rotation_kernels():
    """scipy's Cython rotation kernels (a private module), used where they give exactly what the public
    ``Rotation``/``Slerp`` give: checked once, bit for bit, on random poses; else None (the public API is used)."""
    try:
        import scipy.spatial.transform._rotation_cy as kernels

        rng = np.random.default_rng(0)
        R = Rotation.random(8, random_state=rng).as_matrix()
        s = np.concatenate([[0.0, 1.0], rng.random(6)])
        for R0, R1 in zip(R[::2], R[1::2], strict=True):
            if not np.array_equal(_slerp_kernels(kernels, R0, R1, s), _slerp_public(R0, R1, s)):
                return None
            v = rng.normal(size=(5, 4))[:, :3] * 2.0  # a strided view, as the IK passes
            if not np.array_equal(_rotvec_kernels(kernels, v), Rotation.from_rotvec(v).as_matrix()):
                return None
            x, y, z, w = Rotation.from_matrix(R0).as_quat()
            if not np.array_equal(kernels.as_quat(kernels.from_matrix(R0[None], False), False)[0], [x, y, z, w]):
                return None
        return kernels
    except Exception:  # another scipy: the public API
        return None


def _rotvec_kernels(kernels, rotvec: np.ndarray) -> np.ndarray:
    """``Rotation.from_rotvec(rotvec).as_matrix()`` for (B, 3) as the two kernel calls it makes."""
    return np.asarray(kernels.as_matrix(kernels.from_rotvec(np.ascontiguousarray(rotvec, float), False)))


def rotvec_matrices(rotvec: np.ndarray) -> np.ndarray:
    """Rotation matrices of rotation vectors, (B, 3) → (B, 3, 3): ``Rotation.from_rotvec(rotvec).as_matrix()``,
    bit for bit, without its Python layer (~0.25 ms a call, called per residual evaluation by the IK)."""
    kernels = _rotation_kernels()
    rotvec = np.asarray(rotvec, float)
    if kernels is None or rotvec.ndim != 2 or rotvec.shape[1] != 3:
        return Rotation.from_rotvec(rotvec).as_matrix()
    return _rotvec_kernels(kernels, rotvec)


def interpolate_poses(T0: np.ndarray, T1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Poses at fractions s ∈ [0, 1] between two poses: linear in position, slerp in rotation → (K, 4, 4). The
    poses at 0 and 1 are ``T0`` and ``T1`` to the bit (a slerp's round-off there would make a wrist that ended a
    path at ``T1`` differ from one commanded ``T1``, and a held wrist look like a moving one)."""
    s = np.asarray(s, float)
    kernels = _rotation_kernels()
    R0, R1 = np.asarray(T0[:3, :3], float), np.asarray(T1[:3, :3], float)
    out = np.zeros((len(s), 4, 4))
    out[:, :3, :3] = _slerp_public(R0, R1, s) if kernels is None else _slerp_kernels(kernels, R0, R1, s)
    out[:, :3, 3] = (1 - s)[:, None] * T0[:3, 3] + s[:, None] * T1[:3, 3]
    out[:, 3, 3] = 1.0
    out[s == 0.0] = T0
    out[s == 1.0] = T1
    return out


def interpolate_pose_pairs(T0: np.ndarray, T1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``interpolate_poses(T0[k], T1[k], s)`` for each of K pose pairs (K, 4, 4) → (K, len(s), 4, 4), bit for bit, in
    one call of scipy's kernels for all pairs where that gives each pair what its own call gives (checked once, at
    first use); else pair by pair. A wrist ramp's paths between its ticks are computed at once, not one tick at a
    time (~0.1 ms a call, most of it scipy's checks of each new rotation)."""
    T0, T1, s = np.asarray(T0, float), np.asarray(T1, float), np.asarray(s, float)
    kernels = _rotation_kernels() if _batched_slerp_exact() else None
    if kernels is None or not len(T0) or not (s.min(initial=0.0) >= 0.0 and s.max(initial=0.0) <= 1.0):
        return np.array([interpolate_poses(a, b, s) for a, b in zip(T0, T1, strict=True)]).reshape(
            len(T0), len(s), 4, 4
        )
    out = np.zeros((len(T0), len(s), 4, 4))
    out[:, :, :3, :3] = _slerp_pairs_kernels(kernels, T0[:, :3, :3], T1[:, :3, :3], s)
    out[:, :, :3, 3] = (1 - s)[None, :, None] * T0[:, None, :3, 3] + s[None, :, None] * T1[:, None, :3, 3]
    out[:, :, 3, 3] = 1.0
    out[:, s == 0.0] = T0[:, None]
    out[:, s == 1.0] = T1[:, None]
    return out


def _slerp_pairs_kernels(kernels, R0: np.ndarray, R1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``_slerp_kernels`` of each pair (K, 3, 3) → (K, len(s), 3, 3): its kernel calls on all pairs' rows at once."""
    K, n = len(R0), len(s)
    q0 = kernels.from_quat(
        np.asarray(kernels.from_matrix(np.ascontiguousarray(R0), False)), normalize=False, copy=True, scalar_first=False
    )
    q1 = kernels.from_quat(
        np.asarray(kernels.from_matrix(np.ascontiguousarray(R1), False)), normalize=False, copy=True, scalar_first=False
    )
    relative = kernels.from_quat(
        np.asarray(kernels.compose_quat(kernels.inv(q0), q1)), normalize=True, copy=False, scalar_first=False
    )
    rotvec = np.asarray(kernels.as_rotvec(relative, False))
    start = kernels.from_quat(np.repeat(np.asarray(q0), n, axis=0), normalize=False, copy=True, scalar_first=False)
    steps = kernels.from_rotvec(np.ascontiguousarray((rotvec[:, None, :] * s[None, :, None]).reshape(K * n, 3)), False)
    composed = kernels.from_quat(
        np.asarray(kernels.compose_quat(start, steps)), normalize=True, copy=False, scalar_first=False
    )
    return np.asarray(kernels.as_matrix(composed)).reshape(K, n, 3, 3)


@functools.cache
def _batched_slerp_exact() -> bool:
    kernels = _rotation_kernels()
    if kernels is None:
        return False
    rng = np.random.default_rng(2)
    R = Rotation.random(24, random_state=rng).as_matrix()
    R[3] = R[2]  # the same rotation at both ends, a tiny step, a half turn, an off-orthogonal one
    R[5] = R[4] @ Rotation.from_rotvec([1e-5, -2e-5, 0.0]).as_matrix()
    R[7] = R[6] @ Rotation.from_rotvec([np.pi, 0.0, 0.0]).as_matrix()
    R[8] = R[8] * (1 + 1e-9)
    try:
        for size in (1, 5, 8):
            s = np.arange(1, size + 1) / size
            batched = _slerp_pairs_kernels(kernels, R[0::2], R[1::2], s)
            if not all(
                np.array_equal(batched[k], _slerp_kernels(kernels, R[2 * k], R[2 * k + 1], s)) for k in range(12)
            ):
                return False
    except Exception:  # another scipy's kernels: pair by pair
        return False
    return True


def min_jerk(s):
    """Minimum-jerk time scaling of s ∈ [0, 1]: smooth start and stop (light linkages open up under a step)."""
    s = np.clip(s, 0.0, 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5
