import numpy as np
import pytest

from egbench.errors import ConfigError
from egbench.objects.selection import open_object_set


def test_primitives_are_sized_from_the_seed(registry):
    a = open_object_set(registry, "primitives", {"count": 5}, seed=1)
    b = open_object_set(registry, "primitives", {"count": 5}, seed=1)
    c = open_object_set(registry, "primitives", {"count": 5}, seed=2)
    assert a.list_objects() == ["box_000", "cylinder_001", "sphere_002", "capsule_003", "ellipsoid_004"]
    for name in a.list_objects():
        np.testing.assert_array_equal(a.load(name).vertices, b.load(name).vertices)
        assert not np.allclose(a.load(name).extents, c.load(name).extents)
        assert 0.03 <= a.load(name).extents.max() <= 0.08
        assert 0 < a.load(name).mass < 1


def test_pybullet_data_ships_named_and_random_objects(registry):
    objects = open_object_set(registry, "pybullet_data", {}, seed=0)
    names = objects.list_objects()
    assert {"duck", "mug", "teddy"} <= set(names) and "random_urdfs/999" in names
    duck = objects.load("duck")
    assert len(duck.faces) > 1000 and duck.extents.max() <= 0.09 + 1e-9
    import trimesh

    # The object frame is the centre of mass (the hull's, at uniform density), where every backend puts it.
    np.testing.assert_allclose(trimesh.convex.convex_hull(duck.hull_vertices).center_mass, 0, atol=1e-9)


def test_unknown_object_is_named(registry):
    with pytest.raises(ConfigError, match="no object 'ducky'"):
        open_object_set(registry, "pybullet_data", {}, seed=0).load("ducky")


def test_ycb_needs_a_directory(registry, monkeypatch):
    monkeypatch.delenv("EGBENCH_YCB_ROOT", raising=False)
    with pytest.raises(ConfigError, match="EGBENCH_YCB_ROOT"):
        open_object_set(registry, "ycb", {}, seed=0)


@pytest.mark.shared
def test_ycb_loads_from_the_shared_assets(registry, shared_assets):
    objects = open_object_set(registry, "ycb", {"root": str(shared_assets / "ycb")}, seed=0)
    names = objects.list_objects()
    assert len(names) == 20 and "025_mug" in names
    mug = objects.load("025_mug")
    np.testing.assert_allclose(mug.extents, [0.117, 0.093, 0.081], atol=0.002)


def test_rest_poses_come_back_from_the_disk_cache_exactly_as_computed(registry, tmp_path, monkeypatch):
    import dataclasses

    monkeypatch.setenv("EGBENCH_CACHE", str(tmp_path / "cache"))
    objects = open_object_set(registry, "primitives", {"count": 2}, 0)
    asset = objects.load(objects.list_objects()[0])
    computed = asset._compute_rest_poses()
    first = asset.stable_rest_poses  # computed and stored
    assert list((tmp_path / "cache" / "rest_poses").glob("*.npz"))
    again = dataclasses.replace(asset).stable_rest_poses  # a new asset of the same hull: read back
    for got in (first, again):
        np.testing.assert_array_equal(got[0], computed[0])
        np.testing.assert_array_equal(got[1], computed[1])
        assert got[0].flags.c_contiguous == computed[0].flags.c_contiguous
    other = objects.load(objects.list_objects()[1]).stable_rest_poses  # another hull: its own file
    assert len(list((tmp_path / "cache" / "rest_poses").glob("*.npz"))) == 2 and other[0].shape[1:] == (3, 3)
