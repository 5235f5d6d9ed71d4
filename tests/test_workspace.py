"""Fingertip workspaces: kinematic and simulated, deterministic, cached by content hash."""

import shutil

import numpy as np
import pytest
import yaml
from conftest import REPO

from egbench.hands.gripper import Gripper
from egbench.hands.workspace import chamfer, fingertip_workspace


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("EGBENCH_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


def test_workspace_is_deterministic_and_cached(private_cache):
    g = Gripper.load(REPO / "grippers" / "barrett_bh8_280")
    a = fingertip_workspace(g, rows=300, seed=2)
    files = list((private_cache / "workspaces").glob("*.npz"))
    assert len(files) == 1 and g.content_hash in files[0].name
    b = fingertip_workspace(g, rows=300, seed=2)  # from the cache
    c = fingertip_workspace(g, rows=300, seed=2, use_cache=False)
    np.testing.assert_array_equal(a.tips_palm, b.tips_palm)
    np.testing.assert_array_equal(a.tips_palm, c.tips_palm)
    assert a.flat.shape == (300, 9)


def test_editing_the_gripper_folder_invalidates_the_cache(tmp_path, private_cache):
    folder = tmp_path / "jaw"
    shutil.copytree(REPO / "grippers" / "parallel_jaw", folder)
    before = fingertip_workspace(Gripper.load(folder), rows=64)
    spec = yaml.safe_load((folder / "gripper.yaml").read_text())
    spec["actuators"][0]["range"] = [0.0, 0.02]
    (folder / "gripper.yaml").write_text(yaml.safe_dump(spec))
    after = fingertip_workspace(Gripper.load(folder), rows=64)
    assert len(list((private_cache / "workspaces").glob("*.npz"))) == 2
    assert np.abs(after.tips_palm[..., 1]).min() > np.abs(before.tips_palm[..., 1]).min()


@pytest.mark.mujoco
@pytest.mark.parametrize("name", ["barrett_bh8_280", "ruth"])
def test_simulated_workspace_matches_the_kinematic_one(name):
    g = Gripper.load(REPO / "grippers" / name)
    kinematic = fingertip_workspace(g, rows=128, use_cache=False)
    simulated = fingertip_workspace(g, rows=128, backend="mujoco", use_cache=False)
    per_row = np.linalg.norm(kinematic.tips_palm - simulated.tips_palm, axis=2).max(axis=1)
    assert np.median(per_row) < 1e-3  # the drives come to rest on their targets, loops closed by the solver
    assert chamfer(kinematic.tips_palm.reshape(-1, 3), simulated.tips_palm.reshape(-1, 3)) < 2e-3


def test_chamfer_of_known_sets():
    a = np.zeros((1, 3))
    b = np.array([[0.0, 0.0, 0.01]])
    assert chamfer(a, b) == pytest.approx(0.01)
    assert chamfer(a, a) == 0.0


@pytest.mark.parametrize("name", ["barrett_bh8_280", "parallel_jaw"])
def test_signature_within_decides_as_signature_distance(name, rng):
    """The sorted-signature pre-test and the early stop per finger order keep exactly the sets that
    ``signature_distance`` puts within the tolerance, near its boundary too."""
    from egbench.hands.workspace import workspace_index

    gripper = Gripper.load(REPO / "grippers" / name)
    index = workspace_index(gripper)
    tips = index.tips_palm[rng.integers(len(index.tips_palm), size=3000)]
    # sets of workspace rows moved by up to a few tolerances, in a random finger order, and plain random sets
    moved = tips + rng.normal(size=tips.shape) * rng.choice([0.0, 0.002, 0.005, 0.02], size=(len(tips), 1, 1))
    moved = np.take_along_axis(
        moved, rng.permuted(np.tile(np.arange(tips.shape[1]), (len(tips), 1)), axis=1)[..., None], 1
    )
    sets = np.concatenate([moved, rng.normal(size=(500, tips.shape[1], 3)) * 0.05])
    for tolerance in (0.002, 0.01):
        want = index.signature_distance(sets, within=tolerance) <= tolerance
        got = index.signature_within(sets, tolerance)
        np.testing.assert_array_equal(got, want)
        assert 0 < want.sum() < len(sets)  # both decisions occur


@pytest.mark.parametrize("name", ["barrett_bh8_280", "four_finger", "parallel_jaw"])
def test_spannable_keeps_what_the_full_distance_matrix_and_signature_distance_keep(name, rng):
    """Each pair's distance computed once (and reused as the signature) keeps exactly the tuples that the full N × N
    distance matrix's separation and span rules and ``signature_distance`` keep."""
    from egbench.grasp.candidates import gripper_span, spannable
    from egbench.hands.workspace import workspace_index

    gripper = Gripper.load(REPO / "grippers" / name)
    n = gripper.n_fingers
    normals = rng.normal(size=(1500, 3))
    points = normals / np.linalg.norm(normals, axis=1, keepdims=True) * [0.25, 0.03, 0.08] + [0.5, 0.0, 0.08]
    idx = rng.integers(len(points), size=(20000, n))
    p = points[idx]
    distances = np.linalg.norm(p[:, :, None] - p[:, None, :], axis=-1)
    apart = (distances[:, ~np.eye(n, dtype=bool)] >= 0.01).all(axis=1)
    spanned = apart & (distances.max(axis=(1, 2)) <= gripper_span(gripper))
    assert 0 < spanned.sum() < apart.sum() < len(idx)  # both rules decide both ways
    np.testing.assert_array_equal(spannable(points, idx, gripper, 0.01, False, None), idx[apart])
    np.testing.assert_array_equal(spannable(points, idx, gripper, 0.01, True, None), idx[spanned])
    for tolerance in (0.002, 0.01):
        within = workspace_index(gripper).signature_distance(p[spanned], within=tolerance) <= tolerance
        want = idx[spanned][within]
        np.testing.assert_array_equal(spannable(points, idx, gripper, 0.01, True, tolerance), want)


@pytest.mark.parametrize("name", ["barrett_bh8_280", "robotiq_3f"])
def test_the_random_generator_proposes_what_filtering_every_candidate_by_signature_first_proposes(name, rng):
    """The random generator checks the workspace signature only of the sets that can reach its top by GQS
    (``signature_accept``): the same sets, in the same order, with the same scores to the bit as filtering every
    candidate first and ranking the rest (the earlier code), and the signature does refuse some of the top."""
    from egbench.grasp.candidates import candidate_tuples
    from egbench.grasp.metrics import cloud_frame, gqs
    from egbench.interfaces import ObjectCloud
    from egbench_random.generator import RandomConfig, RandomContactGenerator

    gripper = Gripper.load(REPO / "grippers" / name)
    normals = rng.normal(size=(1500, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    cloud = ObjectCloud(normals * [0.2, 0.05, 0.05] + [0.5, 0.0, 0.08], normals)  # long: some sets span no row
    config = RandomConfig(candidates=8192)
    got = RandomContactGenerator(config).propose(cloud, gripper, np.random.default_rng(5))

    def ranked(tolerance):
        idx = candidate_tuples(cloud.points, gripper, np.random.default_rng(5), 8192, 0.01, True, tolerance)
        scores = gqs(cloud.points[idx], cloud.normals[idx], *cloud_frame(cloud.points))
        order = np.argsort(-scores, kind="stable")[: config.top_k]
        return idx[order], scores[order]

    want, want_scores = ranked(config.signature_tolerance)
    assert len(got) == len(want) == config.top_k
    for proposed, members, score in zip(got, want, want_scores, strict=True):
        assert np.array_equal(proposed.points, cloud.points[members]) and proposed.score == score
    unfiltered, _ = ranked(None)
    assert not np.array_equal(unfiltered, want)  # the signature refused some of the unfiltered top
