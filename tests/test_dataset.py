"""Ground-truth contact sets: generated from real MuJoCo views, checked against the scores they claim, replayed in
trials."""

import shutil
import sqlite3

import numpy as np
import pytest
import yaml
from conftest import REPO
from test_cli import egbench

from egbench.dataset.generate import generate
from egbench.dataset.shards import cloud_digest, read_index, read_manifest, read_shard
from egbench.dataset.spec import expand_views, gripper_hashes, load_spec
from egbench.errors import ConfigError

pytestmark = pytest.mark.mujoco

SPEC = {
    "name": "tiny",
    "seed": 3,
    "grippers": ["parallel_jaw", "barrett_bh8_280"],
    "overrides": {"hold_s": 1.0},
    "splits": {
        "train": {"object_sets": [{"name": "primitives", "include": ["sphere_002"]}], "views": 1},
        "test": {"object_sets": [{"name": "primitives", "include": ["cylinder_001"]}], "views": 1},
    },
    "labels": {"contacts_on": "complete", "candidates": 1024, "max_checked": 24, "audit": 6, "mu_sweep": [0.2, 1.2]},
}


def write_spec(path, **changes):
    spec = {**SPEC, **changes}
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("dataset")
    spec = load_spec(write_spec(root / "spec.yaml"))
    summary = generate(spec, root / "out", workers=1)
    assert (summary.total, summary.generated, summary.skipped) == (4, 4, 0)
    return spec, root / "out"


def _shards(out):
    return {p.relative_to(out): p.read_bytes() for p in sorted((out / "shards").rglob("*.npz"))}


def test_same_seed_same_bytes_in_a_pool_and_another_seed_differs(dataset, tmp_path):
    spec, out = dataset
    again = generate(spec, tmp_path / "again", workers=2)
    assert again.generated == 4
    assert _shards(tmp_path / "again") == _shards(out)
    assert (tmp_path / "again" / "index.jsonl").read_text() == (out / "index.jsonl").read_text()
    other = load_spec(write_spec(tmp_path / "other.yaml", seed=4, grippers=["parallel_jaw"]))
    generate(other, tmp_path / "other", workers=1)
    a, _ = read_shard(out / read_index(out)[0]["shard"])
    b, _ = read_shard(tmp_path / "other" / read_index(tmp_path / "other")[0]["shard"])
    assert not np.array_equal(a["points"], b["points"])  # another seed: another pose, another view


def test_positives_meet_every_criterion_recomputed_independently(dataset, registry):
    from egbench.geometry import apply
    from egbench.grasp.metrics import epsilon_quality, gqs
    from egbench.hands.folders import resolve_gripper
    from egbench.hands.workspace import workspace_index

    spec, out = dataset
    labels = spec.spec.labels
    positives = 0
    for entry in read_index(out):
        arrays, meta = read_shard(out / entry["shard"])
        gripper = resolve_gripper(registry, entry["gripper"])
        workspace = workspace_index(gripper)
        points = arrays["label_points"].astype(float)
        normals = arrays["label_normals"].astype(float)
        centre, scale = arrays["object_centre"], float(arrays["object_scale"])
        mask = arrays["checked_positive"]
        positives += int(mask.sum())
        for k in np.flatnonzero(mask):
            t = arrays["checked_tuples"][k]
            p, n = points[t], normals[t]
            assert gqs(p[None], n[None], centre, scale)[0] > labels.gqs_threshold
            assert epsilon_quality(p[None], n[None], centre, scale, labels.mu, torsion=labels.torsion)[0] > 0
            T = arrays["checked_T_palm_world"][k].astype(float)
            row = int(arrays["checked_row"][k])
            # Kabsch residual: the workspace row's fingertips, moved by the stored palm pose, onto the contacts.
            assert np.linalg.norm(apply(T, workspace.tips_palm[row]) - p, axis=1).max() <= labels.reach_tolerance + 1e-5
            approach = T[:3, :3] @ gripper.approach_palm
            # The palm clear of the object (the whole surface and the view the IK sees), the hand of the table.
            for cloud in (points, arrays["points"].astype(float)):
                assert ((cloud - T[:3, 3]) @ approach).min() >= labels.plan.palm_clearance - 1e-5
            corners = gripper.collision_points_palm(workspace.actuators[row][None])
            assert (corners @ T[2, :3]).min() + T[2, 3] >= labels.plan.table_clearance - 1e-5
            # Each fingertip, opened for the approach, stands back from its contact along its pad normal.
            a = workspace.actuators[row]
            opened = gripper.fingertips_palm(gripper.pregrasp_actuators(a)[None])[0]
            backed_off = -np.sum((opened - workspace.tips_palm[row]) * workspace.pads_palm[row], axis=1)
            assert backed_off.min() >= labels.plan.approach_clearance - 1e-5
            pads = workspace.pads_palm[row] @ T[:3, :3].T
            assert np.all(-np.sum(pads * n, axis=1) >= -1e-5)  # every pad faces the surface it pushes
        # Negatives: the audit's non-positives really fail a criterion.
        for k in np.flatnonzero(~arrays["audit_positive"]):
            failed = [
                arrays["audit_gqs"][k] <= labels.gqs_threshold,
                arrays["audit_epsilon"][k] <= 0,
                not arrays["audit_reachable"][k],
            ]
            assert any(failed)
        assert meta["counts"]["positives"] == int(mask.sum())
        # Stage labels agree with the positives.
        assert arrays["point_count"].sum() == gripper.n_fingers * mask.sum()
        if gripper.n_fingers == 3:
            assert len(arrays["triples"]) == len({tuple(sorted(t)) for t in arrays["checked_tuples"][mask]})
        # Point labels carried over to the observed cloud: only points near a positive contact get one.
        contacts = points[np.flatnonzero(arrays["point_count"])]
        labelled = arrays["points"][arrays["observed_point_count"] > 0].astype(float)
        if len(labelled):
            gaps = np.linalg.norm(labelled[:, None] - contacts[None], axis=-1).min(axis=1)
            assert gaps.max() <= labels.transfer_radius + 1e-5
    assert positives > 0


def test_the_ik_accepts_every_stored_positive(dataset, registry):
    """Label reachability is the IK's acceptance: the analytic IK, with the planner settings the labels used and the
    view's observed cloud (what a trial gives it), reaches every stored positive."""
    from egbench.hands.folders import resolve_gripper
    from egbench.interfaces import ContactSet, ObjectCloud
    from egbench_analytic.solver import AnalyticConfig, AnalyticIKSolver

    spec, out = dataset
    ik = AnalyticIKSolver(AnalyticConfig(**spec.spec.labels.plan.model_dump()))
    solved = 0
    for entry in read_index(out):
        arrays, _ = read_shard(out / entry["shard"])
        gripper = resolve_gripper(registry, entry["gripper"])
        cloud = ObjectCloud(arrays["points"].astype(float), arrays["normals"].astype(float))
        for k in np.flatnonzero(arrays["checked_positive"])[:4]:
            t = arrays["checked_tuples"][k]
            contacts = ContactSet(arrays["label_points"][t].astype(float), arrays["label_normals"][t].astype(float), 0)
            plan = ik.solve(gripper, contacts, cloud)
            assert plan.reachable, (entry["key"], k, plan.residual_per_finger)
            solved += 1
    assert solved > 0


def test_splits_are_by_object(dataset, tmp_path, registry):
    spec, out = dataset
    manifest = read_manifest(out)
    assert set(manifest["splits"]["train"]).isdisjoint(manifest["splits"]["test"])
    views, _ = expand_views(spec, registry)
    assert {v.split for v in views if v.object_name == "sphere_002"} == {"train"}
    both = {"object_sets": [{"name": "primitives", "include": ["sphere_002", "box_*"]}], "views": 1}
    bad = load_spec(write_spec(tmp_path / "bad.yaml", splits={"train": SPEC["splits"]["train"], "test": both}))
    with pytest.raises(ConfigError, match="primitives/sphere_002 is in both 'train' and 'test'; splits are by object"):
        expand_views(bad, registry)


def test_resume_generates_only_missing_shards(dataset, tmp_path):
    spec, out = dataset
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    missing = copy / read_index(copy)[1]["shard"]
    missing.unlink()
    kept = {p: p.stat().st_mtime_ns for p in (copy / "shards").rglob("*.npz")}
    summary = generate(spec, copy, workers=1)
    assert (summary.generated, summary.skipped) == (1, 3)
    assert all(p.stat().st_mtime_ns == t for p, t in kept.items())
    assert _shards(copy) == _shards(out)


def test_manifest_names_version_seed_spec_and_gripper_hashes(dataset, tmp_path, registry):
    import egbench
    from egbench.hands.folders import resolve_gripper

    spec, out = dataset
    manifest = read_manifest(out)
    assert manifest["egbench_version"] == egbench.__version__
    assert manifest["seed"] == 3 and manifest["spec_hash"] == spec.hash and manifest["views"] == 4
    assert manifest["spec"]["labels"]["candidates"] == 1024
    for name in ("parallel_jaw", "barrett_bh8_280"):
        assert manifest["gripper_content_hashes"][name] == resolve_gripper(registry, name).content_hash
    import os

    folder = os.path.relpath(REPO / "grippers" / "parallel_jaw", tmp_path)
    local = load_spec(write_spec(tmp_path / "local.yaml", grippers=[{"name": "parallel_jaw", "path": folder}]))
    assert gripper_hashes(local, registry)["parallel_jaw"] == manifest["gripper_content_hashes"]["parallel_jaw"]
    changed = load_spec(write_spec(tmp_path / "changed.yaml", labels={**SPEC["labels"], "candidates": 512}))
    with pytest.raises(ConfigError, match="another spec"):
        generate(changed, out, workers=1)


def test_stats_prints_tables_and_writes_pngs(dataset, tmp_path):
    _, out = dataset
    result = egbench("data", "stats", out, "--plots", tmp_path)
    assert result.returncode == 0, result.stderr
    assert "parallel_jaw" in result.stdout and "μ=0.2" in result.stdout and "μ=1.2" in result.stdout
    for name in ("gqs.png", "epsilon.png", "mu_sweep.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_spec_is_one_line_naming_file_and_line(tmp_path):
    path = write_spec(tmp_path / "bad.yaml", labels={"candidates": 0})
    line = next(i for i, text in enumerate(path.read_text().splitlines(), 1) if "candidates" in text)
    result = egbench("data", "generate", "--spec", path, "--out", tmp_path / "out")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and f"{path}:{line} labels.candidates" in lines[0]


def test_replay_generator_reproduces_the_stored_view_and_set_in_a_trial(tmp_path, registry):
    """Labels on the observed cloud itself: the trial with the view's seed sees the same bytes and executes the
    stored tuple of its own cloud."""
    from egbench.hands.folders import resolve_gripper
    from egbench.objects.selection import open_object_set
    from egbench.trial.protocol import run_trial
    from egbench.trial.types import TrialSpec
    from egbench_analytic.solver import AnalyticIKSolver
    from egbench_dataset.generator import DatasetConfig, DatasetContactGenerator

    labels = {**SPEC["labels"], "contacts_on": "observed"}
    spec = load_spec(write_spec(tmp_path / "obs.yaml", grippers=["parallel_jaw"], labels=labels))
    generate(spec, tmp_path / "obs", workers=1)
    entry = next(e for e in read_index(tmp_path / "obs") if e["object_name"] == "sphere_002")
    arrays, _ = read_shard(tmp_path / "obs" / entry["shard"])
    settings = spec.settings
    gripper = resolve_gripper(registry, "parallel_jaw")
    scene = registry.get("simulators", "mujoco")().make_scene(gripper, settings.camera.model_dump())
    asset = open_object_set(registry, "primitives", {}, 3).load("sphere_002")
    generator = DatasetContactGenerator(DatasetConfig(directory=str(tmp_path / "obs"), kind="negative"))
    trial = TrialSpec(
        suite="t", simulator="mujoco", gripper="parallel_jaw", arm="floating", generator="dataset",
        ik_solver="analytic", object_set="primitives", object_name="sphere_002", trial_index=entry["view"],
        seed=entry["seed"], suite_seed=3, protocol=settings.model_dump(mode="json"), plugin_options={},
    )  # fmt: skip
    try:
        out = run_trial(trial, scene, gripper, asset, generator, AnalyticIKSolver(), settings, record=False)
        assert cloud_digest(out["cloud"].points) == entry["cloud_digest"]
        np.testing.assert_array_equal(out["cloud"].points.astype(np.float32), arrays["points"])
        stored = arrays["audit_tuples"][np.flatnonzero(~arrays["audit_positive"])[0]]
        np.testing.assert_array_equal(out["sets"][0].points, out["cloud"].points[stored])
        moved = {**trial.__dict__, "seed": entry["seed"] + 1}
        with pytest.raises(ConfigError, match="no view of parallel_jaw that matches"):
            run_trial(TrialSpec(**moved), scene, gripper, asset, generator, AnalyticIKSolver(), settings, False)
    finally:
        scene.close()


def test_validate_executes_positives_and_negatives_through_trials(dataset, tmp_path):
    _, out = dataset
    result = egbench("data", "validate", out, "--samples", "1", "--gripper", "parallel_jaw", "--out", tmp_path)
    assert result.returncode == 0, result.stderr
    assert "positive" in result.stdout and "negative" in result.stdout
    assert (tmp_path / "parallel_jaw" / "results.sqlite").is_file()
    suite = yaml.safe_load((tmp_path / "parallel_jaw" / "suite.yaml").read_text())
    assert suite["seed"] == 3 and suite["trials_per_object"] == 1 and suite["generators"][0]["name"] == "dataset"


def test_validate_with_the_learned_ik_alone_keeps_its_own_run_and_refuses_an_unknown_solver(dataset, tmp_path):
    _, out = dataset
    result = egbench("data", "validate", out, "--samples", "1", "--gripper", "parallel_jaw", "--ik", "sac", "--ik-only")
    assert result.returncode == 0, result.stderr
    run = out / "validation-sac-ik-only" / "parallel_jaw"
    suite = yaml.safe_load((run / "suite.yaml").read_text())
    ((solver),) = suite["ik_solvers"]
    assert solver["name"] == "sac" and solver["options"]["rigid_candidates"] is False  # the labels' rows left out
    with sqlite3.connect(run / "results.sqlite") as db:
        assert {ik for (ik,) in db.execute("SELECT ik_solver FROM trials")} == {"sac"}
    bad = egbench("data", "validate", out, "--ik", "newton", "--out", tmp_path)
    assert (
        bad.returncode != 0
        and bad.stderr.strip()
        == "egbench: error: --ik newton: one of analytic, sac (the IK solvers that take planner settings)"
    ), bad.stderr


def test_every_shipped_spec_validates(registry, shared_assets, monkeypatch):
    monkeypatch.chdir(REPO)
    specs = sorted((REPO / "data" / "specs").glob("*.yaml"))
    assert {"small", "small-dense", "medium", "paper"} <= {p.stem for p in specs}
    for path in specs:
        views, _ = expand_views(load_spec(path), registry)
        assert "test" in {v.split for v in views}, path.name  # table2-quick has the test split alone


def test_the_dense_spec_labels_the_small_specs_views(registry, shared_assets, monkeypatch):
    """small-dense differs from small in its labels only: for its grippers, the same views with the same seeds."""
    monkeypatch.chdir(REPO)
    small, _ = expand_views(load_spec(REPO / "data" / "specs" / "small.yaml"), registry)
    dense, _ = expand_views(load_spec(REPO / "data" / "specs" / "small-dense.yaml"), registry)
    grippers = {v.gripper for v in dense}
    assert {(v.key, v.seed) for v in dense} == {(v.key, v.seed) for v in small if v.gripper in grippers}


def test_generate_from_the_command_line_without_a_spec(tmp_path):
    out = tmp_path / "cli"
    result = egbench(
        "data", "generate", "--grippers", "parallel_jaw", "--objects", "primitives:sphere_002", "--views", "1",
        "--seed", "5", "--out", out,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    (entry,) = read_index(out)
    # the command line's defaults label the complete surface, as the specs do: a usable dataset (issue 12)
    assert (entry["gripper"], entry["object_name"], entry["contacts_on"]) == ("parallel_jaw", "sphere_002", "complete")
    assert entry["counts"]["positives"] > 0
    assert read_manifest(out)["seed"] == 5 and "1 views" in result.stdout
    again = egbench("data", "generate", "--grippers", "parallel_jaw", "--objects", "primitives:sphere_002",
                    "--seed", "5", "--out", out)  # fmt: skip
    assert again.returncode == 0 and "1 already in" in again.stdout and "generated 0 views" in again.stdout


def test_a_dataset_specs_relative_paths_resolve_against_the_spec_file(tmp_path, registry, monkeypatch):
    """A YCB root and a gripper folder given relative to the spec are found from any working folder."""
    from test_suite import _tiny_ycb

    from egbench.dataset.spec import split_objects

    _tiny_ycb(tmp_path / "assets" / "ycb")
    shutil.copytree(REPO / "grippers" / "parallel_jaw", tmp_path / "assets" / "jaw")
    (tmp_path / "specs").mkdir()
    splits = {"train": {"object_sets": [{"name": "ycb", "options": {"root": "../assets/ycb"}}], "views": 1}}
    grippers = [{"name": "parallel_jaw", "path": "../assets/jaw"}]
    path = write_spec(tmp_path / "specs" / "spec.yaml", grippers=grippers, splits=splits)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    monkeypatch.delenv("EGBENCH_YCB_ROOT", raising=False)
    spec = load_spec(path)
    ((object_set, name, options),) = split_objects(spec, registry)["train"]
    assert (object_set, name) == ("ycb", "001_box")
    assert options["root"] == str((tmp_path / "assets" / "ycb").resolve())
    assert gripper_hashes(spec, registry).keys() == {"parallel_jaw"}


def test_four_finger_gets_positives_the_ik_reaches(tmp_path):
    """four_finger on the small spec's cylinder view (seed 0, its labels): positives, each reached by the analytic IK
    with the labels' planner settings. Before its gripper.yaml declared ``planning.palm_point: tip_plane`` and the
    flexion its workspace samples (``workspace_range``), the same view had none: most rows were crossed digits,
    whose pads face away, and the rest missed by more than 5 mm with the palm point."""
    from egbench.hands.gripper import Gripper
    from egbench.interfaces import ContactSet, ObjectCloud
    from egbench_analytic.solver import AnalyticConfig, AnalyticIKSolver

    folder = REPO / "grippers" / "four_finger"
    spec = load_spec(
        write_spec(
            tmp_path / "spec.yaml",
            seed=0,
            protocol="efficientgrasp-v2",
            grippers=[{"name": "four_finger", "path": str(folder)}],
            overrides={},
            splits={"train": {"object_sets": [{"name": "primitives", "include": ["cylinder_001"]}], "views": 1}},
            labels={"contacts_on": "complete", "candidates": 4096, "max_checked": 64, "audit": 2},
        )
    )
    generate(spec, tmp_path / "out", workers=1)
    (entry,) = read_index(tmp_path / "out")
    arrays, _ = read_shard(tmp_path / "out" / entry["shard"])
    positives = np.flatnonzero(arrays["checked_positive"])
    assert len(positives) >= 1
    gripper = Gripper.load(folder)
    ik = AnalyticIKSolver(AnalyticConfig(**spec.spec.labels.plan.model_dump()))
    cloud = ObjectCloud(arrays["points"].astype(float), arrays["normals"].astype(float))
    for k in positives[:2]:
        t = arrays["checked_tuples"][k]
        contacts = ContactSet(arrays["label_points"][t].astype(float), arrays["label_normals"][t].astype(float), 0)
        assert ik.solve(gripper, contacts, cloud).reachable
