"""Rigid-transform helpers: the fast rotation path gives exactly what scipy's public API gives."""

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from egbench.geometry import interpolate_poses, make_transform, quat_wxyz


def _pairs(rng):
    """Random pose pairs, and the awkward ones: the same rotation, a tiny step, a half turn, off-orthogonal."""
    R = Rotation.random(40, random_state=rng).as_matrix()
    pairs = [(R[i], R[i + 1]) for i in range(0, 40, 2)]
    pairs.append((R[0], R[0]))
    pairs.append((R[1], R[1] @ Rotation.from_rotvec([1e-5, -2e-5, 0.0]).as_matrix()))
    pairs.append((R[2], R[2] @ Rotation.from_rotvec([np.pi, 0.0, 0.0]).as_matrix()))
    pairs.append((R[3] * (1 + 1e-9), R[4]))  # past scipy's orthogonality tolerance: projected first
    return [(make_transform(a, rng.normal(size=3)), make_transform(b, rng.normal(size=3))) for a, b in pairs]


def test_interpolated_poses_are_scipy_slerp_bit_for_bit_between_the_ends_and_the_ends_themselves_at_them(rng):
    for T0, T1 in _pairs(rng):
        for n in (1, 5, 18):
            s = np.arange(0, n + 1) / n
            got = interpolate_poses(T0, T1, s)
            want = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([T0[:3, :3], T1[:3, :3]])))(s).as_matrix()
            inside = slice(1, n)
            np.testing.assert_array_equal(got[inside, :3, :3], want[inside])
            np.testing.assert_array_equal(
                got[inside, :3, 3], ((1 - s)[:, None] * T0[:3, 3] + s[:, None] * T1[:3, 3])[inside]
            )
            # a wrist that ends a path is where a wrist commanded the end is, to the bit (else a hold after a lift
            # would be stepped as a motion)
            np.testing.assert_array_equal(got[0], T0)
            np.testing.assert_array_equal(got[-1], T1)
        # the same pose again (a wrist slerping on from where it was last sent) gives the same numbers
        np.testing.assert_array_equal(interpolate_poses(T0, T1, s), interpolate_poses(T0, T1, s))


def test_quaternions_are_scipy_as_quat_bit_for_bit(rng):
    for T0, _ in _pairs(rng):
        x, y, z, w = Rotation.from_matrix(T0[:3, :3]).as_quat()
        np.testing.assert_array_equal(quat_wxyz(T0[:3, :3]), [w, x, y, z])


def test_fractions_outside_the_segment_are_refused_as_scipy_refuses_them():
    import pytest

    with pytest.raises(ValueError, match="Interpolation times"):
        interpolate_poses(np.eye(4), np.eye(4), np.array([0.5, 1.5]))


def test_rotvec_matrices_are_scipy_from_rotvec_bit_for_bit(rng):
    from egbench.geometry import rotvec_matrices

    for scale in (0.0, 1e-9, 1e-3, 1.0, 3.0, 20.0):
        X = rng.normal(size=(13, 9)) * scale  # the IK's parameter rows: a rotation vector first (a strided view)
        np.testing.assert_array_equal(rotvec_matrices(X[:, :3]), Rotation.from_rotvec(X[:, :3]).as_matrix())


def test_quaternions_of_a_batch_are_each_rotations_own_bit_for_bit(rng):
    """``quats_wxyz`` converts a wrist path in one call: each row is what ``quat_wxyz`` gives it alone, in batches
    of slerped paths and of the awkward rotations mixed with ordinary ones (an off-orthogonal one among them)."""
    from egbench.geometry import _batched_quats_exact, _rotation_kernels, quats_wxyz

    if _rotation_kernels() is not None:  # the one-call path is the one taken, so that it cannot vanish unnoticed
        assert _batched_quats_exact()
    batches = [interpolate_poses(T0, T1, np.arange(1, 15) / 14)[:, :3, :3] for T0, T1 in _pairs(rng)]
    batches.append(np.stack([T[:3, :3] for pair in _pairs(rng) for T in pair]))
    batches.append(np.eye(3)[None])
    for R in batches:
        got = quats_wxyz(R)
        assert got.shape == (len(R), 4)
        for k in range(len(R)):
            np.testing.assert_array_equal(got[k], quat_wxyz(R[k]))


def test_pose_pairs_are_interpolated_as_each_pair_alone_bit_for_bit(rng):
    """A wrist ramp's paths between ticks are computed in one call: each is what its own ``interpolate_poses`` call
    gives, for random and awkward pairs mixed in one batch (the same rotation, a tiny step, a half turn, one
    off-orthogonal)."""
    from egbench.geometry import _batched_slerp_exact, _rotation_kernels, interpolate_pose_pairs

    if _rotation_kernels() is not None:  # the one-call path is the one taken, so that it cannot vanish unnoticed
        assert _batched_slerp_exact()
    pairs = _pairs(rng)
    T0, T1 = np.array([a for a, _ in pairs]), np.array([b for _, b in pairs])
    for n in (1, 5, 8):
        s = np.arange(1, n + 1) / n
        got = interpolate_pose_pairs(T0, T1, s)
        assert got.shape == (len(pairs), n, 4, 4)
        for k, (a, b) in enumerate(pairs):
            np.testing.assert_array_equal(got[k], interpolate_poses(a, b, s))
