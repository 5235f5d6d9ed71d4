"""UniGrasp (the baseline): operation modes, the 768-d link-cloud feature, closed-loop grippers refused as
``unsupported_gripper`` in a real trial, training through the shared PSSN code, checkpoints, the shipped model."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from egbench.hands.folders import gripper_by_name_or_folder  # noqa: E402
from egbench_efficientgrasp.networks import PSSN, NetConfig  # noqa: E402
from egbench_unigrasp.feature import chamfer, gripper_clouds, link_surface_points, operation_modes  # noqa: E402

pytestmark = pytest.mark.usefixtures("one_torch_thread")

OPEN_CHAIN = ["barrett_bh8_280", "four_finger", "kinova_kg3", "parallel_jaw", "robotiq_3f"]


@pytest.mark.parametrize(
    "name, modes",
    [("barrett_bh8_280", 17), ("four_finger", 65), ("kinova_kg3", 9), ("parallel_jaw", 3), ("robotiq_3f", 17)],
)
def test_operation_modes_are_the_2_to_the_d_corners_and_the_centre(name, modes):
    gripper = gripper_by_name_or_folder(name)
    D = gripper.n_actuators
    all_modes = operation_modes(gripper)
    assert len(all_modes) == 2**D + 1 == modes
    lo, hi = gripper.actuator_ranges.T
    corners = all_modes[:-1]
    assert np.all((corners == lo) | (corners == hi))
    assert len({tuple(c) for c in corners}) == 2**D  # every corner once
    assert np.allclose(all_modes[-1], (lo + hi) / 2)
    insufficient = operation_modes(gripper, "insufficient")
    assert np.allclose(insufficient, [lo, hi, (lo + hi) / 2])


def test_link_clouds_lie_on_the_boxes_and_move_with_the_fingers():
    gripper = gripper_by_name_or_folder("parallel_jaw")
    links, points = link_surface_points(gripper)
    assert points.shape == (2048, 3)
    # every point on the surface of one of its link's boxes
    on_surface = np.zeros(len(points), bool)
    for link, kind, size, T, _ in gripper.collision_shapes:
        assert kind == "box"
        rows = links == link
        local = (points[rows] - T[:3, 3]) @ T[:3, :3]
        half = np.array(size) / 2
        inside = np.all(np.abs(local) <= half + 1e-9, axis=1)
        face = np.any(np.isclose(np.abs(local), half, atol=1e-9), axis=1)
        on_surface[np.flatnonzero(rows)[inside & face]] = True
    assert on_surface.all()
    clouds = gripper_clouds(gripper)
    assert clouds.shape == (3, 2048, 3) and clouds.dtype == np.float32
    moved = np.linalg.norm(clouds[0] - clouds[1], axis=1) > 1e-6
    fingers = {link for chain in gripper.finger_links() for link in chain}
    assert np.array_equal(moved, np.isin(links, sorted(fingers)))  # the palm stays, the fingers move
    assert np.array_equal(gripper_clouds(gripper), clouds)  # deterministic


def test_the_feature_is_768_d_deterministic_and_pools_mean_max_min():
    config = dataclasses.replace(NetConfig.named("tiny"), feature="unigrasp")
    torch.manual_seed(0)
    model = PSSN(config).eval()
    torch.manual_seed(0)
    twin = PSSN(config).eval()
    gripper = gripper_by_name_or_folder("kinova_kg3")
    with torch.no_grad():
        g = model.feature_of(gripper)
        assert g.shape == (768,)
        assert torch.equal(g, model.feature_of(gripper)) and torch.equal(g, twin.feature_of(gripper))
        codes = model.autoencoder.encode(torch.as_tensor(gripper_clouds(gripper, n=config.cloud_points)))
        assert codes.shape == (9, 256)
        expected = torch.cat([codes.mean(0), codes.max(0).values, codes.min(0).values])
        assert torch.allclose(g, expected, atol=1e-6)
        other = model.feature_of(gripper_by_name_or_folder("barrett_bh8_280"))
        assert not torch.allclose(g, other)
        insufficient = PSSN(dataclasses.replace(config, feature="unigrasp-insufficient")).eval()
        assert insufficient.feature_of(gripper).shape == (768,)
        assert insufficient.autoencoder.gripper_input(gripper)[0].shape == (3, config.cloud_points, 3)
        xyz = torch.rand(1, 150, 3) * 0.1
        normals = torch.nn.functional.normalize(torch.randn(1, 150, 3), dim=-1)
        proposal = model.propose(xyz, normals, g[None], 3)
    assert proposal.sets[-1].shape == (1, config.k3, 3)


def test_chamfer_is_zero_on_itself_and_symmetric():
    a = torch.tensor([[[0.0, 0, 0], [1, 0, 0]]])
    b = torch.tensor([[[0.0, 0, 0], [1, 0, 0], [3, 0, 0]]])
    assert float(chamfer(a, a)[0]) == 0.0
    assert float(chamfer(a, b)[0]) == pytest.approx(float(chamfer(b, a)[0])) == pytest.approx(4 / 3)


def test_closed_loop_grippers_are_unsupported():
    from egbench.errors import UnsupportedGripperError

    ruth = gripper_by_name_or_folder("ruth")
    assert ruth.spec.closed_loops
    with pytest.raises(UnsupportedGripperError, match="closed kinematic loops"):
        gripper_clouds(ruth)
    model = PSSN(dataclasses.replace(NetConfig.named("tiny"), feature="unigrasp"))
    with pytest.raises(UnsupportedGripperError):
        model.feature_of(ruth)


@pytest.fixture(scope="module")
def tiny_unigrasp(tmp_path_factory):
    from test_efficientgrasp import make_dataset

    from egbench_efficientgrasp.training import TrainConfig, train

    root = make_dataset(tmp_path_factory.mktemp("spheres"), ("parallel_jaw", "barrett_bh8_280", "ruth"), (4, 2))
    out = tmp_path_factory.mktemp("run")
    config = TrainConfig(
        config="tiny", feature="unigrasp", ae_epochs=2, ae_steps_per_epoch=3, ae_rows=64, stage_epochs=(3, 1, 1)
    )
    return root, out, train(root, out, config)


def test_training_shares_the_pssn_code_and_leaves_closed_loop_grippers_out(tiny_unigrasp):
    import csv

    from egbench_efficientgrasp.evaluate import evaluate, to_markdown

    root, out, model_path = tiny_unigrasp
    rows = list(csv.DictReader((out / "progress.csv").read_text().splitlines()))
    assert [r["phase"] for r in rows] == ["ae"] * 2 + ["stage1"] * 3 + ["stage2", "stage3"]
    payload = torch.load(model_path, weights_only=True)
    assert payload["net_config"]["feature"] == "unigrasp"
    assert sorted(payload["metadata"]["grippers"]) == ["barrett_bh8_280", "parallel_jaw"]
    assert "closed kinematic loops" in payload["metadata"]["unsupported"]["ruth"]
    table = {r.gripper: r for r in evaluate(model_path, root)}
    assert table["ruth"].unsupported and not table["ruth"].top1
    assert set(table["barrett_bh8_280"].top1) == {1, 2, 3}
    assert "| ruth | –/–/– | failed (0) | failed (0) |" in to_markdown(list(table.values()))
    # the I row without a model of its own: the same network given the feature of 3 operation modes
    insufficient = {r.gripper: r for r in evaluate(model_path, root, modes="insufficient")}
    assert set(insufficient["barrett_bh8_280"].top1) == {1, 2, 3} and insufficient["ruth"].unsupported


def test_checkpoint_round_trip_with_weights_only(tiny_unigrasp):
    from egbench_efficientgrasp.training import load_model

    _, out, model_path = tiny_unigrasp
    payload = torch.load(model_path, weights_only=True)
    assert not any(k.startswith("autoencoder.decoder") for k in payload["state"])
    model, _ = load_model(model_path)
    again, _ = load_model(out / "checkpoint.pt")
    gripper = gripper_by_name_or_folder("barrett_bh8_280")
    xyz = torch.rand(1, 120, 3, generator=torch.Generator().manual_seed(1)) * 0.08
    normals = torch.nn.functional.normalize(torch.randn(1, 120, 3, generator=torch.Generator().manual_seed(2)), dim=-1)
    with torch.no_grad():
        g, g2 = model.feature_of(gripper), again.feature_of(gripper)
        assert torch.allclose(g, g2)
        a, b = model.propose(xyz, normals, g[None], 3), again.propose(xyz, normals, g2[None], 3)
    assert torch.equal(a.sets[-1], b.sets[-1])


def test_the_shipped_unigrasp_model_loads_and_proposes():
    from egbench.errors import UnsupportedGripperError
    from egbench.interfaces import ObjectCloud
    from egbench_unigrasp.generator import UniGraspContactGenerator, shipped_model_path

    assert shipped_model_path().stat().st_size < 20e6
    payload = torch.load(shipped_model_path(), weights_only=True)
    assert payload["net_config"]["feature"] == "unigrasp"
    generator = UniGraspContactGenerator()
    rng = np.random.default_rng(0)
    v = rng.normal(size=(1024, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    cloud = ObjectCloud(v * 0.04 + np.array([0.5, 0.0, 0.04]), v)
    for name in ("robotiq_3f", "kinova_kg3", "parallel_jaw"):
        gripper = gripper_by_name_or_folder(name)
        sets = generator.propose(cloud, gripper, rng)
        assert len(sets) == 20 and all(s.points.shape == (gripper.n_fingers, 3) for s in sets)
    with pytest.raises(UnsupportedGripperError):
        generator.propose(cloud, gripper_by_name_or_folder("ruth"), rng)


@pytest.mark.mujoco
def test_ruth_ends_a_real_trial_as_unsupported_gripper(tmp_path, registry):
    from conftest import write_suite

    from egbench.config.suite import expand, load_suite
    from egbench.results.report import success_cell, summarise
    from egbench.results.store import ResultStore
    from egbench.results.workers import WorkerContext

    suite = write_suite(
        tmp_path / "s.yaml",
        grippers=["ruth"],
        generators=["unigrasp"],
        object_sets=[{"name": "primitives", "count": 1}],
        trials_per_object=1,
    )
    spec = expand(load_suite(suite), registry)[0]
    result = WorkerContext(registry).run(spec, tmp_path, record=False)
    assert not result.success and result.failure == "unsupported_gripper"
    assert "closed kinematic loops" in result.details["detail"]
    store = ResultStore(tmp_path / "store")
    store.add(result)
    (summary,) = summarise(store.rows())
    assert success_cell(summary) == "failed (0)"
