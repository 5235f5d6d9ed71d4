"""The example third-party distribution (examples/egbench-example-plugin) installs offline and plugs in.

It is installed with pip into a temporary directory (no network, global site-packages untouched) and used from
subprocesses that put that directory on PYTHONPATH, exactly as a user's separately installed plugin would be.
"""

from __future__ import annotations

import json
import os
import shutil
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from conftest import EGBENCH_CLI

pytestmark = [pytest.mark.mujoco, pytest.mark.slow]

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "egbench-example-plugin"
DISTRIBUTION = "egbench-example-plugin"
# `python -m egbench.cli` does not work (a package without __main__.py), so call the console entry directly.
EGBENCH = EGBENCH_CLI


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The example distribution, pip-installed into a fresh --target directory."""
    root = tmp_path_factory.mktemp("example_plugin")
    # Build from a copy: setuptools writes build/ and *.egg-info next to the sources it builds.
    source = root / "src"
    shutil.copytree(EXAMPLE, source, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    target = root / "site"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "--disable-pip-version-check",
            "--target",
            str(target),
            str(source),
        ],
        check=True,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert (target / "egbench_example").is_dir()
    return target


def _run(args: list[str], site: Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "EGBENCH_DISABLE_PLUGINS"}
    env["PYTHONPATH"] = os.pathsep.join([str(site), *filter(None, [os.environ.get("PYTHONPATH")])])
    return subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


def test_plugins_lists_the_example_distribution(site: Path, tmp_path: Path) -> None:
    proc = _run([*EGBENCH, "plugins"], site, tmp_path)
    assert proc.returncode == 0, proc.stderr
    for name in ("antipodal_example", "cubes_example", "tri_jaw", "rigid_example", "noisy_mujoco_example"):
        rows = [line for line in proc.stdout.splitlines() if f" {name} " in line]
        assert len(rows) == 1, proc.stdout
        assert DISTRIBUTION in rows[0], rows[0]
        assert " ok " in rows[0], rows[0]


def test_shipped_example_suite_validates(site: Path, tmp_path: Path) -> None:
    proc = _run([*EGBENCH, "validate", str(EXAMPLE / "suite.yaml")], site, tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "ok, 12 trials" in proc.stdout
    proc = _run([*EGBENCH, "validate", str(EXAMPLE / "tri_jaw_suite.yaml")], site, tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "ok, 4 trials" in proc.stdout


def test_suite_runs_with_the_example_plugins(site: Path, tmp_path: Path) -> None:
    suite = tmp_path / "example.yaml"
    suite.write_text(
        textwrap.dedent(
            """\
            name: example_plugin
            seed: 0
            simulators: [mujoco]
            grippers: [parallel_jaw]
            generators: [antipodal_example]
            ik_solvers: [analytic]
            object_sets:
              - {name: cubes_example, count: 1}
            trials_per_object: 1
            overrides: {hold_s: 0.5}
            """
        )
    )
    out = tmp_path / "out"
    proc = _run([*EGBENCH, "run", str(suite), "--out", str(out), "--no-record"], site, tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    db = sqlite3.connect(out / "results.sqlite")
    try:
        rows = db.execute("SELECT generator, object_set, failure, payload_json FROM trials").fetchall()
    finally:
        db.close()
    assert len(rows) == 1, rows
    generator, object_set, failure, payload = rows[0]
    assert (generator, object_set) == ("antipodal_example", "cubes_example")
    # Success is not required, but the trial must have gone through the example's code to an outcome: no error
    # (an EgbenchError the example raised included), the generator proposed sets, and the plan was executed.
    details = json.loads(payload)["details"]
    assert "error" not in details and "traceback" not in details, details
    assert failure in (None, "collision_on_approach", "no_contact", "slipped"), (failure, details)
    assert details["proposed_gqs"] > 0 and details["sim_steps"] > 0, details


def test_the_example_solver_and_simulator_run_in_a_suite(site: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    suite = EXAMPLE / "kit_suite.yaml"
    proc = _run([*EGBENCH, "run", str(suite), "--out", str(out), "--no-record"], site, tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    with sqlite3.connect(out / "results.sqlite") as db:
        rows = db.execute("SELECT simulator, ik_solver, failure, payload_json FROM trials").fetchall()
    assert len(rows) == 2
    for simulator, solver, failure, payload in rows:
        assert (simulator, solver) == ("noisy_mujoco_example", "rigid_example")
        assert not (failure or "").startswith(("error:", "solver_invalid", "generator_invalid")), payload
        backend = json.loads(payload)["backend"]
        assert backend["backend"] == "noisy_mujoco_example" and backend["depth_noise_m"] == 0.001


def test_the_examples_own_conformance_tests_pass(site: Path, tmp_path: Path) -> None:
    """The distribution's tests/test_conformance.py: one egbench.testing call per plugin, as a third party has."""
    tests = EXAMPLE / "tests" / "test_conformance.py"
    proc = _run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(tests)], site, tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "5 passed" in proc.stdout


def test_generator_is_deterministic_and_fits_every_gripper(site: Path, tmp_path: Path) -> None:
    script = textwrap.dedent(
        """\
        import numpy as np
        from egbench.grasp.pointcloud import sample_surface
        from egbench.registry import Registry
        from egbench.hands.folders import resolve_gripper
        from egbench.interfaces import ObjectCloud

        registry = Registry.default()
        cubes = registry.get("object_sets", "cubes_example")
        objects = cubes(cubes.Config(count=2), seed=7)
        assert objects.list_objects() == ["cube_000", "cube_001"]
        asset = objects.load("cube_001")
        assert objects.load("cube_001").extents.tolist() == asset.extents.tolist()
        points, normals = sample_surface(asset.vertices, asset.faces, 1024, np.random.default_rng(0))
        cloud = ObjectCloud(points=points, normals=normals)

        cls = registry.get("contact_generators", "antipodal_example")
        generator = cls(cls.Config(candidates=64, top_k=5))
        for name in ("parallel_jaw", "barrett_bh8_280", "tri_jaw"):
            gripper = resolve_gripper(registry, name)
            a = generator.propose(cloud, gripper, np.random.default_rng(3))
            b = generator.propose(cloud, gripper, np.random.default_rng(3))
            assert 1 <= len(a) <= 5, (name, len(a))
            assert all(s.points.shape == (gripper.n_fingers, 3) for s in a), name
            assert [s.score for s in a] == sorted((s.score for s in a), reverse=True), name
            assert all(np.array_equal(x.points, y.points) and x.score == y.score for x, y in zip(a, b)), name
        print("ok")
        """
    )
    proc = _run([sys.executable, "-c", script], site, tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.strip() == "ok"


# --- the tri_jaw gripper: a gripper added by data alone, found only through the distribution's entry point ---


def test_gripper_list_shows_the_example_gripper(site: Path, tmp_path: Path) -> None:
    assert not (EXAMPLE.parents[1] / "grippers" / "tri_jaw").exists()  # not one of egbench's own grippers
    proc = _run([*EGBENCH, "gripper", "list"], site, tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rows = [line for line in proc.stdout.splitlines() if " tri_jaw " in line]
    assert len(rows) == 1, proc.stdout
    cells = [c.strip() for c in rows[0].strip("│ ").split("│")]
    # name, fingers, actuators, joints, closed loops, source, distribution
    assert cells[:5] == ["tri_jaw", "3", "1", "3", "0"], cells
    assert cells[-1] == DISTRIBUTION, cells
    # The folder egbench opens is the installed package data, not the source tree.
    script = textwrap.dedent(
        """\
        from pathlib import Path

        from egbench.hands.gripper import Gripper
        from egbench.registry import Registry

        registry = Registry.default()
        folder = registry.get("grippers", "tri_jaw")  # what the entry point names: a Traversable of the folder
        assert isinstance(folder, Path), type(folder)
        gripper = Gripper.load(folder)
        print(registry.info("grippers", "tri_jaw").distribution)
        print(gripper.folder.resolve())
        print(sorted(p.name for p in gripper.folder.iterdir()))
        """
    )
    proc = _run([sys.executable, "-c", script], site, tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    distribution, folder, names = proc.stdout.strip().splitlines()
    assert distribution == DISTRIBUTION
    assert Path(folder) == (site / "egbench_example" / "grippers" / "tri_jaw").resolve()
    assert names == str(sorted(["CHANGELOG.md", "LICENSE", "README.md", "gripper.yaml", "tri_jaw.urdf"]))


def test_suite_runs_with_the_example_gripper(site: Path, tmp_path: Path) -> None:
    # examples/egbench-example-plugin/tri_jaw_suite.yaml: primitives box_000 and cylinder_001, 2 trials each.
    suite = EXAMPLE / "tri_jaw_suite.yaml"
    out = tmp_path / "out"
    proc = _run([*EGBENCH, "run", str(suite), "--out", str(out), "--no-record"], site, tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    db = sqlite3.connect(out / "results.sqlite")
    try:
        rows = db.execute("SELECT gripper, object_name, success, failure FROM trials").fetchall()
        meta = dict(db.execute("SELECT key, value FROM meta").fetchall())
    finally:
        db.close()
    assert len(rows) == 4, rows
    assert {r[0] for r in rows} == {"tri_jaw"}, rows
    assert sorted({r[1] for r in rows}) == ["box_000", "cylinder_001"], rows
    # The gripper's data is tuned to grasp these (3 or 4 of the 4 when it was written); one success keeps slack.
    assert sum(r[2] for r in rows) >= 1, rows
    plugins = {(p["group"], p["name"]): p["distribution"] for p in json.loads(meta["plugins"])}
    assert plugins[("egbench.grippers", "tri_jaw")] == DISTRIBUTION, plugins
    proc = _run([*EGBENCH, "results", str(out)], site, tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert " tri_jaw " in proc.stdout, proc.stdout
