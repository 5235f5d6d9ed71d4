"""Procedurally generated grippers (``egbench gripper generate``): ordinary folders that validate, simulate in every
backend and run a real trial; the same seed writes the same bytes."""

import numpy as np
import pytest
from conftest import write_suite
from test_cli import egbench

from egbench.errors import ConfigError
from egbench.hands.gripper import Gripper
from egbench.hands.procedural import generate_gripper, write_gripper
from egbench.hands.workspace import fingertip_workspace


def _folder_bytes(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.mark.parametrize("closed_loop", [False, True])
def test_several_seeds_validate_and_their_workspaces_compute(tmp_path, closed_loop):
    counts = set()
    for seed in range(6):
        folder = write_gripper(generate_gripper(seed, closed_loop=closed_loop), tmp_path / f"g{seed}")
        g = Gripper.load(folder)
        counts.add(g.n_fingers)
        assert (len(g.spec.closed_loops) == 1) == closed_loop and g.passive_joints == (
            ["d1", "d2"] if closed_loop else []
        )
        ws = fingertip_workspace(g, rows=256, use_cache=False)
        assert len(ws.tips_palm) == 256 and np.isfinite(ws.tips_palm).all()  # every row closes its loop
        # the fingertips move with the actuators and the fingertips spread over 7 cm at their widest
        spread = np.linalg.norm(ws.tips_palm[:, :, None] - ws.tips_palm[:, None], axis=-1).max()
        assert ws.extents().min() > 0.01 and spread > 0.07, (seed, ws.extents(), spread)
    assert len(counts) > 1  # the finger count is drawn


def test_same_seed_same_bytes_and_another_seed_differs(tmp_path):
    a = _folder_bytes(write_gripper(generate_gripper(11), tmp_path / "a"))
    b = _folder_bytes(write_gripper(generate_gripper(11), tmp_path / "b"))
    c = _folder_bytes(write_gripper(generate_gripper(12), tmp_path / "c"))
    assert a == b and a != c
    assert set(a) == {"gripper.yaml", "README.md", "LICENSE", "CHANGELOG.md", f"{generate_gripper(11).name}.urdf"}
    # --fingers fixes the count and changes nothing else that was drawn
    assert (
        generate_gripper(11, fingers=4).name == "gen_s11_f4"
        and Gripper.load(write_gripper(generate_gripper(11, fingers=4), tmp_path / "d")).n_fingers == 4
    )


def test_bad_requests_are_one_line_errors(tmp_path):
    with pytest.raises(ConfigError, match="closed-loop palm takes 2–3 fingers"):
        generate_gripper(0, fingers=5, closed_loop=True)
    with pytest.raises(ConfigError, match="open palm takes 2–5 fingers"):
        generate_gripper(0, fingers=6)
    write_gripper(generate_gripper(0), tmp_path / "x")
    out = egbench("gripper", "generate", "--seed", "0", "--out", tmp_path / "x")
    assert out.returncode == 2 and "not empty (add --force" in out.stderr and "Traceback" not in out.stderr


@pytest.mark.mujoco
@pytest.mark.pybullet
@pytest.mark.sapien
def test_generate_then_validate_in_every_simulator_from_the_command_line(tmp_path):
    out = egbench("gripper", "generate", "--seed", "3", "--closed-loop", "--fingers", "3", "--out", tmp_path / "h")
    assert out.returncode == 0, out.stderr
    assert "gen_loop_s3_f3: 3 fingers, 3 actuators" in out.stdout and "1 closed loops" in out.stdout
    out = egbench("gripper", "validate", tmp_path / "h", "-s", "mujoco", "-s", "pybullet", "-s", "sapien")
    assert out.returncode == 0, out.stderr
    for simulator in ("mujoco", "pybullet", "sapien"):
        assert f"{simulator}: fingertips at rest" in out.stdout
    assert "512 of 512 workspace rows" in out.stdout


@pytest.mark.mujoco
@pytest.mark.parametrize("closed_loop", [False, True])
def test_a_generated_three_finger_gripper_runs_real_trials(tmp_path, closed_loop):
    from egbench.config.suite import load_suite
    from egbench.registry import Registry
    from egbench.results.runner import run_suite
    from egbench.results.store import ResultStore

    gen = generate_gripper(5, fingers=3, closed_loop=closed_loop)
    write_gripper(gen, tmp_path / gen.name)
    suite = write_suite(
        tmp_path / "s.yaml",
        grippers=[{"name": gen.name, "path": f"./{gen.name}"}],
        generators=["random"],
        object_sets=[{"name": "primitives", "count": 2}],
        trials_per_object=1,
        workers=1,
    )
    checked = egbench("validate", suite)
    assert checked.returncode == 0 and "ok, 2 trials" in checked.stdout, checked.stderr
    summary = run_suite(load_suite(suite), tmp_path / "out", Registry.default(), record=False)
    assert summary.errors == 0
    store = ResultStore(tmp_path / "out", create=False)
    rows = list(store.rows())
    store.close()
    assert len(rows) == 2 and {r["gripper"] for r in rows} == {gen.name}
    # the trials went through the protocol: contacts proposed and planned (some may fail the IK or the lift)
    assert all(r["failure"] != "generator_empty" for r in rows), [r["failure"] for r in rows]


def test_the_autoencoder_also_learns_from_generated_grippers(tmp_path, one_torch_thread):
    import csv

    from test_efficientgrasp import make_dataset

    from egbench_efficientgrasp.training import TrainConfig, train

    root = make_dataset(tmp_path / "spheres", views=(1, 1))
    extra = write_gripper(generate_gripper(2, fingers=5), tmp_path / "g5")
    losses = {}
    for key, ae_grippers in (("builtins", ()), ("with_generated", (str(extra),))):
        config = TrainConfig(config="tiny", ae_epochs=1, ae_steps_per_epoch=2, ae_rows=32, ae_grippers=ae_grippers)
        assert TrainConfig.from_dict(config.to_dict()) == config  # what --resume reads back
        train(root, tmp_path / key, config, max_epochs=1)
        (row,) = csv.DictReader((tmp_path / key / "progress.csv").read_text().splitlines())
        losses[key] = float(row["loss"])
    # the same seed and steps: only the extra five-finger workspace in each batch changes the loss
    assert losses["builtins"] != losses["with_generated"], losses


def test_a_dataset_spec_entry_with_a_path_is_opened_from_its_folder(tmp_path):
    from egbench.dataset.shards import MANIFEST, write_json
    from egbench_efficientgrasp.data import gripper_folders

    folder = write_gripper(generate_gripper(2, fingers=3), tmp_path / "hand")
    grippers = [{"name": "gen_s2_f3", "path": str(folder)}, {"name": "ruth"}, {"name": "gone", "path": "/nonexistent"}]
    write_json(tmp_path / MANIFEST, {"gripper_content_hashes": {}, "spec": {"grippers": grippers}})
    assert gripper_folders(tmp_path) == {"gen_s2_f3": str(folder)}
