"""Killing, terminating and hanging a real ``egbench run --workers 2``: no process outlives the run, finished trials
are kept, and a dead or stuck worker costs only its own trial."""

import json
import os
import signal
import sqlite3
import subprocess
import time
from pathlib import Path

import pytest
from conftest import EGBENCH_CLI, sigint_as_in_a_terminal, write_suite

pytestmark = [pytest.mark.mujoco, pytest.mark.slow]

CLI = EGBENCH_CLI
PATIENCE_S = 300  # how long a test waits for the run to reach the state it attacks (not a timing assertion)


def _rows(out: Path) -> list[tuple[str, str | None]]:
    try:
        with sqlite3.connect(out / "results.sqlite") as db:
            return db.execute("SELECT trial_id, failure FROM trials ORDER BY trial_id").fetchall()
    except sqlite3.OperationalError:  # the run has created the file but not yet its tables
        return []


def _session(sid: int) -> list[int]:
    """Live (non-zombie) processes of a session, from /proc."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            if os.getsid(int(entry.name)) == sid and stat.rsplit(")", 1)[1].split()[0] != "Z":
                pids.append(int(entry.name))
        except (OSError, IndexError):  # it ended while we looked
            continue
    return pids


def _workers(parent: int) -> list[int]:
    """The pool's worker processes: children of the run that are not multiprocessing's resource tracker."""
    workers = []
    for pid in _session(parent):
        try:
            ppid = int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
            cmdline = Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            continue
        if ppid == parent and b"resource_tracker" not in cmdline:
            workers.append(pid)
    return workers


def _start(tmp_path: Path, **suite_fields) -> tuple[subprocess.Popen, Path]:
    fields = {"object_sets": [{"name": "primitives", "count": 3}], **suite_fields}
    suite = write_suite(tmp_path / "s.yaml", **fields)
    out = tmp_path / "out"
    cmd = [*CLI, "run", str(suite), "--out", str(out), "--no-record", "--workers", "2"]
    log = (tmp_path / "log.txt").open("w")
    proc = subprocess.Popen(
        cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True, preexec_fn=sigint_as_in_a_terminal
    )
    log.close()
    return proc, out


def _wait_for(proc: subprocess.Popen, condition, what: str) -> None:
    deadline = time.monotonic() + PATIENCE_S
    while not condition():
        if proc.poll() is not None:
            pytest.fail(f"the run ended (exit {proc.returncode}) before {what}")
        if time.monotonic() > deadline:
            os.killpg(proc.pid, signal.SIGKILL)
            pytest.fail(f"gave up waiting for {what}")
        time.sleep(0.05)


def _left_over(sid: int) -> list[int]:
    """What of the session is still alive after a grace period; killed (so nothing leaks from the test itself)."""
    deadline = time.monotonic() + 30
    while _session(sid) and time.monotonic() < deadline:
        time.sleep(0.1)
    survivors = _session(sid)
    if survivors:
        os.killpg(sid, signal.SIGKILL)
    return survivors


def test_kill_9_of_the_run_leaves_no_worker_or_resource_tracker_behind(tmp_path):
    proc, out = _start(tmp_path)
    _wait_for(proc, lambda: len(_rows(out)) >= 1 and len(_workers(proc.pid)) == 2, "a first stored trial")
    assert len(_session(proc.pid)) >= 3  # the run, its two workers (and the resource tracker)
    os.kill(proc.pid, signal.SIGKILL)  # the run only, as a user or the OOM killer would
    proc.wait()
    assert _left_over(proc.pid) == []
    with sqlite3.connect(out / "results.sqlite") as db:
        assert db.execute("PRAGMA integrity_check").fetchone() == ("ok",)


def test_sigterm_stops_like_ctrl_c_keeping_finished_trials(tmp_path):
    proc, out = _start(tmp_path)
    _wait_for(proc, lambda: len(_rows(out)) >= 1 and len(_workers(proc.pid)) == 2, "a first stored trial")
    os.kill(proc.pid, signal.SIGTERM)
    assert proc.wait(timeout=PATIENCE_S) == 128 + signal.SIGTERM
    assert _left_over(proc.pid) == []
    log = (tmp_path / "log.txt").read_text()
    assert "Traceback" not in log
    assert log.count("interrupted (SIGTERM): every finished trial is stored") == 1
    rows = _rows(out)
    assert len(rows) >= 1 and not any(failure and failure.startswith("error:") for _, failure in rows)


def test_a_killed_worker_costs_only_its_trial_and_the_run_goes_on(tmp_path):
    proc, out = _start(tmp_path)
    _wait_for(proc, lambda: len(_rows(out)) >= 1 and len(_workers(proc.pid)) == 2, "a first stored trial")
    os.kill(_workers(proc.pid)[0], signal.SIGKILL)  # as a segfault in a simulator would
    assert proc.wait(timeout=PATIENCE_S) == 1, (tmp_path / "log.txt").read_text()
    failures = [failure for _, failure in _rows(out)]
    assert len(failures) == 6
    assert failures.count("error:crashed") == 1
    assert not any(f and f.startswith("error:") and f != "error:crashed" for f in failures)
    with sqlite3.connect(out / "results.sqlite") as db:
        (payload,) = db.execute("SELECT payload_json FROM trials WHERE failure = 'error:crashed'").fetchone()
    assert "SIGKILL" in json.loads(payload)["details"]["error"]
    assert _left_over(proc.pid) == []


def test_a_hung_trial_times_out_and_the_run_goes_on(tmp_path):
    # A stopped worker is a trial that never returns. The limit is far above what a trial here takes.
    proc, out = _start(tmp_path, overrides={"hold_s": 1.0, "trial_timeout_s": 30})
    _wait_for(proc, lambda: len(_rows(out)) >= 1 and len(_workers(proc.pid)) == 2, "a first stored trial")
    os.kill(_workers(proc.pid)[0], signal.SIGSTOP)
    assert proc.wait(timeout=PATIENCE_S) == 1, (tmp_path / "log.txt").read_text()
    failures = [failure for _, failure in _rows(out)]
    assert len(failures) == 6
    assert failures.count("error:timeout") == 1
    assert not any(f and f.startswith("error:") and f != "error:timeout" for f in failures)
    assert _left_over(proc.pid) == []


def test_ctrl_c_to_the_process_group_stops_the_run_and_its_workers(tmp_path):
    """What a terminal's Ctrl-C does: SIGINT to every process of the group, run and workers alike."""
    proc, out = _start(tmp_path)
    _wait_for(proc, lambda: len(_rows(out)) >= 1 and len(_workers(proc.pid)) == 2, "a first stored trial")
    os.killpg(proc.pid, signal.SIGINT)
    assert proc.wait(timeout=PATIENCE_S) == 128 + signal.SIGINT
    assert _left_over(proc.pid) == []
    log = (tmp_path / "log.txt").read_text()
    assert "Traceback" not in log and log.count("interrupted (Ctrl-C): every finished trial is stored") == 1
    rows = _rows(out)
    assert len(rows) >= 1 and not any(failure and failure.startswith("error:") for _, failure in rows)


def _shards(out: Path) -> list[Path]:
    return sorted((out / "shards").rglob("*.npz")) if (out / "shards").is_dir() else []


def test_kill_9_of_data_generate_leaves_no_worker_and_the_rerun_loses_or_repeats_no_view(tmp_path):
    import yaml

    spec = {
        "name": "killed",
        "seed": 3,
        "grippers": ["parallel_jaw"],
        "overrides": {"hold_s": 1.0},
        "splits": {"train": {"object_sets": [{"name": "primitives", "count": 4}], "views": 1}},
        "labels": {"candidates": 256, "max_checked": 8, "audit": 2},
    }
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(spec))
    out = tmp_path / "data"
    cmd = [*CLI, "data", "generate", "--spec", str(path), "--out", str(out), "--workers", "2"]
    with (tmp_path / "log.txt").open("w") as log:
        proc = subprocess.Popen(
            cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True, preexec_fn=sigint_as_in_a_terminal
        )
    _wait_for(proc, lambda: len(_shards(out)) >= 1 and len(_workers(proc.pid)) == 2, "a first shard")
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert _left_over(proc.pid) == []
    done = {p: p.read_bytes() for p in _shards(out)}
    rerun = subprocess.run(cmd, capture_output=True, text=True, timeout=PATIENCE_S)
    assert rerun.returncode == 0, rerun.stdout + rerun.stderr
    assert f"{len(done)} already in" in rerun.stdout
    index = [json.loads(line) for line in (out / "index.jsonl").read_text().splitlines()]
    keys = [entry["key"] for entry in index]
    assert len(keys) == 4 and len(set(keys)) == 4  # every view once
    assert len(_shards(out)) == 4 and not list(out.rglob("*.tmp"))
    assert all(p.read_bytes() == data for p, data in done.items())  # what was finished is kept as it was
