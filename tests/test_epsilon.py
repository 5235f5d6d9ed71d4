"""ε-quality (Ferrari–Canny Q1) and the friction sweep on grasps whose answer is known."""

import itertools

import numpy as np
import pytest

from egbench.grasp.metrics import epsilon_quality, force_closure_share, friction_cone_wrenches

R = 0.03


def _ring(n, z=0.0, phase=0.0):
    a = phase + 2 * np.pi * np.arange(n) / n
    points = np.stack([R * np.cos(a), R * np.sin(a), np.full(n, z)], axis=1)
    return points[None], (points / np.linalg.norm(points, axis=1, keepdims=True))[None]


def test_friction_cone_edges_lie_on_the_cone():
    points, normals = _ring(3)
    w = friction_cone_wrenches(points, normals, np.zeros(3), R, mu=0.5, edges=8)
    assert w.shape == (1, 24, 6)
    forces = w[0, :, :3].reshape(3, 8, 3)
    inward = -normals[0][:, None, :]
    cos = np.sum(forces * inward, axis=-1)
    np.testing.assert_allclose(cos, np.cos(np.arctan(0.5)), atol=1e-9)


def test_tripod_on_a_sphere_is_in_force_closure_and_improves_with_friction():
    points, normals = _ring(3)
    q = [epsilon_quality(points, normals, np.zeros(3), R, mu)[0] for mu in (0.3, 0.5, 1.0)]
    assert q[0] > 0 and q[0] < q[1] < q[2]


def test_antipodal_point_contacts_never_close():
    points, normals = _ring(2)
    assert epsilon_quality(points, normals, np.zeros(3), R, mu=1.0)[0] == 0.0  # nothing resists twist about the axis


def test_degenerate_sets_are_zero():
    # Collinear contacts along a cylinder's side, all pushing the same way, and three contacts on one box face.
    line = np.array([[[R, 0, -0.01], [R, 0, 0.0], [R, 0, 0.01]]])
    line_normals = np.tile([1.0, 0, 0], (1, 3, 1))
    face = np.array([[[0.01, 0, 0.03], [-0.01, 0.01, 0.03], [0, -0.01, 0.03]]])
    face_normals = np.tile([0, 0, 1.0], (1, 3, 1))
    assert epsilon_quality(line, line_normals, np.zeros(3), R, mu=0.8)[0] == 0.0
    assert epsilon_quality(face, face_normals, np.zeros(3), R, mu=0.8)[0] == 0.0


def test_sweep_over_friction_is_monotone_on_random_sets():
    rng = np.random.default_rng(0)
    directions = rng.normal(size=(200, 3, 3))
    normals = directions / np.linalg.norm(directions, axis=-1, keepdims=True)
    points = R * normals
    share = force_closure_share(points, normals, np.zeros(3), R)
    values = list(share.values())
    assert list(share) == pytest.approx([0.2, 0.4, 0.6, 0.8, 1.0, 1.2])
    assert all(b >= a for a, b in itertools.pairwise(values)) and values[-1] > values[0]


def test_soft_finger_torsion_closes_an_antipodal_pinch():
    points, normals = _ring(2)
    soft = epsilon_quality(points, normals, np.zeros(3), R, mu=0.5, torsion=0.005)[0]
    assert soft > 0  # torsional friction resists the twist that point contacts cannot
    sliding = _ring(2, phase=0.0)[0].copy(), np.tile([1.0, 0, 0], (1, 2, 1))  # both pushing the same way
    assert epsilon_quality(*sliding, np.zeros(3), R, mu=0.5, torsion=0.005)[0] == 0.0
    tripod = _ring(3)
    assert (
        epsilon_quality(*tripod, np.zeros(3), R, mu=0.5, torsion=0.005)[0]
        >= epsilon_quality(*tripod, np.zeros(3), R, mu=0.5)[0]
    )


def test_a_qhull_failure_is_nan_and_a_warning_not_a_silent_zero():
    """A set whose wrenches span 6-D but which qhull cannot hull (here: torques of 1e300, from a tiny scale) has an
    unknown quality: NaN and a warning naming the set, never 0 (which would read as "not force closure")."""
    from egbench.grasp.metrics import EpsilonQhullWarning

    points, normals = _ring(3)
    good = epsilon_quality(points, normals, np.zeros(3), R, 0.5)
    both = (np.concatenate([points, points]), np.concatenate([normals, normals]))
    with pytest.warns(EpsilonQhullWarning, match=r"contact set \d: qhull failed \(QH\d+"):
        q = epsilon_quality(*both, centre=np.zeros(3), scale=1e-300, mu=0.5)
    assert np.all(np.isnan(q))
    assert force_closure_share(points, normals, np.zeros(3), R, mus=(0.5,)) == {0.5: 1.0}
    assert epsilon_quality(points, normals, np.zeros(3), R, 0.5)[0] == good[0] > 0  # ordinary sets unchanged
