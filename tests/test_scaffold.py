"""``egbench new KIND NAME`` (issue 19): each skeleton imports from the folder it was written to and passes its own
conformance test as written; the generator's installs with pip and runs in its suite."""

from __future__ import annotations

import importlib
import os
import subprocess
import sys

import pytest
from conftest import EGBENCH_CLI

from egbench.errors import ConfigError
from egbench.scaffold import KINDS, write_skeleton

EGBENCH = EGBENCH_CLI


@pytest.mark.mujoco
@pytest.mark.parametrize("kind", list(KINDS))
def test_each_skeleton_passes_its_own_conformance_test(kind, tmp_path, monkeypatch):
    name = f"new_{kind.replace('-', '_')}"
    root = write_skeleton(kind, name, tmp_path)
    assert (root / "pyproject.toml").is_file() and (root / "suite.yaml").is_file()
    monkeypatch.syspath_prepend(str(root))
    monkeypatch.syspath_prepend(str(root / "tests"))
    test = importlib.import_module("test_conformance")
    try:
        test.test_conformance()  # the check the skeleton ships, as pytest would run it
    finally:
        sys.modules.pop("test_conformance", None)


def test_bad_names_and_existing_folders_are_one_line_errors(tmp_path):
    with pytest.raises(ConfigError, match="suites accept only names matching"):
        write_skeleton("generator", "My-Gen", tmp_path)
    with pytest.raises(ConfigError, match="unknown plugin kind 'planner'"):
        write_skeleton("planner", "x", tmp_path)
    write_skeleton("gripper", "jaw", tmp_path)
    with pytest.raises(ConfigError, match="already exists"):
        write_skeleton("gripper", "jaw", tmp_path)


@pytest.mark.mujoco
@pytest.mark.slow
def test_the_generator_skeleton_installs_and_runs_in_its_suite(tmp_path):
    made = subprocess.run(
        [*EGBENCH, "new", "generator", "fresh_gen", "--out", str(tmp_path)], capture_output=True, text=True
    )
    assert made.returncode == 0, made.stderr
    root = tmp_path / "egbench-fresh-gen"
    site = tmp_path / "site"
    pip = [sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation", "--no-index", "-q"]
    subprocess.run([*pip, "--target", str(site), str(root)], check=True, capture_output=True, timeout=300)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(site), os.environ.get("PYTHONPATH")]))}
    listed = subprocess.run([*EGBENCH, "plugins"], env=env, capture_output=True, text=True)
    row = next(line for line in listed.stdout.splitlines() if " fresh_gen " in line)
    assert "egbench-fresh-gen" in row and " ok " in row
    out = tmp_path / "out"
    ran = subprocess.run(
        [*EGBENCH, "run", str(root / "suite.yaml"), "--out", str(out), "--no-record", "--limit", "1"],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert ran.returncode == 0, ran.stdout + ran.stderr
    assert "ran 1 new trials" in ran.stdout and "fresh_gen" in ran.stdout
