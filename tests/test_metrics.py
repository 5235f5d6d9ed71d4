import numpy as np
import pytest

from egbench.grasp.metrics import FORCE_CLOSURE_GQS, cloud_frame, force_closure_error, gqs, top_gqs


def test_antipodal_pair_on_sphere_is_force_closure():
    r = 0.03
    points = np.array([[[r, 0, 0], [-r, 0, 0]]])
    score = gqs(points, points / r, np.zeros(3), r)
    assert score[0] > 0.99


def test_well_spread_tripod_on_cylinder_is_force_closure():
    r, angles = 0.035, np.deg2rad([0, 120, 240])
    points = np.stack([r * np.cos(angles), r * np.sin(angles), np.full(3, 0.005)], axis=1)[None]
    normals = np.concatenate([points[..., :2] / r, np.zeros((1, 3, 1))], axis=-1)
    assert gqs(points, normals, np.zeros(3), 0.05)[0] > 0.95


def test_three_contacts_on_one_box_face_are_not():
    points = np.array([[[0.01, 0.0, 0.03], [-0.01, 0.01, 0.03], [0.0, -0.01, 0.03]]])
    normals = np.tile([0.0, 0.0, 1.0], (1, 3, 1))
    assert gqs(points, normals, np.zeros(3), 0.05)[0] < 0.01


def test_gqs_range_and_monotone_in_error(rng):
    points = rng.normal(size=(256, 3, 3)) * 0.03
    normals = rng.normal(size=(256, 3, 3))
    centre, scale = np.zeros(3), 0.05
    E = force_closure_error(points, normals, centre, scale)
    scores = gqs(points, normals, centre, scale)
    assert np.all((scores > 0) & (scores <= 1))
    order = np.argsort(E)
    assert np.all(np.diff(scores[order]) <= 1e-12)
    # Random triples rarely close: most fall below the paper's threshold.
    assert np.mean(scores > FORCE_CLOSURE_GQS) < 0.5


def test_vectorised_equals_one_at_a_time(rng):
    points = rng.normal(size=(16, 4, 3))
    normals = rng.normal(size=(16, 4, 3))
    batch = gqs(points, normals, np.zeros(3), 1.0)
    single = [gqs(points[i : i + 1], normals[i : i + 1], np.zeros(3), 1.0)[0] for i in range(16)]
    np.testing.assert_allclose(batch, single)


def test_cloud_frame():
    pts = np.array([[1.0, 0, 0], [-1.0, 0, 0], [0, 2.0, 0], [0, -2.0, 0]])
    centre, scale = cloud_frame(pts)
    np.testing.assert_allclose(centre, 0)
    assert scale == pytest.approx(2.0)


def _ranked_by_scoring_all(points, normals, centre, scale, k):
    scores = gqs(points, normals, centre, scale)
    best = np.argsort(-scores, kind="stable")[:k]
    return best, scores[best]


def _random_sets(rng, count: int, n_fingers: int, duplicated: bool) -> tuple[np.ndarray, np.ndarray]:
    """Random contact sets (points, normals), each (count, n_fingers, 3); ``duplicated``: the second half repeats the
    first (ties in score)."""
    points = rng.normal(size=(count, n_fingers, 3)) * 0.04
    normals = rng.normal(size=(count, n_fingers, 3))
    if duplicated:
        points[count // 2 :] = points[: count - count // 2]
        normals[count // 2 :] = normals[: count - count // 2]
    return points, normals


@pytest.mark.parametrize("n_fingers", [2, 3, 4])
def test_top_gqs_ranks_as_scoring_every_set_bit_for_bit(rng, n_fingers):
    """The early rejection by the net-wrench bound changes neither the chosen sets, nor their order, nor a bit of
    their scores: on random sets, with duplicated sets (ties in score, broken by index), with near-force-closure
    antipodal sets, with a degenerate normal (NaN scores), and for k past the number of sets."""
    centre, scale = np.array([0.0, 0.01, 0.0]), 0.06
    for case in range(12):
        count = int(rng.integers(300, 6000))
        points, normals = _random_sets(rng, count, n_fingers, duplicated=case % 3 == 0)
        if case % 4 == 1:
            points[: count // 3, 1], normals[: count // 3, 1] = -points[: count // 3, 0], -normals[: count // 3, 0]
        if case == 5:
            normals[7] = 0.0
        for k in (1, 20, count + 5):
            with np.errstate(invalid="ignore"):
                want_index, want_score = _ranked_by_scoring_all(points, normals, centre, scale, k)
                got_index, got_score = top_gqs(points, normals, centre, scale, k)
            np.testing.assert_array_equal(got_index, want_index)
            assert got_score.tobytes() == want_score.tobytes()


@pytest.mark.parametrize("n_fingers", [2, 3])
def test_top_gqs_with_accept_ranks_as_filtering_first_and_asks_only_about_scored_sets(rng, n_fingers):
    """``accept`` gives what dropping the refused sets first gives (indices back into all sets, the same scores to
    the bit, ties in index order) and asks about each set at most once; a filter that refuses everything gives
    nothing."""
    centre, scale = np.array([0.0, 0.01, 0.0]), 0.06
    for case in range(6):
        count = int(rng.integers(2000, 9000))
        points, normals = _random_sets(rng, count, n_fingers, duplicated=case % 2 == 0)
        refused = rng.random(count) < (0.3, 0.9, 0.99)[case % 3]
        asked: list[np.ndarray] = []

        def accept(chosen, asked=asked, refused=refused):
            asked.append(chosen.copy())
            return ~refused[chosen]

        for k in (1, 20):
            asked.clear()
            keep = np.flatnonzero(~refused)
            want_index, want_score = _ranked_by_scoring_all(points[keep], normals[keep], centre, scale, k)
            got_index, got_score = top_gqs(points, normals, centre, scale, k, accept)
            np.testing.assert_array_equal(got_index, keep[want_index])
            assert got_score.tobytes() == want_score.tobytes()
            every = np.concatenate(asked)
            assert len(every) == len(np.unique(every))
    nothing, scores = top_gqs(points, normals, centre, scale, 20, lambda chosen: np.zeros(len(chosen), bool))
    assert len(nothing) == len(scores) == 0
