import numpy as np
import trimesh

from egbench.grasp.pointcloud import estimate_normals, farthest_point_sampling, sample_surface


def _sphere(radius=0.04):
    mesh = trimesh.creation.icosphere(subdivisions=4, radius=radius)
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def test_surface_samples_lie_on_the_sphere(rng):
    v, f = _sphere()
    points, normals = sample_surface(v, f, 5000, rng)
    radii = np.linalg.norm(points, axis=1)
    assert np.all(radii <= 0.04 + 1e-9) and np.all(radii > 0.0395)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0)
    assert np.mean(np.sum(normals * points / radii[:, None], axis=1)) > 0.99


def test_fps_covers_the_surface_better_than_random(rng):
    v, f = _sphere()
    points, _ = sample_surface(v, f, 8000, rng)
    fps = points[farthest_point_sampling(points, 256, rng)]
    rand = points[rng.choice(len(points), 256, replace=False)]

    def coverage_radius(subset):  # the largest distance from any point to its nearest chosen point
        d = np.linalg.norm(points[:, None] - subset[None], axis=-1)
        return d.min(axis=1).max()

    assert coverage_radius(fps) < 0.7 * coverage_radius(rand)
    assert len(np.unique(farthest_point_sampling(points, 256, rng))) == 256


def test_fps_pads_small_clouds_to_the_requested_size(rng):
    points = rng.normal(size=(10, 3))
    idx = farthest_point_sampling(points, 32, rng)
    assert len(idx) == 32 and set(range(10)) <= set(idx.tolist())


def test_fps_is_deterministic_for_a_seed():
    points = np.random.default_rng(0).normal(size=(2000, 3))
    a = farthest_point_sampling(points, 64, np.random.default_rng(5))
    b = farthest_point_sampling(points, 64, np.random.default_rng(5))
    np.testing.assert_array_equal(a, b)


def test_fps_chooses_as_the_plain_greedy_loop(rng):
    """Updating only the slice of points along the longest axis that the new centre can reach chooses what a full
    pass over every point chooses: on a mirrored half cloud (the completion's case), with repeated points and on a
    grid (equal distances: the first index is taken), and with a NaN point (every step a full pass)."""

    def plain(points: np.ndarray, m: int, start: int) -> np.ndarray:
        chosen, dist = [start], np.full(len(points), np.inf)
        for _ in range(m - 1):
            squares = (points - points[chosen[-1]]) ** 2
            dist = np.minimum(dist, (squares[:, 0] + squares[:, 1]) + squares[:, 2])
            chosen.append(int(dist.argmax()))
        return np.array(chosen)

    box = trimesh.creation.box(extents=[0.12, 0.06, 0.2])
    half = sample_surface(np.asarray(box.vertices), np.asarray(box.faces), 3000, rng)[0]
    half = half[half[:, 0] > 0]
    clouds = [np.concatenate([half, half * [-1, -1, 1]]), np.tile(rng.normal(size=(400, 3)) * 0.05, (2, 1))]
    clouds += [
        np.round(rng.normal(size=(900, 3)) * 20) / 100,
        np.concatenate([rng.normal(size=(300, 3)), [[np.nan] * 3]]),
    ]
    for points in clouds:
        m = len(points) // 2
        start = int(np.random.default_rng(7).integers(len(points)))
        np.testing.assert_array_equal(
            farthest_point_sampling(points, m, np.random.default_rng(7)), plain(points, m, start)
        )


def test_normals_on_a_known_mesh_point_outward_to_the_viewer(rng):
    v, f = _sphere()
    points, _ = sample_surface(v, f, 6000, rng)
    viewer = np.array([1.0, 0.0, 0.6])
    visible = points[(points @ viewer) > 0.0]  # the half a camera at `viewer` could see
    normals = estimate_normals(visible, k=16, viewpoint=viewer)
    truth = visible / np.linalg.norm(visible, axis=1, keepdims=True)
    angles = np.degrees(np.arccos(np.clip(np.sum(normals * truth, axis=1), -1, 1)))
    assert np.median(angles) < 3.0
    assert np.percentile(angles, 95) < 10.0


def test_the_compiled_sampling_chooses_as_the_numpy_loop(rng):
    """With numba (the ``fast`` extra, which the install includes) farthest point sampling runs compiled and makes
    the numpy loop's choices to the index, in float64 and float32, on surface clouds, repeated points and ties."""
    import pytest

    pytest.importorskip("numba", reason="numba (egbench[fast]) is not installed")
    from egbench.grasp.pointcloud import _compiled_kernel, farthest_points_from, farthest_points_numpy

    assert _compiled_kernel() is not None
    v, f = _sphere()
    surface = sample_surface(v, f, 3000, rng)[0]
    clouds = [surface, np.tile(surface[:700], (2, 1)), np.round(rng.normal(size=(1500, 3)) * 20) / 100]
    clouds += [rng.normal(size=(int(rng.integers(20, 3000)), 3)) * 0.05 for _ in range(20)]
    for points in clouds:
        for dtype in (np.float64, np.float32):
            p = points.astype(dtype)
            m, start = int(rng.integers(1, len(p) + 1)), int(rng.integers(len(p)))
            np.testing.assert_array_equal(farthest_points_from(p, m, start), farthest_points_numpy(p, m, start))
