"""EfficientGrasp: coupled Chamfer, the PSSN's shapes for 2-4 fingers, a tiny training run, checkpoints, the
contact generator."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import require_learning

require_learning("torch")

import torch  # noqa: E402

from egbench_efficientgrasp import ops  # noqa: E402
from egbench_efficientgrasp.networks import (  # noqa: E402
    PSSN,
    NetConfig,
    coupled_chamfer,
    extend,
    first_occurrence,
    listnet_loss,
    match_sets,
    pad_workspace,
)

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def test_coupled_chamfer_matches_rows_as_wholes():
    # Two rows of two fingers. Swapping finger 2's points between the rows leaves each finger's point set the same
    # (per-point Chamfer 0) but pairs them up wrongly: the coupled distance sees it.
    p = torch.tensor([[[0.0, 0, 0], [1, 0, 0]], [[0, 1, 0], [1, 1, 0]]])
    q = torch.tensor([[[0.0, 0, 0], [1, 1, 0]], [[0, 1, 0], [1, 0, 0]]])
    assert float(coupled_chamfer(p[None], q[None], per_point=True)[0]) == 0.0
    # each row's best match is off by one unit in one finger: 1 per row, mean over rows, both directions → 2
    assert float(coupled_chamfer(p[None], q[None])[0]) == pytest.approx(2.0)
    assert float(coupled_chamfer(p[None], p[None])[0]) == 0.0
    # row order does not matter, and a masked (padded) finger does not count
    assert float(coupled_chamfer(p[None], p.flip(0)[None])[0]) == 0.0
    mask = torch.tensor([[True, False]])
    assert float(coupled_chamfer(p[None], q[None], mask)[0]) == 0.0
    # different row counts: a third row far away costs only in one direction
    r = torch.cat([p, torch.tensor([[[0.0, 0, 3], [1, 0, 3]]])])
    assert float(coupled_chamfer(r[None], p[None])[0]) == pytest.approx(2 * 9 / 3)


def test_farthest_point_sampling_on_cpu_picks_as_the_batched_torch_loop():
    """The CPU path (numpy, one cloud at a time) and the batched torch loop a GPU runs choose the same indices, on
    clouds with repeated points (equal distances: the first is taken) and in both precisions."""
    gen = torch.Generator().manual_seed(1)
    xyz = torch.rand(3, 500, 3, generator=gen) * 0.1
    xyz[:, 250:] = xyz[:, :250]  # every point twice
    for cloud in (xyz, xyz.double(), torch.round(xyz * 50) / 50):  # the last: a grid, many equal distances
        start = ((cloud - cloud.mean(dim=1, keepdim=True)) ** 2).sum(-1).argmax(dim=1)
        want = ops.farthest_point_sampling_batched(cloud, 200, start)
        assert torch.equal(ops.farthest_point_sampling(cloud, 200), want)


def test_ops_are_deterministic_and_rigid_invariant():
    gen = torch.Generator().manual_seed(0)
    xyz = torch.rand(2, 300, 3, generator=gen) * 0.1
    index = ops.farthest_point_sampling(xyz, 32)
    assert index.shape == (2, 32) and all(len(set(row.tolist())) == 32 for row in index)
    c, s = np.cos(0.7), np.sin(0.7)
    R = torch.tensor([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=torch.float32)
    moved = xyz @ R.T + torch.tensor([0.3, -0.2, 0.0])
    assert torch.equal(ops.farthest_point_sampling(moved, 32), index)
    ball = ops.ball_query(xyz, ops.gather(xyz, index), 0.03, 8)
    assert ball.shape == (2, 32, 8)
    d = (ops.gather(xyz, ball) - ops.gather(xyz, index).unsqueeze(2)).norm(dim=-1)
    assert float(d.max()) <= 0.03 + 1e-6
    i, w = ops.three_nn(xyz, ops.gather(xyz, index))
    assert i.shape == (2, 300, 3) and torch.allclose(w.sum(-1), torch.ones(2, 300))


@pytest.mark.parametrize("n", [2, 3, 4])
def test_pssn_shapes_through_every_stage(n):
    config = NetConfig.named("tiny")
    model = PSSN(config).eval()
    gen = torch.Generator().manual_seed(n)
    xyz = torch.rand(2, 200, 3, generator=gen) * 0.1
    normals = torch.nn.functional.normalize(torch.randn(2, 200, 3, generator=gen), dim=-1)
    tips = torch.rand(100, n, 3, generator=gen) * 0.1
    g = model.gripper_feature(tips)
    assert g.shape == (256,)
    with torch.no_grad():
        proposal = model.propose(xyz, normals, g.expand(2, -1), n)
    assert proposal.point_logits.shape == (2, 200)
    assert len(proposal.sets) == n
    sizes = [config.k1, config.k2] + [config.k3] * (n - 2)
    for stage, (sets, scores) in enumerate(zip(proposal.sets, proposal.scores, strict=True), start=1):
        assert sets.shape == (2, sizes[stage - 1], stage)
        assert scores.shape == (2, sizes[stage - 1])
        assert bool((scores[:, :-1] >= scores[:, 1:]).all())  # best first
        for row in sets.reshape(-1, stage).tolist():
            assert len(set(row)) == stage  # no repeated member
        assert bool(first_occurrence(sets, 200).all())  # no set twice


def test_extend_drops_repeats_and_duplicates():
    sets = torch.tensor([[[0, 1], [0, 2]]])
    pool = torch.tensor([[0, 1, 2]])
    grown, valid = extend(sets, pool, 10)
    kept = {tuple(sorted(s)) for s, v in zip(grown[0].tolist(), valid[0].tolist(), strict=True) if v}
    assert kept == {(0, 1, 2)} and int(valid.sum()) == 1


def test_match_sets_within_5_mm_under_any_assignment():
    xyz = torch.tensor([[[0.0, 0, 0], [0.004, 0, 0], [0.1, 0, 0], [0.2, 0, 0]]])
    truth = torch.tensor([[[0, 2]]])
    mask = torch.tensor([[True]])
    sets = torch.tensor([[[2, 1], [1, 3], [0, 2]]])
    assert match_sets(xyz, sets, truth, mask).tolist() == [[True, False, True]]


def test_listnet_loss_is_on_logits_and_skips_rows_without_positives():
    logits = torch.tensor([[2.0, 0.0, 0.0], [0.0, 0.0, 0.0]], requires_grad=True)
    target = torch.tensor([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    loss = listnet_loss(logits, target)
    assert loss.item() == pytest.approx(-torch.log_softmax(logits[0].detach(), 0)[0].item())
    loss.backward()
    assert torch.equal(logits.grad[1], torch.zeros(3))


def test_pad_workspace_masks_missing_fingers():
    padded, mask = pad_workspace(torch.ones(4, 3, 3), 5)
    assert padded.shape == (4, 5, 3) and mask.tolist() == [True, True, True, False, False]
    assert float(padded[:, 3:].abs().sum()) == 0.0


# --- a tiny dataset, training, checkpoints and the generator -------------------------------------------------------


def _sphere_view(rng, n_fingers: int, m: int = 160):
    """A sphere (r 4 cm on the table) whose positives lie on its equator: antipodal pairs, 120° triples."""
    from egbench.dataset.labels import stage_labels

    v = rng.normal(size=(m, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    points = v * 0.04 + np.array([0.5, 0.0, 0.04])
    equator = np.flatnonzero(np.abs(v[:, 2]) < 0.3)
    sets = []
    for start in equator[:6]:
        angles = np.arctan2(v[equator, 1], v[equator, 0])
        a0 = np.arctan2(v[start, 1], v[start, 0])
        members = [start]
        for step in range(1, n_fingers):
            target = a0 + 2 * np.pi * step / n_fingers
            members.append(equator[np.argmin(np.abs(np.angle(np.exp(1j * (angles - target)))))])
        if len(set(members)) == n_fingers:
            sets.append(members)
    tuples = np.array(sets, np.int64).reshape(-1, n_fingers)
    labels = stage_labels(tuples, np.ones(len(tuples)), m, n_fingers)
    return {"label_points": points.astype(np.float32), "label_normals": v.astype(np.float32), **labels}


def make_dataset(root, grippers=("parallel_jaw", "barrett_bh8_280"), views=(6, 2)):
    from egbench.dataset.shards import INDEX, MANIFEST, shard_path, write_json, write_shard
    from egbench.hands.folders import gripper_by_name_or_folder

    rng = np.random.default_rng(0)
    entries, hashes = [], {}
    for name in grippers:
        g = gripper_by_name_or_folder(name)
        hashes[name] = g.content_hash
        for split, count in zip(("train", "test"), views, strict=True):
            for v in range(count):
                arrays = _sphere_view(rng, g.n_fingers)
                arrays["points"], arrays["normals"] = arrays["label_points"], arrays["label_normals"]
                key = f"{name}/spheres/s{split}/v{v:03d}"
                entry = {"key": key, "gripper": name, "split": split, "n_fingers": g.n_fingers}
                entry["shard"] = str(shard_path(root.__class__("."), key))
                write_shard(shard_path(root, key), arrays, entry)
                entries.append(entry)
    write_json(root / INDEX, entries, lines=True)
    write_json(root / MANIFEST, {"gripper_content_hashes": hashes, "views": len(entries)})
    return root


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    from egbench_efficientgrasp.training import TrainConfig, train

    root = make_dataset(tmp_path_factory.mktemp("spheres"))
    out = tmp_path_factory.mktemp("run")
    config = TrainConfig(config="tiny", ae_epochs=2, ae_steps_per_epoch=3, ae_rows=64, stage_epochs=(8, 2, 2))
    return root, out, config, train(root, out, config)


def test_tiny_training_lowers_the_loss_and_writes_its_files(tiny_run):
    import csv

    _root, out, _config, model_path = tiny_run
    rows = list(csv.DictReader((out / "progress.csv").read_text().splitlines()))
    assert [r["phase"] for r in rows] == ["ae"] * 2 + ["stage1"] * 8 + ["stage2"] * 2 + ["stage3"] * 2
    stage1 = [float(r["loss"]) for r in rows if r["phase"] == "stage1"]
    assert stage1[-1] < stage1[0]
    assert all(r["test_top1"] != "" for r in rows if r["phase"] != "ae")
    assert model_path == out / "model.pt" and (out / "checkpoint.pt").is_file()


def test_resume_continues_from_the_checkpoint(tmp_path, tiny_run):
    import csv

    from egbench.errors import ConfigError
    from egbench_efficientgrasp.training import TrainConfig, train

    root, _, _, _ = tiny_run
    config = TrainConfig(config="tiny", ae_epochs=1, ae_steps_per_epoch=2, ae_rows=32, stage_epochs=(2, 1, 1))
    train(root, tmp_path, config, max_epochs=2)
    with pytest.raises(ConfigError, match="--resume"):
        train(root, tmp_path, config)
    train(root, tmp_path, config, resume=True)
    rows = list(csv.DictReader((tmp_path / "progress.csv").read_text().splitlines()))
    assert [(r["phase"], r["epoch"]) for r in rows] == [
        ("ae", "1"),
        ("stage1", "1"),
        ("stage1", "2"),
        ("stage2", "1"),
        ("stage3", "1"),
    ]


def test_checkpoint_round_trip_with_weights_only(tiny_run, tmp_path):
    from egbench_efficientgrasp.training import load_model

    _, out, _, model_path = tiny_run
    payload = torch.load(model_path, weights_only=True)
    assert not any(k.startswith("autoencoder.decoder") for k in payload["state"])  # not needed for inference
    model, meta = load_model(model_path)
    again, _ = load_model(out / "checkpoint.pt")
    gen = torch.Generator().manual_seed(1)
    xyz = torch.rand(1, 120, 3, generator=gen) * 0.08
    normals = torch.nn.functional.normalize(torch.randn(1, 120, 3, generator=gen), dim=-1)
    g = model.gripper_feature(torch.rand(50, 3, 3, generator=gen) * 0.1)
    with torch.no_grad():
        a = model.propose(xyz, normals, g[None], 3)
        b = again.propose(xyz, normals, again.gripper_feature(torch.rand(50, 3, 3, generator=gen) * 0.1)[None], 3)
    assert a.sets[0].shape == b.sets[0].shape
    assert sorted(meta["grippers"]) == ["barrett_bh8_280", "parallel_jaw"]
    torch.save({"format": "something else"}, tmp_path / "bad.pt")
    from egbench.errors import ConfigError

    with pytest.raises(ConfigError, match="not an EfficientGrasp model"):
        load_model(tmp_path / "bad.pt")


def test_evaluate_gives_table_ii_rows(tiny_run):
    from egbench_efficientgrasp.evaluate import evaluate, to_markdown

    root, _, _, model_path = tiny_run
    rows = evaluate(model_path, root)
    by_name = {r.gripper: r for r in rows}
    assert set(by_name["parallel_jaw"].top1) == {1, 2} and set(by_name["barrett_bh8_280"].top1) == {1, 2, 3}
    assert all(0.0 <= v <= 1.0 for r in rows for v in [*r.top1.values(), *r.top10.values()])
    assert "| parallel_jaw | 2/2/– |" in to_markdown(rows)


def test_generator_proposes_n_finger_sets_and_caches_the_gripper_feature(tiny_run):
    from egbench.hands.folders import gripper_by_name_or_folder
    from egbench.interfaces import ObjectCloud
    from egbench_efficientgrasp.generator import EfficientGraspConfig, EfficientGraspContactGenerator

    _, _, _, model_path = tiny_run
    config = EfficientGraspConfig(checkpoint=str(model_path), top_k=5, diversity=0.01, rank="blend")
    generator = EfficientGraspContactGenerator(config)
    view = _sphere_view(np.random.default_rng(3), 3)
    cloud = ObjectCloud(view["label_points"].astype(float), view["label_normals"].astype(float))
    for name in ("barrett_bh8_280", "parallel_jaw"):
        gripper = gripper_by_name_or_folder(name)
        sets = generator.propose(cloud, gripper, np.random.default_rng(0))
        assert 1 <= len(sets) <= 5
        assert all(s.points.shape == (gripper.n_fingers, 3) for s in sets)
        assert [s.score for s in sets] == sorted((s.score for s in sets), reverse=True)
        again = generator.propose(cloud, gripper, np.random.default_rng(0))  # every random choice from the rng
        assert all(np.array_equal(a.points, b.points) for a, b in zip(sets, again, strict=True))
        # feasible and diverse: members 1 cm apart at least, no two sets with every member within 1 cm
        P = np.array([s.points for s in sets])
        apart = np.linalg.norm(P[:, :, None] - P[:, None], axis=-1)[:, ~np.eye(gripper.n_fingers, dtype=bool)]
        assert (apart >= 0.01 - 1e-9).all()
        near = np.linalg.norm(P[:, None, :, None] - P[None, :, None], axis=-1).min(-1).max(-1)  # later × earlier
        assert (near[np.tril_indices(len(P), -1)] >= 0.01 - 1e-9).all()
    assert len(generator._features) == 2
    assert EfficientGraspConfig.model_validate(generator.config.model_dump(mode="json")) == generator.config


@pytest.mark.parametrize("diversity", [0.0, 0.01])
def test_ranking_by_gqs_proposes_what_scoring_every_set_proposes(diversity):
    """``rank: gqs`` scores in full only the sets that can reach the top (``top_gqs``) and leaves the network's
    scores of them out: the same sets, in the same order, with the same scores to the bit as scoring every feasible
    set by GQS and walking that order (the shipped model, a real gripper, the half of a sphere a camera sees)."""
    from egbench.grasp.metrics import cloud_frame, gqs
    from egbench.hands.folders import gripper_by_name_or_folder
    from egbench.interfaces import ObjectCloud
    from egbench_efficientgrasp.generator import EfficientGraspConfig, EfficientGraspContactGenerator

    rng = np.random.default_rng(4)
    v = rng.normal(size=(600, 3))
    v = v[v[:, 0] < 0.2] / np.linalg.norm(v[v[:, 0] < 0.2], axis=1, keepdims=True)
    observed = ObjectCloud(v * 0.04 + np.array([0.5, 0.0, 0.04]), v)
    generator = EfficientGraspContactGenerator(EfficientGraspConfig(diversity=diversity, candidates=4096))
    gripper = gripper_by_name_or_folder("barrett_bh8_280")
    got = generator.propose(observed, gripper, np.random.default_rng(0))

    cloud = generator.input_cloud(observed)
    proposal = generator.scores(cloud, gripper)
    sets = generator.feasible_sets(cloud, gripper, proposal, np.random.default_rng(0))
    quality = gqs(cloud.points[sets], cloud.normals[sets], *cloud_frame(cloud.points))
    kept: list[int] = []
    for i in np.argsort(-quality, kind="stable"):
        near = np.linalg.norm(cloud.points[sets[i]][None, :, None] - cloud.points[sets[kept]][:, None], axis=-1)
        if diversity > 0 and kept and (near.min(-1).max(-1) < diversity).any():
            continue
        kept.append(int(i))
        if len(kept) == generator.config.top_k:
            break
    assert len(got) == len(kept) == generator.config.top_k
    for proposed, i in zip(got, kept, strict=True):
        assert np.array_equal(proposed.points, cloud.points[sets[i]]) and proposed.score == quality[i]


def test_a_pool_draws_every_proposed_contact_among_the_points_stage_1_scores_highest():
    """``pool: P`` draws the random sets among the P points stage 1 scores highest (the beam's members are among
    its k₁ ≤ P best already), so every proposed contact is one of them; without it contacts fall elsewhere too; the
    default's trial ids do not change (``pool`` is dumped only when set)."""
    from egbench.hands.folders import gripper_by_name_or_folder
    from egbench.interfaces import ObjectCloud
    from egbench_efficientgrasp.generator import EfficientGraspConfig, EfficientGraspContactGenerator

    rng = np.random.default_rng(4)
    v = rng.normal(size=(800, 3))
    v = v[v[:, 0] < 0.2] / np.linalg.norm(v[v[:, 0] < 0.2], axis=1, keepdims=True)
    observed = ObjectCloud(v * [0.05, 0.03, 0.04] + np.array([0.5, 0.0, 0.04]), v)
    gripper = gripper_by_name_or_folder("robotiq_3f")
    assert "pool" not in EfficientGraspConfig().model_dump() and EfficientGraspConfig(pool=128).model_dump()["pool"]
    outside = {}
    for pool in (0, 128):
        generator = EfficientGraspContactGenerator(EfficientGraspConfig(candidates=4096, pool=pool))
        sets = generator.propose(observed, gripper, np.random.default_rng(0))
        assert len(sets) == generator.config.top_k
        cloud = generator.input_cloud(observed)
        logits = generator.scores(cloud, gripper).point_logits[0].numpy()
        head = cloud.points[np.argsort(-logits, kind="stable")[:128]]
        members = np.concatenate([s.points for s in sets])
        nearest = np.linalg.norm(members[:, None] - head[None], axis=-1).min(axis=1)
        outside[pool] = int((nearest > 0).sum())
    assert outside[128] == 0 < outside[0]


@pytest.mark.slow
def test_train_and_eval_pssn_from_the_command_line(tmp_path, tiny_run):
    from test_cli import egbench

    root = tiny_run[0]
    out = tmp_path / "run"
    args = ["train", "pssn", "--data", root, "--out", out, "--config", "tiny", "--ae-epochs", "1"]
    result = egbench(*args, "--epochs", "1", "1", "1", "--k", "12", "6", "6", "--max-epochs", "2")
    assert result.returncode == 0, result.stderr
    again = egbench(*args, "--resume")
    assert again.returncode == 0, again.stderr
    assert "model:" in again.stdout and (out / "model.pt").is_file()
    assert torch.load(out / "model.pt", weights_only=True)["net_config"]["k1"] == 12
    table = egbench("eval", "pssn", "--data", root, "--checkpoint", out / "model.pt", "--markdown")
    assert table.returncode == 0, table.stderr
    assert "| barrett_bh8_280 | 2/2/2 |" in table.stdout


def test_match_points_and_mirror_completion():
    from egbench.grasp.completion import mirror_complete, vertical_axis
    from egbench_efficientgrasp.evaluate import match_points

    truth = np.array([[[0.0, 0, 0], [0.1, 0, 0]]])
    proposed = np.array([[[0.1, 0.004, 0], [0.0, 0, 0]], [[0.1, 0.006, 0], [0.0, 0, 0]]])
    assert match_points(proposed, truth).tolist() == [True, False]
    # the half of a cylinder (axis at x = 0.5, y = 0.1) a camera on +x sees: its axis from the normals alone
    angle = np.linspace(-1.4, 1.4, 200)
    normals = np.stack([np.cos(angle), np.sin(angle), np.zeros_like(angle)], axis=1)
    points = np.array([0.5, 0.1, 0.0]) + 0.03 * normals + np.array([0, 0, 1.0]) * np.linspace(0, 0.1, 200)[:, None]
    assert np.allclose(vertical_axis(points, normals), [0.5, 0.1], atol=1e-3)
    both, both_normals = mirror_complete(points, normals)
    assert both.shape == points.shape and (both[:, 0] < 0.5 - 0.01).any()  # the far side appears
    assert np.allclose(np.linalg.norm(both[:, :2] - [0.5, 0.1], axis=1), 0.03, atol=1e-3)
    assert np.allclose(np.einsum("ij,ij->i", both_normals[:, :2], both[:, :2] - [0.5, 0.1]), 0.03, atol=1e-3)


@pytest.mark.parametrize("name", ["parallel_jaw", "kinova_kg3"])
def test_the_shipped_model_beats_random_contacts_in_gqs(name):
    """The shipped model's first set against uniformly drawn tuples (the span filter on), by GQS in the object's
    frame, on whole-surface clouds of the 10 primitives (training objects of the small dataset: a smoke test of the
    shipped weights, not a held-out measurement — that is `egbench eval pssn` and benchmarks/efficientgrasp.py)."""
    from egbench.grasp.candidates import candidate_tuples
    from egbench.grasp.metrics import cloud_frame, gqs
    from egbench.grasp.pointcloud import farthest_point_sampling, sample_surface
    from egbench.hands.folders import gripper_by_name_or_folder
    from egbench.interfaces import ObjectCloud
    from egbench.objects.primitives import PrimitiveObjectSet, PrimitivesConfig
    from egbench_efficientgrasp.generator import EfficientGraspContactGenerator, shipped_model_path

    assert shipped_model_path().stat().st_size < 20e6
    objects = PrimitiveObjectSet(PrimitivesConfig(), 0)
    generator = EfficientGraspContactGenerator()
    gripper = gripper_by_name_or_folder(name)
    ours, uniform = [], []
    for object_name in objects.list_objects():
        asset = objects.load(object_name)
        rng = np.random.default_rng(0)
        points, normals = sample_surface(asset.vertices, asset.faces, 4096, rng)
        keep = farthest_point_sampling(points, 1024, rng)
        shift = np.array([0.5, 0.0, -asset.vertices[:, 2].min()])  # on the table
        points, normals = points[keep] + shift, normals[keep]
        centre, scale = cloud_frame(asset.vertices + shift)
        best = generator.propose(ObjectCloud(points, normals), gripper, rng)[0]
        ours.append(gqs(best.points[None], best.normals[None], centre, scale)[0])
        drawn = candidate_tuples(points, gripper, np.random.default_rng(0), 64, 0.01, True, None)
        uniform.append(gqs(points[drawn], normals[drawn], centre, scale).mean())
    assert np.mean(ours) > np.mean(uniform) + 0.15, (ours, uniform)


@pytest.mark.parametrize("forcing", ["none", "mixed", "members"])
def test_stage_pools_are_forced_only_when_asked(forcing):
    """``none``: the stage-2 candidates are the pairs of stage 1's top k₁ alone (a view whose pool misses every
    positive gets no positive target); ``members``/``mixed``: a ground-truth pair is among them (``mixed`` beside
    random points, so that a low stage-1 score does not single it out)."""
    from egbench_efficientgrasp.training import set_batch

    torch.manual_seed(0)
    model = PSSN(NetConfig.named("tiny")).eval()
    M = 120
    xyz = torch.rand(1, M, 3) * 0.08
    normals = torch.nn.functional.normalize(torch.randn(1, M, 3), dim=-1)
    h = torch.randn(1, M, model.config.fused)
    logits = torch.arange(M, dtype=torch.float32)[None]  # stage 1 prefers the last points
    truth, mask = torch.tensor([[[0, 1]]]), torch.tensor([[True]])  # far from stage 1's choice
    g = torch.randn(1, 256)
    out, target, _ = set_batch(model, xyz, normals, h, logits, g, truth, mask, 2, np.random.default_rng(0), forcing)
    assert out.shape == target.shape
    assert bool(target.any()) == (forcing != "none")


def test_subset_by_object_keeps_every_view_of_the_kept_objects():
    from egbench_efficientgrasp.data import Sample
    from egbench_efficientgrasp.training import object_of, subset_by_object

    samples = [
        Sample(f"{g}/prims/obj{o}/v{v:03d}", g, "train", 2, np.zeros((1, 3)), np.zeros((1, 3)), [])
        for g in ("a", "b")
        for o in range(8)
        for v in range(3)
    ]
    half = subset_by_object(samples, 0.5, seed=0)
    objects = {object_of(s.key) for s in half}
    assert len(objects) == 4 and len(half) == 4 * 2 * 3
    assert half == subset_by_object(samples, 0.5, seed=0) and subset_by_object(samples, 1.0, 0) == samples
    assert objects < {object_of(s.key) for s in subset_by_object(samples, 0.75, seed=0)}


def test_joint_schedule_trains_every_head_in_stage_one(tiny_run, tmp_path):
    import csv

    from egbench_efficientgrasp.training import TrainConfig, load_model, train

    root = tiny_run[0]
    config = TrainConfig(
        config="tiny",
        ae_epochs=1,
        ae_steps_per_epoch=2,
        ae_rows=32,
        stage_epochs=(2, 0, 0),
        schedule="joint",
        forcing="mixed",  # the untrained pools hold no positive triple: only forcing gives stage 3 a target
    )
    model, _ = load_model(train(root, tmp_path, config))
    torch.manual_seed(0)  # the same initial weights as the run's (its seed)
    initial = PSSN(config.net())
    rows = list(csv.DictReader((tmp_path / "progress.csv").read_text().splitlines()))
    assert [r["phase"] for r in rows] == ["ae", "stage1", "stage1"]
    for head in ("stage2", "stage3"):
        before, after = getattr(initial, head).state_dict(), getattr(model, head).state_dict()
        assert any(not torch.equal(before[k], after[k]) for k in before), head


def test_bce_set_loss_prefers_a_higher_scored_positive_and_skips_rows_without_one():
    from egbench_efficientgrasp.networks import bce_set_loss

    target = torch.tensor([[1.0, 0.0, 0.0, 0.0]])
    better = bce_set_loss(torch.tensor([[3.0, 0.0, -1.0, 0.5]]), target, hard=2)
    worse = bce_set_loss(torch.tensor([[-3.0, 0.0, -1.0, 0.5]]), target, hard=2)
    assert better.item() < worse.item()
    # the hard term takes the highest-scored wrong candidates: raising the best wrong one costs more than the worst
    raised_best = bce_set_loss(torch.tensor([[3.0, 0.0, -1.0, 1.5]]), target, hard=1)
    raised_worst = bce_set_loss(torch.tensor([[3.0, 0.0, 0.0, 0.5]]), target, hard=1)
    assert raised_best.item() > raised_worst.item()
    logits = torch.tensor([[2.0, float("-inf"), 0.0]], requires_grad=True)
    none = bce_set_loss(logits, torch.zeros(1, 3), torch.tensor([[True, False, True]]))
    assert none.item() == 0.0 and torch.isfinite(none)
    none.backward()
    assert torch.equal(logits.grad, torch.zeros(1, 3))


def test_set_geometry_tells_an_antipodal_pair_from_a_parallel_one():
    from egbench_efficientgrasp.networks import set_geometry

    xyz = torch.tensor([[[[-1.0, 0, 0], [1.0, 0, 0]], [[-1.0, 0, 0], [1.0, 0, 0]]]])  # (1, 2 sets, 2, 3)
    normals = torch.tensor([[[[-1.0, 0, 0], [1.0, 0, 0]], [[0.0, 0, 1], [0.0, 0, 1]]]])
    rel = xyz - xyz.mean(dim=2, keepdim=True)
    along, agree, length = set_geometry(rel, rel.norm(dim=-1, keepdim=True), normals)
    assert along[0, 0].flatten().tolist() == [1.0, 1.0] and length[0, 0].flatten().tolist() == [0.0, 0.0]
    assert along[0, 1].flatten().tolist() == [0.0, 0.0] and agree[0, 1].flatten().tolist() == [1.0, 1.0]
    # a head with the prior and a silent MLP ranks the antipodal pair first
    from egbench_efficientgrasp.networks import SetHead

    head = SetHead(fused=4, hidden=8, gripper=3, geometry=True, prior=True)
    torch.nn.init.zeros_(head.score[-1].weight)
    torch.nn.init.zeros_(head.score[-1].bias)
    logits = head(torch.randn(1, 2, 2, 4), xyz, normals, torch.randn(1, 3))
    assert logits[0, 0] > logits[0, 1]


def test_stage_two_with_bce_and_set_geometry_lowers_its_loss_from_an_init(tiny_run, tmp_path):
    """The stage-2 variant of docs/efficientgrasp.md ("Stage 2's loss") from a trained stage 1: the pair head starts
    fresh (its input grew), the rest loads, the loss falls and the checkpoint records the variant."""
    import csv

    from egbench_efficientgrasp.training import TrainConfig, load_model, train

    root, _, _, model_path = tiny_run
    config = TrainConfig(
        config="tiny",
        stage_epochs=(0, 6, 0),
        init=str(model_path),
        start="stage2",
        stage_loss="bce",
        set_geometry=True,
        eval_every=6,
    )
    model, metadata = load_model(train(root, tmp_path, config))
    initial, _ = load_model(model_path)
    rows = list(csv.DictReader((tmp_path / "progress.csv").read_text().splitlines()))
    losses = [float(r["loss"]) for r in rows if r["phase"] == "stage2"]
    assert len(losses) == 6 and losses[-1] < losses[0]
    assert model.config.set_geometry and metadata["train_config"]["stage_loss"] == "bce"
    assert torch.equal(model.backbone.sa[0][0].weight, initial.backbone.sa[0][0].weight)


def test_a_span_keeps_every_proposed_set_within_the_hands_reach(tiny_run):
    from egbench_efficientgrasp.evaluate import evaluate
    from egbench_efficientgrasp.networks import within_span

    xyz = torch.tensor([[[0.0, 0, 0], [0.005, 0, 0], [0.05, 0, 0], [0.3, 0, 0]]])
    sets = torch.tensor([[[0, 1], [0, 2], [0, 3]]])
    assert within_span(xyz, sets, torch.tensor([[0.01, 0.1]])).tolist() == [[False, True, False]]
    model = PSSN(NetConfig.named("tiny")).eval()
    normals = torch.nn.functional.normalize(torch.randn(1, 4, 3), dim=-1)
    span = torch.tensor([[0.01, 0.1]])
    with torch.no_grad():
        proposal = model.propose(xyz, normals, torch.randn(1, 256), 2, k=(4, 6, 6), span=span)
    kept = proposal.sets[1][0][torch.isfinite(proposal.scores[1][0])]
    assert sorted(kept.sort(dim=-1).values.tolist()) == [[0, 2], [1, 2]]
    root, _, _, model_path = tiny_run
    rows = evaluate(model_path, root, spannable=True)
    assert all(0.0 <= v <= 1.0 for r in rows for v in [*r.top1.values(), *r.ceiling.values()])
