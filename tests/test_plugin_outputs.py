"""Plugin output is checked at the boundary (issue 19): every way a generator or solver breaks its interface is a
``generator_invalid`` / ``solver_invalid`` trial naming the plugin and what was wrong, a call past its budget is a
``generator_timeout`` / ``solver_timeout``, and Ctrl-C does not wait for plugin code."""

from __future__ import annotations

import importlib.metadata as md
import json
import os
import signal
import sqlite3
import subprocess
import time
from pathlib import Path

import pytest
from conftest import egbench_command, sigint_as_in_a_terminal, write_suite

from egbench.config.suite import load_suite
from egbench.registry import GROUPS, Registry
from egbench.results.runner import run_suite
from egbench.results.store import ResultStore

pytestmark = pytest.mark.mujoco

HERE = Path(__file__).resolve().parent
FAULTY = HERE / "plugins_for_tests"
FAULTY_EPS = {
    "egbench.contact_generators": {"faulty": "faulty_plugins:FaultyGenerator"},
    "egbench.ik_solvers": {"faulty_ik": "faulty_plugins:FaultySolver"},
}


def registry_with(extra: dict[str, dict[str, str]]) -> Registry:
    eps = [ep for group in GROUPS.values() for ep in md.entry_points(group=group)]
    eps += [md.EntryPoint(name, value, group) for group, names in extra.items() for name, value in names.items()]
    return Registry(eps)


def write_distribution(site: Path, name: str, version: str, entry_points: dict[str, dict[str, str]]) -> None:
    """A distribution's metadata on a ``sys.path`` folder, as pip writes it: enough for entry points."""
    info = site / f"{name.replace('-', '_')}-{version}.dist-info"
    info.mkdir(parents=True, exist_ok=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n")
    lines = []
    for group, names in entry_points.items():
        lines += [f"[{group}]", *(f"{k} = {v}" for k, v in names.items()), ""]
    (info / "entry_points.txt").write_text("\n".join(lines))


def _rows(out: Path) -> dict[str, dict]:
    store = ResultStore(out, create=False)
    rows = {}
    for r in store.rows():
        spec = json.loads(r["spec_json"])
        key = spec["plugin_options"]["generator"].get("fault") or spec["plugin_options"]["ik_solver"].get("fault")
        rows[key] = {**r, "details": json.loads(r["payload_json"])["details"]}
    store.close()
    return rows


GENERATOR_CASES = {
    # fault: (failure, words in the detail)
    "returns_none": ("generator_invalid", "propose returned None"),
    "ndarray": ("generator_invalid", "propose returned a ndarray, expected a list of ContactSet"),
    "nan_points": ("generator_invalid", "contact set 0 points holds 6 non-finite values"),
    "nan_normals": ("generator_invalid", "contact set 0 normals holds 6 non-finite values"),
    "one_too_few": ("generator_invalid", "contact set 0 has 1 points, but parallel_jaw has 2 fingers"),
    "one_too_many": ("generator_invalid", "contact set 0 has 3 points, but parallel_jaw has 2 fingers"),
    "long_normals": ("generator_invalid", "contact set 0 normals row 0 has length 2, expected a unit vector"),
    "nan_score": ("generator_invalid", "contact set 0 score is nan"),
    "sleep": ("generator_timeout", "propose ran longer than its budget of 0.5 s (propose_timeout_s)"),
}
SOLVER_CASES = {
    "nan_pose": ("solver_invalid", "T_palm_world holds 1 non-finite value"),
    "actuator_out_of_range": ("solver_invalid", "actuator 'close' = 1.045 is outside its range [0, 0.045]"),
    "wrong_shape": ("solver_invalid", "targets_world has shape (1, 3), expected (2, 3)"),
    "not_a_plan": ("solver_invalid", "solve returned a dict, expected an egbench GraspPlan"),
    "sleep": ("solver_timeout", "solve ran longer than its budget of 0.5 s (solve_timeout_s)"),
}


def test_every_broken_output_is_an_invalid_or_timed_out_trial_naming_the_plugin(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(FAULTY))
    registry = registry_with(FAULTY_EPS)
    generators = [{"name": "faulty", "options": {"fault": f}} for f in ["none", "lists", *GENERATOR_CASES]]
    common = {
        "object_sets": [{"name": "primitives", "count": 1}],
        "trials_per_object": 1,
        "overrides": {"hold_s": 0.3, "propose_timeout_s": 0.5, "solve_timeout_s": 0.5},
    }
    suite = write_suite(tmp_path / "g.yaml", generators=generators, **common)
    summary = run_suite(load_suite(suite), tmp_path / "g", registry, workers=1, record=False)
    assert summary.errors == 0
    rows = _rows(tmp_path / "g")
    for fault, (failure, words) in GENERATOR_CASES.items():
        assert rows[fault]["failure"] == failure, fault
        assert rows[fault]["details"]["detail"].startswith("contact generator 'faulty': "), fault
        assert words in rows[fault]["details"]["detail"], rows[fault]["details"]["detail"]
        assert rows[fault]["details"].get("fingers_after_close") is None  # nothing was executed
    # Lists where arrays are documented are fine, and give the same trial as arrays.
    assert rows["lists"]["failure"] not in {"generator_invalid", "generator_timeout"}
    assert (rows["lists"]["failure"], rows["lists"]["gqs"]) == (rows["none"]["failure"], rows["none"]["gqs"])
    assert rows["sleep"]["details"].get("detail") and summary.ran == len(generators)

    solvers = [{"name": "faulty_ik", "options": {"fault": f}} for f in ["none", *SOLVER_CASES]]
    suite = write_suite(tmp_path / "s.yaml", ik_solvers=solvers, **common)
    run_suite(load_suite(suite), tmp_path / "s", registry, workers=1, record=False)
    rows = _rows(tmp_path / "s")
    for fault, (failure, words) in SOLVER_CASES.items():
        assert rows[fault]["failure"] == failure, fault
        assert rows[fault]["details"]["detail"].startswith("IK solver 'faulty_ik': "), fault
        assert words in rows[fault]["details"]["detail"], rows[fault]["details"]["detail"]
    assert rows["none"]["failure"] not in {"solver_invalid", "solver_timeout"}


def test_timeouts_are_run_limits_rerun_next_time_and_shown_in_the_report(tmp_path, monkeypatch):
    from egbench.results.report import render_table, summarise

    monkeypatch.syspath_prepend(str(FAULTY))
    registry = registry_with(FAULTY_EPS)
    fields = {
        "generators": [{"name": "faulty", "options": {"fault": "sleep", "sleep_s": 2.0}}],
        "object_sets": [{"name": "primitives", "count": 1}],
        "trials_per_object": 1,
        "overrides": {"hold_s": 0.3, "propose_timeout_s": 0.2},
    }
    first = run_suite(load_suite(write_suite(tmp_path / "a.yaml", **fields)), tmp_path / "out", registry, record=False)
    assert first.ran == 1
    store = ResultStore(tmp_path / "out", create=False)
    (row,) = list(store.rows())
    store.close()
    assert row["failure"] == "generator_timeout"
    import io

    from rich.console import Console

    console = Console(file=io.StringIO(), width=300)
    console.print(render_table(summarise([row])))
    assert "generator_timeout 1" in console.file.getvalue()
    # A larger budget keeps the trial's id (a run limit) and the timed-out trial runs again.
    fields["overrides"] = {"hold_s": 0.3, "propose_timeout_s": 30}
    second = run_suite(load_suite(write_suite(tmp_path / "b.yaml", **fields)), tmp_path / "out", registry, record=False)
    assert (second.ran, second.skipped) == (1, 0)
    store = ResultStore(tmp_path / "out", create=False)
    (again,) = list(store.rows())
    store.close()
    assert again["trial_id"] == row["trial_id"] and again["failure"] != "generator_timeout"


def test_ctrl_c_with_two_workers_does_not_wait_for_a_sleeping_propose(tmp_path):
    site = tmp_path / "site"
    write_distribution(site, "egbench-faulty", "0.1.0", FAULTY_EPS)
    fields = {
        "generators": [{"name": "faulty", "options": {"fault": "sleep", "sleep_s": 600.0}}],
        "object_sets": [{"name": "primitives", "count": 2}],
    }
    suite = write_suite(tmp_path / "s.yaml", **fields)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), str(FAULTY), os.environ.get("PYTHONPATH", "")])}
    cmd = egbench_command("run", suite, "--out", tmp_path / "o")
    log = (tmp_path / "log.txt").open("w")
    proc = subprocess.Popen(
        [*cmd, "--no-record", "--workers", "2"],
        stdout=log,
        stderr=subprocess.STDOUT,
        env=env,
        start_new_session=True,
        preexec_fn=sigint_as_in_a_terminal,
    )
    log.close()
    deadline = time.monotonic() + 300
    # Wait until a worker is inside propose (its settle and observe done): the run has printed its plan by then.
    while "trials, 0 already finished" not in (tmp_path / "log.txt").read_text():
        assert proc.poll() is None, (tmp_path / "log.txt").read_text()
        assert time.monotonic() < deadline
        time.sleep(0.1)
    time.sleep(5)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C in a terminal signals the whole foreground group
    try:
        code = proc.wait(timeout=120)  # far less than the 600 s the plugin sleeps
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        pytest.fail("Ctrl-C waited for the plugin")
    assert code == 128 + signal.SIGINT, (tmp_path / "log.txt").read_text()
    assert "interrupted (Ctrl-C)" in (tmp_path / "log.txt").read_text()
    with sqlite3.connect(tmp_path / "o" / "results.sqlite") as db:
        assert db.execute("SELECT COUNT(*) FROM trials").fetchone()[0] == 0


def test_the_propose_budget_interrupts_plugin_code_in_pool_workers(tmp_path):
    site = tmp_path / "site"
    write_distribution(site, "egbench-faulty", "0.1.0", FAULTY_EPS)
    fields = {
        "generators": [{"name": "faulty", "options": {"fault": "sleep", "sleep_s": 600.0}}],
        "object_sets": [{"name": "primitives", "count": 2}],
        "trials_per_object": 1,
        "overrides": {"hold_s": 0.3, "propose_timeout_s": 0.5},
    }
    suite = write_suite(tmp_path / "s.yaml", **fields)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), str(FAULTY), os.environ.get("PYTHONPATH", "")])}
    cmd = egbench_command("run", suite, "--out", tmp_path / "o")
    done = subprocess.run([*cmd, "--no-record", "--workers", "2"], env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    with sqlite3.connect(tmp_path / "o" / "results.sqlite") as db:
        failures = [f for (f,) in db.execute("SELECT failure FROM trials")]
    assert failures == ["generator_timeout", "generator_timeout"]


def test_a_call_budget_keeps_an_outer_alarm_and_falls_back_outside_the_main_thread():
    import threading

    from egbench.trial.budget import CallTimeout, call_budget

    fired = []

    def outer(signum, frame):
        fired.append(signum)
        raise KeyboardInterrupt  # as a trial-level limit would stop the trial

    previous = signal.signal(signal.SIGALRM, outer)
    try:
        # An outer alarm due before the budget runs out fires through its own handler, once.
        signal.setitimer(signal.ITIMER_REAL, 0.2)
        with pytest.raises(KeyboardInterrupt), call_budget(30.0):
            time.sleep(30)
        assert fired == [signal.SIGALRM] and signal.getitimer(signal.ITIMER_REAL)[0] == 0
        # An outer alarm due after the budget: the budget interrupts first, the outer one is re-armed for later.
        signal.setitimer(signal.ITIMER_REAL, 30.0)
        with pytest.raises(CallTimeout), call_budget(0.1):
            time.sleep(30)
        remaining = signal.getitimer(signal.ITIMER_REAL)[0]
        assert 20 < remaining <= 30 and signal.getsignal(signal.SIGALRM) is outer
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    # Outside the main thread no alarm can be set: the call runs to its end and is judged afterwards.
    outcome = []

    def in_thread():
        try:
            with call_budget(0.05):
                time.sleep(0.2)
        except CallTimeout as exc:
            outcome.append(str(exc))

    thread = threading.Thread(target=in_thread)
    thread.start()
    thread.join()
    assert outcome == ["ran longer than its budget of 0.05 s"]
