"""Running suites into a results store: skipping finished trials, surviving crashes, keeping errors."""

import contextlib
import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest
from conftest import egbench_command, write_suite

from egbench.config.suite import load_suite
from egbench.registry import Registry
from egbench.results.runner import run_suite
from egbench.results.store import ResultStore

pytestmark = pytest.mark.mujoco


def _count(out):
    try:
        with sqlite3.connect(out / "results.sqlite") as db:
            return db.execute("SELECT COUNT(*) FROM trials").fetchone()[0]
    except sqlite3.OperationalError:  # the run has created the file but not yet its tables
        return 0


def test_second_run_skips_finished_trials(tmp_path, registry):
    suite = load_suite(write_suite(tmp_path / "s.yaml"))
    first = run_suite(suite, tmp_path / "out", registry, record=False, limit=3)
    assert (first.total, first.ran, first.skipped) == (4, 3, 0)
    second = run_suite(suite, tmp_path / "out", registry, record=False)
    assert (second.ran, second.skipped) == (1, 3)
    third = run_suite(suite, tmp_path / "out", registry, record=False)
    assert third.ran == 0 and _count(tmp_path / "out") == 4
    store = ResultStore(tmp_path / "out", create=False)
    meta = store.meta()
    assert meta["suite"] == "test" and any(p["name"] == "mujoco" for p in meta["plugins"])
    store.close()


def test_killed_run_resumes_without_losing_finished_trials(tmp_path):
    suite = write_suite(tmp_path / "s.yaml", object_sets=[{"name": "primitives", "count": 3}])
    out = tmp_path / "out"
    cmd = egbench_command("run", suite, "--out", out, "--no-record", "--workers", 1)
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if (out / "results.sqlite").exists() and _count(out) >= 2:
            break
        if proc.poll() is not None:
            pytest.fail(f"run ended before it could be killed: {proc.stderr.read().decode()}")
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # a crash: no clean-up runs
    proc.wait()
    proc.stderr.close()
    finished = _count(out)
    assert 2 <= finished < 6
    summary = run_suite(load_suite(suite), out, Registry.default(), record=False)
    assert summary.skipped == finished and summary.ran == 6 - finished
    assert _count(out) == 6


def test_a_failing_trial_is_stored_as_an_error_rerun_next_time_and_the_suite_goes_on(tmp_path, registry):
    import trimesh

    root = tmp_path / "ycb"
    (root / "000_broken").mkdir(parents=True)
    (root / "000_broken" / "000_broken.obj").write_text("this is not a mesh\n")
    (root / "001_box").mkdir()
    trimesh.creation.box(extents=[0.05, 0.05, 0.05]).export(root / "001_box" / "001_box.obj")
    suite = write_suite(
        tmp_path / "s.yaml", trials_per_object=1, object_sets=[{"name": "ycb", "options": {"root": str(root)}}]
    )
    out = tmp_path / "out"
    first = run_suite(load_suite(suite), out, registry, record=False)
    assert (first.ran, first.errors) == (2, 1)
    store = ResultStore(out, create=False)
    rows = {r["object_name"]: r for r in store.rows()}
    store.close()
    assert (
        rows["000_broken"]["failure"] == "error:ConfigError"
        and "cannot load mesh" in rows["000_broken"]["payload_json"]
    )
    assert not rows["001_box"]["failure"] or not rows["001_box"]["failure"].startswith("error:")
    second = run_suite(load_suite(suite), out, registry, record=False)
    assert (second.ran, second.skipped) == (1, 1)  # only the errored trial runs again
    assert _count(out) == 2


def test_a_broken_gripper_folder_is_rejected_before_any_trial(tmp_path, registry):
    from egbench.errors import ConfigError

    bad_gripper = tmp_path / "broken_jaw"
    bad_gripper.mkdir()
    (bad_gripper / "gripper.yaml").write_text("name: broken_jaw\ndescription: missing.urdf\n")
    suite = write_suite(tmp_path / "s.yaml", grippers=[{"name": "broken_jaw", "path": str(bad_gripper)}])
    with pytest.raises(ConfigError, match=r"grippers.0.path: .*gripper.yaml:\d+ palm: Field required"):
        run_suite(load_suite(suite), tmp_path / "out", registry, record=False)
    assert not (tmp_path / "out" / "results.sqlite").exists()


def _outcomes(out):
    import json

    store = ResultStore(out, create=False)
    rows = {}
    for r in store.rows():
        payload = json.loads(r["payload_json"])
        rows[r["trial_id"]] = (r["success"], r["failure"], r["gqs"], r["ik_error_mm"], payload["details"])
    store.close()
    return rows


def test_results_are_identical_in_one_process_and_in_a_pool_of_two(tmp_path, registry):
    suite = load_suite(write_suite(tmp_path / "s.yaml", object_sets=[{"name": "primitives", "count": 2}]))
    alone = run_suite(suite, tmp_path / "one", registry, workers=1, record=False)
    pooled = run_suite(suite, tmp_path / "two", registry, workers=2, record=False)
    assert alone.ran == pooled.ran == 4 and alone.errors == pooled.errors == 0
    assert _outcomes(tmp_path / "one") == _outcomes(tmp_path / "two")


def test_the_trial_timeout_is_a_run_limit_that_leaves_trial_ids_alone(tmp_path, registry):
    from egbench.config.suite import expand

    default = expand(load_suite(write_suite(tmp_path / "a.yaml")), registry)
    longer = expand(
        load_suite(write_suite(tmp_path / "b.yaml", overrides={"hold_s": 1.0, "trial_timeout_s": 5})), registry
    )
    assert [s.trial_id for s in default] == [s.trial_id for s in longer]
    assert "trial_timeout_s" not in default[0].protocol


def test_one_worker_keeps_the_trial_timeout_and_rebuilds_what_a_stopped_trial_left(tmp_path, registry):
    # trials run in this process with --workers 1; a limit far below a trial's duration stops each of them
    short = load_suite(write_suite(tmp_path / "a.yaml", overrides={"hold_s": 1.0, "trial_timeout_s": 0.05}))
    summary = run_suite(short, tmp_path / "out", registry, workers=1, record=False)
    assert summary.ran == 4 and summary.errors == 4
    assert {r["failure"] for r in ResultStore(tmp_path / "out", create=False).rows()} == {"error:timeout"}
    # the next run with the default limit runs them again, and they give what they give in a fresh process
    again = run_suite(load_suite(write_suite(tmp_path / "b.yaml")), tmp_path / "out", registry, workers=1, record=False)
    assert again.ran == 4 and again.errors == 0
    fresh = load_suite(write_suite(tmp_path / "c.yaml"))
    assert run_suite(fresh, tmp_path / "fresh", registry, workers=1, record=False).errors == 0
    assert _outcomes(tmp_path / "out") == _outcomes(tmp_path / "fresh")


_SLOW_OPTIONAL_IMPORT = (
    "import time\ntry:\n    time.sleep(0.3)\n    LOADED = True\nexcept BaseException:\n    LOADED = False\n"
)


def _slow_module(tmp_path, monkeypatch, name: str, text: str = _SLOW_OPTIONAL_IMPORT) -> str:
    (tmp_path / f"{name}.py").write_text(text)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, name, raising=False)  # imported afresh by every run, removed after
    return name


@pytest.mark.parametrize("limits", ["trial", "call", "trial around call"])
def test_a_limit_that_falls_inside_an_import_stops_the_code_after_it_and_leaves_the_module_whole(
    limits, tmp_path, monkeypatch
):
    # libraries guard optional imports with `except BaseException` (trimesh): a limit raised inside one would be
    # swallowed there and leave the module broken for every later trial of the process
    import importlib

    from egbench.results.runner import TrialTimedOut, wall_clock_limit
    from egbench.trial.budget import CallTimeout, call_budget

    name = _slow_module(tmp_path, monkeypatch, f"slow_import_{limits.replace(' ', '_')}")
    trial = wall_clock_limit(0.05) if limits != "call" else contextlib.nullcontext()
    call = call_budget(0.05 if limits == "call" else 10.0) if limits != "trial" else contextlib.nullcontext()
    started = time.monotonic()
    with pytest.raises(CallTimeout if limits == "call" else TrialTimedOut), trial, call:
        module = importlib.import_module(name)
        time.sleep(5)
    assert module.LOADED and 0.3 <= time.monotonic() - started < 2
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)  # no alarm left armed behind


def test_a_limit_waits_for_an_import_only_so_long(tmp_path, monkeypatch):
    import importlib

    import egbench.trial.budget as budget
    from egbench.results.runner import TrialTimedOut, wall_clock_limit

    monkeypatch.setattr(budget, "IMPORT_GRACE_S", 0.1)
    name = _slow_module(tmp_path, monkeypatch, "never_ending_import", "import time\ntime.sleep(5)\n")
    started = time.monotonic()
    with pytest.raises(TrialTimedOut), wall_clock_limit(0.05):
        importlib.import_module(name)
    assert time.monotonic() - started < 1


def _row(result):
    """A stored result without what may differ between runs of one trial (the phase timings)."""
    return (result.trial_id, result.success, result.failure, result.gqs, result.ik_error_mm, result.details)


def test_a_worker_reusing_its_scene_gives_a_trial_the_row_a_fresh_worker_gives(tmp_path, registry):
    # A worker keeps its scene (and MuJoCo its model and renderer) across trials and objects: nothing a trial
    # leaves behind may reach the next, so a trial run after others is the trial run first in a new worker.
    from egbench.config.suite import expand
    from egbench.results.workers import WorkerContext

    specs = expand(load_suite(write_suite(tmp_path / "s.yaml", trials_per_object=1)), registry)
    first, other = specs[0], next(s for s in specs if s.object_name != specs[0].object_name)
    fresh = WorkerContext(registry)
    try:
        alone = fresh.run(first, None, False)
    finally:
        fresh.close()
    worker = WorkerContext(registry)
    try:
        rows = [_row(worker.run(spec, None, False)) for spec in (first, other, first, first)]
    finally:
        worker.close()
    assert rows[0] == rows[2] == rows[3] == _row(alone) and rows[1][0] == other.trial_id
    assert alone.details.get("sim_steps")  # it ran the physics: the comparison covers execution


def test_scene_groups_go_whole_to_one_worker_until_only_stealing_is_left(tmp_path, registry):
    from egbench.config.suite import expand
    from egbench.results.runner import SceneDispatch, scene_groups

    specs = expand(load_suite(write_suite(tmp_path / "s.yaml", trials_per_object=3)), registry)
    specs.sort(key=lambda s: (s.object_name, s.trial_index))
    groups = scene_groups(specs)
    assert [len(g) for g in groups] == [3, 3] and {g[0].object_name for g in groups} == {s.object_name for s in specs}
    dispatch = SceneDispatch(specs, lanes=2)
    got = [dispatch.next(0), dispatch.next(1)]  # each worker its own group
    assert [s.object_name for s in got] == [groups[0][0].object_name, groups[1][0].object_name]
    got += [dispatch.next(0), dispatch.next(0)]  # worker 0 goes on with its group
    assert all(s.object_name == groups[0][0].object_name for s in got[2:])
    stolen = dispatch.next(0)  # no group left: worker 0 takes worker 1's last waiting trial
    assert stolen is groups[1][-1]
    got += [stolen, dispatch.next(1), dispatch.next(0), dispatch.next(1)]
    assert got[-2:] == [None, None] and sorted(s.trial_id for s in got[:-2]) == sorted(s.trial_id for s in specs)
