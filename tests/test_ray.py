"""The Ray executor on a local Ray instance: the same rows as the local executor, and a worker killed under a
trial costs nothing (the trial runs once more and is stored once). Deselect with ``-m 'not ray'``."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from conftest import write_suite

from egbench.config.suite import load_suite
from egbench.results.runner import run_suite
from egbench.results.store import ResultStore

pytestmark = [pytest.mark.mujoco, pytest.mark.ray, pytest.mark.slow]

PATIENCE_S = 300  # how long the killer waits for a trial to be running (not a timing assertion)


def _rows(out: Path) -> dict[str, tuple]:
    """Every stored column that a trial's outcome decides (not when it finished or how long its steps took)."""
    store = ResultStore(out, create=False)
    rows = {}
    for r in store.rows():
        payload = json.loads(r["payload_json"])
        payload.pop("timings_s", None)
        r = {k: v for k, v in r.items() if k not in ("finished_at", "payload_json")}
        rows[r["trial_id"]] = (r, payload)
    store.close()
    return rows


@pytest.fixture(scope="module")
def ray_instance():
    """One local Ray instance (2 CPUs, loopback, no dashboard) for the module's tests."""
    ray = pytest.importorskip("ray")
    from egbench.results.ray_executor import start_ray

    assert start_ray(None, 2)
    yield ray
    ray.shutdown()


@pytest.fixture(scope="module")
def suite(tmp_path_factory):
    path = write_suite(tmp_path_factory.mktemp("suite") / "s.yaml", object_sets=[{"name": "primitives", "count": 2}])
    return load_suite(path)


@pytest.fixture(scope="module")
def local_rows(suite, tmp_path_factory, registry):
    out = tmp_path_factory.mktemp("local")
    summary = run_suite(suite, out, registry, workers=2, record=False)
    assert summary.ran == 4 and summary.errors == 0
    return _rows(out)


def test_ray_gives_the_same_rows_as_the_local_executor(ray_instance, suite, local_rows, tmp_path, registry):
    summary = run_suite(suite, tmp_path, registry, workers=2, record=False, executor="ray")
    assert summary.ran == 4 and summary.errors == 0
    assert _rows(tmp_path) == local_rows


def _trial_workers() -> list[int]:
    """Ray worker processes running a trial now (Ray titles them ``ray::<task name>``)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if (entry / "cmdline").read_bytes().startswith(b"ray::egbench_trial"):
                    pids.append(int(entry.name))
            except OSError:
                continue
    return pids


def test_a_worker_killed_under_a_trial_reruns_it_once_and_stores_it_once(
    ray_instance, suite, local_rows, tmp_path, registry
):
    killed: list[int] = []
    stop = threading.Event()

    def kill_one() -> None:
        deadline = time.monotonic() + PATIENCE_S
        while not stop.is_set() and time.monotonic() < deadline:
            if pids := _trial_workers():
                os.kill(pids[0], signal.SIGKILL)  # as the OOM killer or a lost node would
                killed.append(pids[0])
                return
            time.sleep(0.02)

    killer = threading.Thread(target=kill_one)
    killer.start()
    stored = []
    try:
        summary = run_suite(suite, tmp_path, registry, workers=2, record=False, executor="ray", on_result=stored.append)
    finally:
        stop.set()
        killer.join()
    assert killed, "no trial was seen running"
    assert summary.ran == 4 and summary.errors == 0
    assert sorted(r.trial_id for r in stored) == sorted(local_rows)  # each trial handed to the store exactly once
    assert _rows(tmp_path) == local_rows  # the rerun trial gave what it gives anywhere


def test_without_ray_the_ray_executor_fails_in_one_line_saying_how_to_install(tmp_path):
    suite = write_suite(tmp_path / "s.yaml")
    code = "import sys; sys.modules['ray'] = None; from egbench.cli import main; main()"  # as if not installed
    proc = subprocess.run(
        [sys.executable, "-c", code, "run", str(suite), "--out", str(tmp_path / "out"), "--executor", "ray"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "egbench: error: the ray executor needs Ray: pip install 'egbench[ray]'"
    ]
    assert not (tmp_path / "out" / "results.sqlite").exists()
