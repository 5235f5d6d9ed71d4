"""Every benchmark runs at a tiny size, so none rots unnoticed; their figures are measured on demand, never here."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from conftest import REPO

pytestmark = pytest.mark.slow


def run_benchmark(name: str, *args, cwd: Path = REPO) -> str:
    out = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / name), *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=900,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout


def test_trial_overhead():
    # one warm-up trial: it is a MuJoCo trial too, whatever else the quickstart runs
    out = run_benchmark("trial_overhead.py", "--trials", 1, "--warmup", 1, "--repeat", 2, "--gripper", "parallel_jaw")
    assert "bare replay reproduces the trajectory" in out and "capture pass reproduced every timed trial" in out
    pixels = re.search(r"object pixels egbench/bare \[\((\d+), (\d+)\)\]", out)
    assert pixels and pixels[1] == pixels[2] != "0", "the bare renders see the object as the trial's camera does"


def test_backend_agreement():
    out = run_benchmark("backend_agreement.py", "--trials", 1, "--gripper", "parallel_jaw")
    assert "rest pose after settling" in out


def test_backend_agreement_on_another_suite(tmp_path):
    """``--suite``: that suite's trials and backends (here MuJoCo and PyBullet only); without MuJoCo, one line."""
    suite = {
        "name": "agreement",
        "seed": 0,
        "simulators": ["mujoco", "pybullet"],
        "grippers": ["parallel_jaw"],
        "generators": ["random"],
        "ik_solvers": ["analytic"],
        "object_sets": [{"name": "primitives", "count": 1}],
        "trials_per_object": 1,
    }
    path = tmp_path / "agreement.yaml"
    path.write_text(yaml.safe_dump(suite))
    out = run_benchmark("backend_agreement.py", "--trials", 1, "--suite", path)
    assert "same outcome mujoco / pybullet" in out and "sapien" not in out
    path.write_text(yaml.safe_dump({**suite, "simulators": ["pybullet"]}))
    refused = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / "backend_agreement.py"), "--suite", str(path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert refused.returncode == 1 and refused.stderr.strip().endswith(
        "lists no mujoco trials (MuJoCo plans every trial here)"
    )


def test_data_generation():
    out = run_benchmark("data_generation.py", "--grippers", "parallel_jaw", "--views", 1)
    assert "parallel_jaw" in out


def test_ik_eval_table():
    out = run_benchmark("ik_eval_table.py", "--targets", 2, "--solvers", "analytic", "--backends", "kinematic")
    assert "analytic" in out


def test_efficientgrasp_inference(tmp_path):
    data = tmp_path / "data"
    generate = subprocess.run(
        [sys.executable, "-m", "egbench.cli", "data", "generate", "--grippers", "parallel_jaw", "--objects",
         "primitives:sphere_002", "--views", "1", "--out", str(data)],
        capture_output=True, text=True, cwd=REPO, timeout=900,
    )  # fmt: skip
    assert generate.returncode == 0, generate.stderr[-3000:]
    out = run_benchmark("efficientgrasp.py", "--data", data, "--split", "train")
    assert "peak RSS growth" in out


def test_throughput():
    out = run_benchmark(
        "throughput.py", "--grippers", "parallel_jaw", "--objects", 1, "--trials-per-object", 1, "--workers", 1
    )
    assert "trials/s" in out and "ERRORS" not in out and "first trial began" in out


def test_propose_cpu():
    out = run_benchmark("propose_cpu.py", "--grippers", "parallel_jaw", "--repeats", 1)
    assert "CPU s/propose" in out and "parallel_jaw" in out


def test_planning_rate():
    out = run_benchmark("planning_rate.py", "--grippers", "parallel_jaw", "--views", 1, "--sets", 2)
    assert "batched" in out and "sets/s" in out


def test_store_rate():
    assert "results/s" in run_benchmark("store_rate.py", "--results", 20)


def test_features_table_i(tmp_path):
    from test_efficientgrasp import make_dataset

    data = make_dataset(tmp_path / "spheres", ("parallel_jaw", "ruth"), (3, 1))
    out = run_benchmark(
        "features.py",
        "--data",
        data,
        "--grippers",
        "parallel_jaw",
        "ruth",
        "--methods",
        "efficientgrasp",
        "unigrasp",
        "--config",
        "tiny",
        "--steps",
        1,
    )
    assert "| parallel_jaw | UniGrasp | 3 × 256 × 3 |" in out
    assert "| ruth | UniGrasp | unsupported (closed loops): failed (0) |" in out
    assert "EfficientGrasp / UniGrasp, beside the paper's" in out
