"""The command line as a user meets it: exit codes, one-line errors, tables."""

import contextlib
import subprocess

import pytest
from conftest import EGBENCH_CLI, REPO, write_suite

CLI = EGBENCH_CLI


def egbench(*args, cwd=REPO, env=None):
    return subprocess.run([*CLI, *map(str, args)], capture_output=True, text=True, cwd=cwd, env=env, timeout=600)


def test_validate_prints_the_trial_count():
    out = egbench("validate", "suites/quickstart.yaml")
    assert out.returncode == 0, out.stderr
    assert "ok, 120 trials" in out.stdout


def test_validate_unknown_plugin_exits_nonzero_with_one_line(tmp_path):
    suite = write_suite(tmp_path / "s.yaml", simulators=["mujocoo"])
    out = egbench("validate", suite)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "unknown simulator 'mujocoo'; known: mujoco" in lines[0]
    assert "Traceback" not in out.stderr


def test_validate_malformed_yaml_names_the_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: bad\nseed: 1\nsimulators: [mujoco\n")
    out = egbench("validate", path)
    assert out.returncode == 2 and f"{path}:4:" in out.stderr and "malformed YAML" in out.stderr


def test_missing_suite_file_is_one_line(tmp_path):
    out = egbench("validate", tmp_path / "nope.yaml")
    assert out.returncode == 2 and "cannot read" in out.stderr and "Traceback" not in out.stderr


def test_plugins_lists_builtins_with_distribution():
    out = egbench("plugins")
    assert out.returncode == 0
    rows = {line.split("│")[1].strip(): line for line in out.stdout.splitlines() if line.count("│") >= 5}
    for name in ("mujoco", "random", "analytic", "primitives", "pybullet_data", "ycb", "parallel_jaw", "ur5"):
        cells = [c.strip() for c in rows[name].split("│")]
        assert cells[3] == "egbench" and cells[5] == "ok", rows[name]


def test_gripper_list_shows_the_builtins():
    out = egbench("gripper", "list")
    assert out.returncode == 0
    assert "barrett_bh8_280" in out.stdout and "parallel_jaw" in out.stdout


@pytest.mark.mujoco
def test_run_results_and_view(tmp_path):
    suite = write_suite(tmp_path / "s.yaml", object_sets=[{"name": "primitives", "count": 1}])
    out_dir = tmp_path / "out"
    run = egbench("run", suite, "--out", out_dir)
    assert run.returncode == 0, run.stderr
    assert "ran 2 new trials" in run.stdout and "parallel_jaw" in run.stdout
    again = egbench("run", suite, "--out", out_dir)
    assert "ran 0 new trials" in again.stdout and "skipped 2" in again.stdout
    results = egbench("results", out_dir, "--markdown")
    assert results.returncode == 0
    assert "| mujoco | parallel_jaw | floating | random | analytic | 2 |" in results.stdout
    view = egbench("view", out_dir)
    assert view.returncode == 0 and "rerun " in view.stdout and ".rrd" in view.stdout


def test_results_on_an_empty_directory_is_one_line(tmp_path):
    out = egbench("results", tmp_path)
    assert out.returncode == 1 and "no results store" in out.stderr and "Traceback" not in out.stderr


def test_gripper_workspace_and_show(tmp_path, rerun_cli):
    import os

    env = {**os.environ, "EGBENCH_CACHE": str(tmp_path / "cache")}
    out = egbench("gripper", "workspace", "ruth", "--rows", "64", "--out", tmp_path / "w.npz", env=env)
    assert out.returncode == 0, out.stderr
    assert (
        "ruth: 64 rows × 3 fingertips (kinematic, seed 0)" in out.stdout and "S is 64×9 (rows × 3·fingers" in out.stdout
    )
    assert (tmp_path / "w.npz").is_file()
    rrd = tmp_path / "ruth.rrd"
    show = egbench("gripper", "show", "ruth", "--rrd", rrd, "--rows", "64", env=env)
    assert show.returncode == 0, show.stderr
    assert "3 fingers, 3 actuators, 10 joints (2 passive), 1 closed loops" in show.stdout
    assert "fingers (finger order = contact order)" in show.stdout and "joints" in show.stdout
    finger_rows = [line for line in show.stdout.splitlines() if line.startswith("│ 0 ") or line.startswith("│ 2 ")]
    assert len(finger_rows) == 2, show.stdout
    assert show.stdout.count("passive (closed loop)") == 2 and "actuator tendon" in show.stdout
    verify = subprocess.run([rerun_cli, "rrd", "verify", str(rrd)], capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr


def test_unknown_gripper_is_one_line():
    out = egbench("gripper", "show", "rooth")
    assert out.returncode == 2 and "unknown gripper 'rooth'" in out.stderr and "Did you mean 'ruth'?" in out.stderr


def test_a_corrupt_store_is_one_line(tmp_path):
    (tmp_path / "results.sqlite").write_bytes(b"not a database at all" * 100)
    out = egbench("results", tmp_path)
    assert out.returncode == 1 and "not a readable egbench results store" in out.stderr
    assert "Traceback" not in out.stderr


@pytest.mark.sapien
def test_sapien_without_a_render_device_says_so_in_one_line_with_the_fix(tmp_path):
    import os

    objects = [{"name": "primitives", "count": 1}]
    suite = write_suite(tmp_path / "s.yaml", simulators=["sapien"], object_sets=objects, trials_per_object=1)
    env = {**os.environ, "VK_ICD_FILENAMES": str(tmp_path / "no_vulkan_driver.json")}
    out = egbench("run", suite, "--out", tmp_path / "out", "--no-record", "--workers", "1", env=env)
    assert out.returncode == 1, out.stdout + out.stderr
    assert "Traceback" not in out.stdout + out.stderr
    assert out.stdout.count("sapien: no render device") == 1
    assert "mesa-vulkan-drivers" in out.stdout and "scripts/install.sh" in out.stdout


def _store_with_rows(directory, count=300):
    """A real results store holding ``count`` stored (not run) trials of a real suite's expansion."""
    from egbench.config.suite import expand, load_suite
    from egbench.registry import Registry
    from egbench.results.store import ResultStore
    from egbench.trial.types import TrialResult

    directory.mkdir(parents=True, exist_ok=True)
    suite = write_suite(directory / "s.yaml", object_sets=[{"name": "primitives", "count": 10}], trials_per_object=30)
    store = ResultStore(directory)
    for spec in expand(load_suite(suite), Registry.default())[:count]:
        details = {"detail": "x" * 400}
        store.add(TrialResult(spec.trial_id, spec, False, "no_contact", None, None, None, {}, None, {}, details))
    store.close()
    return directory / "results.sqlite"


def _one_line_error(out, *needles):
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 1 and len(lines) == 1 and "Traceback" not in out.stderr, out.stderr
    assert all(n in lines[0] for n in needles), lines[0]


@pytest.mark.parametrize("command", ["results", "compare", "view"])
def test_read_only_commands_refuse_what_is_not_a_store_and_change_nothing(tmp_path, command):
    import hashlib
    import sqlite3

    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "results.sqlite").write_bytes(b"")
    _one_line_error(egbench(command, empty), f"{empty}/results.sqlite: an empty file, not an egbench results store")
    assert (empty / "results.sqlite").stat().st_size == 0
    other = tmp_path / "other"
    other.mkdir()
    with sqlite3.connect(other / "results.sqlite") as db:
        db.execute("CREATE TABLE notes (text TEXT)")
    before = hashlib.sha256((other / "results.sqlite").read_bytes()).hexdigest()
    _one_line_error(egbench(command, other), f"{other}/results.sqlite: not an egbench results store", "notes")
    assert hashlib.sha256((other / "results.sqlite").read_bytes()).hexdigest() == before
    with sqlite3.connect(other / "results.sqlite") as db:
        assert [r[0] for r in db.execute("SELECT name FROM sqlite_master")] == ["notes"]


def test_a_store_with_damaged_pages_is_one_line_for_every_command(tmp_path):
    path = _store_with_rows(tmp_path / "damaged")
    data = bytearray(path.read_bytes())
    assert len(data) > 40 * 4096
    data[8 * 4096 : 30 * 4096] = b"\xa5" * (22 * 4096)  # pages in the middle of the trials table
    path.write_bytes(bytes(data))
    for command in ("results", "compare", "view"):
        _one_line_error(egbench(command, path.parent), str(path))
    run = egbench("run", path.parent / "s.yaml", "--out", path.parent, "--no-record", "--limit", "1")
    _one_line_error(run, str(path))


def test_results_reads_a_store_without_writing_to_it(tmp_path):
    import hashlib

    path = _store_with_rows(tmp_path / "store", count=5)
    before = hashlib.sha256(path.read_bytes()).hexdigest()
    out = egbench("results", path.parent, "--markdown")
    assert out.returncode == 0, out.stderr
    assert "| mujoco | parallel_jaw | floating | random | analytic | 5 |" in out.stdout
    assert hashlib.sha256(path.read_bytes()).hexdigest() == before


def test_run_refuses_another_programs_database_and_an_output_path_it_cannot_create(tmp_path):
    import sqlite3

    suite = write_suite(tmp_path / "s.yaml")
    other = tmp_path / "other"
    other.mkdir()
    with sqlite3.connect(other / "results.sqlite") as db:
        db.execute("CREATE TABLE notes (text TEXT)")
    _one_line_error(egbench("run", suite, "--out", other, "--no-record"), "not an egbench results store", "notes")
    with sqlite3.connect(other / "results.sqlite") as db:
        assert [r[0] for r in db.execute("SELECT name FROM sqlite_master")] == ["notes"]
    _one_line_error(egbench("run", suite, "--out", suite / "out"), f"{suite}/out: cannot create the output directory")


def test_a_suite_that_is_not_utf8_is_one_line_with_its_line(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes("name: test\nseed: 1\n# Grüße\n".encode("latin-1"))
    out = egbench("validate", path)
    assert out.returncode == 2 and out.stderr.strip() == (
        f"egbench: error: {path}:3: not UTF-8 text (byte 0xfc); save the file as UTF-8"
    )


@pytest.mark.mujoco
def test_results_and_compare_never_add_up_trials_of_different_configurations(tmp_path):
    out = tmp_path / "out"
    objects = [{"name": "primitives", "count": 1}]
    first = write_suite(tmp_path / "a.yaml", object_sets=objects, trials_per_object=1, overrides={"hold_s": 1.0})
    assert egbench("run", first, "--out", out, "--no-record").returncode == 0
    simulators = [
        {"name": "mujoco", "options": {"timestep": 0.002}},
        {"name": "mujoco", "options": {"timestep": 0.001}},
    ]
    second = write_suite(
        tmp_path / "b.yaml", object_sets=objects, trials_per_object=1, overrides={"hold_s": 0.5}, simulators=simulators
    )
    run = egbench("run", second, "--out", out, "--no-record")
    assert run.returncode == 0, run.stderr
    # By default: the last run's two configurations only, each on its own row, the first run's trial left out.
    last = egbench("results", out, "--markdown")
    assert last.returncode == 0, last.stderr
    rows = [line for line in last.stdout.splitlines() if line.startswith("| mujoco")]
    assert len(rows) == 2 and all("| 1 |" in row for row in rows), last.stdout
    assert "differ in simulator.timestep (0.001, 0.002)" in last.stdout
    assert "1 stored trials of configurations the last run did not have are not shown" in last.stdout
    every = egbench("results", out, "--markdown", "--all")
    rows = [line for line in every.stdout.splitlines() if line.startswith("| mujoco")]
    assert len(rows) == 3 and "| config |" in every.stdout
    assert "in 3 configurations" in every.stdout and "protocol.hold_s (0.5, 1.0)" in every.stdout
    compare = egbench("compare", out, "--markdown", "--all")
    assert compare.returncode == 0, compare.stderr
    header = next(line for line in compare.stdout.splitlines() if line.startswith("| gripper"))
    assert header.count("mujoco@") == 2 and "| config |" in header  # two option sets: two columns, not one
    assert "protocol.hold_s (0.5, 1.0)" in compare.stdout


def test_errors_are_their_own_column_and_results_and_compare_count_the_same_trials(tmp_path):
    from egbench.results.compare import compare_backends, to_markdown
    from egbench.results.report import summarise
    from egbench.results.report import to_markdown as results_markdown
    from egbench.results.store import ResultStore
    from egbench.trial.types import TrialResult

    path = _store_with_rows(tmp_path / "store", count=4)
    store = ResultStore(path.parent)
    rows = list(store.rows())
    spec = store.spec(rows[0]["trial_id"])
    store.add(TrialResult(spec.trial_id, spec, False, "error:crashed", None, None, None, {}, None, {}, {}))
    spec = store.spec(rows[1]["trial_id"])
    store.add(TrialResult(spec.trial_id, spec, True, None, 0.5, 1.0, 1.0, {}, None, {}, {}))
    rows = list(store.rows())
    store.close()
    (summary,) = summarise(rows)
    assert (summary.trials, summary.successes, summary.errors) == (3, 1, {"error:crashed": 1})
    assert "| 3 | 33.3% |" in results_markdown([summary]) and "| crashed 1 |" in results_markdown([summary])
    comparison = compare_backends(rows)
    assert comparison.success[(*summary.key[1:], next(iter(comparison.configs)))]["mujoco"] == (1, 3)
    assert comparison.errors == {"mujoco": 1} and "| errors |  |  |  | 1 |" in to_markdown(comparison)


def _two_variant_store(directory, protocols=("efficientgrasp-v2",), seed=7):
    """A store of two ``random`` variants (``top_k`` 20 and 5) on the same 20 trials (10 primitives × 2), stored, not
    run: of the 20 pairs, 10 only the first variant lifted, 1 only the second and 2 both. → (directory, the
    variants' column names by top_k)."""
    from egbench.config.suite import expand, load_suite
    from egbench.registry import Registry
    from egbench.results.store import ResultStore
    from egbench.trial.types import TrialResult

    directory.mkdir(parents=True, exist_ok=True)
    generators = [{"name": "random", "options": {"top_k": 20}}, {"name": "random", "options": {"top_k": 5}}]
    suite = write_suite(
        directory / "s.yaml",
        name=f"pairs{seed}",
        seed=seed,
        object_sets=[{"name": "primitives", "count": 10}],
        generators=generators,
        output="out",
        protocol=list(protocols) if len(protocols) > 1 else protocols[0],
    )
    specs = expand(load_suite(suite), Registry.default())
    trials = sorted({(spec.object_name, spec.trial_index) for spec in specs})
    assert len(specs) == 40 * len(protocols) and len(trials) == 20
    store = ResultStore(directory / "out")
    for spec in specs:
        k = trials.index((spec.object_name, spec.trial_index))
        lifted = k < 12 if spec.plugin_options["generator"]["top_k"] == 20 else k in (0, 1, 12)
        failure = None if lifted else "slipped"
        store.add(TrialResult(spec.trial_id, spec, lifted, failure, None, None, None, {}, None, {}, {}))
    store.close()
    return directory / "out"


def _compare_lines(*dirs):
    out = egbench("compare", *dirs, "--by", "generator", "--markdown")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    columns = {line.split(":")[0]: line for line in lines if line.startswith("random@")}
    (first,) = (name for name, line in columns.items() if line.endswith(": top_k=20"))
    (second,) = (name for name, line in columns.items() if line.endswith(": top_k=5"))
    header = next(line for line in lines if line.startswith("| simulator | gripper | arm | ik_solver |"))
    return lines, first, second, [c.strip() for c in header.strip("|").split("|")]


@pytest.mark.parametrize("protocols", [["efficientgrasp-v2"], ["efficientgrasp-v2", "dro-force-v1"]])
def test_compare_by_generator_pairs_the_same_trials_of_two_generator_variants_and_tests_their_difference(
    tmp_path, protocols
):
    """Two variants of one generator (their options differ), the same 20 trials each: the columns are the variants,
    each trial of one paired with the same trial (object, index, gripper) of the other; of the 11 pairs that ended
    differently, 10 only the first lifted and 1 only the second: McNemar's exact p = 2 · 12/2048. Under a list of
    protocols (one plan judged by each: pairs of two protocols are not independent) the rows are named by protocol
    and each protocol's pairs are tested apart."""
    lines, first, second, names = _compare_lines(_two_variant_store(tmp_path, tuple(protocols)))
    cells = {first: "60% (12/20)", second: "15% (3/20)"}
    split = len(protocols) > 1
    assert ("protocol" in names) == split and (not split or names[4] == "protocol")
    assert "config" not in names
    order = names[5:] if split else names[4:]
    assert sorted(order) == sorted(cells)
    for protocol in protocols:
        named = f" {protocol} |" if split else ""
        row = f"| mujoco | parallel_jaw | floating | analytic |{named} {cells[order[0]]} | {cells[order[1]]} |"
        assert row in lines, (row, lines)
        only = (10, 1) if order[0] == first else (1, 10)
        pair = f"| {order[0]} | {order[1]} |{named} 20 | 45% | {only[0]} | {only[1]} | 0.012 |"
        assert pair in lines, (pair, lines)


def test_compare_pools_runs_of_one_suite_at_two_seeds_and_refuses_the_same_run_twice(tmp_path):
    """Two runs of the same two variants at two seeds: their trials are pooled (each paired within its run, one
    success row for both), 40 pairs, 20 only the first variant lifted and 2 only the second: p = 2 · 254/2^22. The
    same run given twice is refused in one line, not counted twice."""
    from egbench.results.compare import mcnemar_p

    a = _two_variant_store(tmp_path / "a", seed=7)
    b = _two_variant_store(tmp_path / "b", seed=8)
    lines, first, second, names = _compare_lines(a, b)
    order = names[4:]
    cells = {first: "60% (24/40)", second: "15% (6/40)"}
    assert f"| mujoco | parallel_jaw | floating | analytic | {cells[order[0]]} | {cells[order[1]]} |" in lines
    only = (20, 2) if order[0] == first else (2, 20)
    assert f"{mcnemar_p(*only):.2g}" == "0.00012"
    assert f"| {order[0]} | {order[1]} | 40 | 45% | {only[0]} | {only[1]} | 0.00012 |" in lines, lines
    out = egbench("compare", a, a, "--by", "generator")
    _one_line_error(out, f"{a}: trial ", f"is stored in {a} too")


@pytest.mark.parametrize("command", ["validate", "run"])
def test_a_nan_urdf_is_refused_before_any_engine_loads_it(tmp_path, command):
    import shutil

    folder = tmp_path / "nan_jaw"
    shutil.copytree(REPO / "grippers" / "parallel_jaw", folder)
    urdf = folder / "parallel_jaw.urdf"
    urdf.write_text(urdf.read_text().replace('<origin xyz="0 0.05 0.03"/>', '<origin xyz="0 nan 0.03"/>', 1))
    suite = write_suite(tmp_path / "s.yaml", grippers=[{"name": "parallel_jaw", "path": "nan_jaw"}], output="out")
    out = egbench(command, suite, cwd=tmp_path)
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 2 and len(lines) == 1 and "Traceback" not in out.stderr
    assert f"{urdf}:12 <origin> xyz: must be finite" in lines[0] and "grippers.0.path" in lines[0]
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists() and not (tmp_path / "out").exists()


@pytest.mark.mujoco
def test_a_recording_that_cannot_be_written_is_named_in_the_run_and_counted_by_results(tmp_path):
    """The trial's outcome stands; its missing recording is a warning naming the trial, a line after the table and
    a count in `egbench results` (before, only the stored details said so)."""
    suite = write_suite(tmp_path / "s.yaml", object_sets=[{"name": "primitives", "count": 1}])
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    (out_dir / "recordings").write_text("a file where the recordings folder goes")
    run = egbench("run", suite, "--out", out_dir)
    assert run.returncode == 0, run.stderr
    warnings = [line for line in run.stdout.splitlines() if line.startswith("warning: trial ")]
    assert len(warnings) == 2 and all("no recording:" in line for line in warnings), run.stdout
    assert "2 trials have no recording (writing it failed; their outcomes are stored): first " in run.stdout
    results = egbench("results", out_dir)
    assert results.returncode == 0
    assert "2 trials have no recording" in results.stdout


@contextlib.contextmanager
def _read_only(*paths):
    """Files and folders nobody may write, root included: chattr +i as root (modes do not bind root), else chmod."""
    import os
    import shutil as sh

    root = os.geteuid() == 0
    if root and not sh.which("chattr"):
        pytest.skip("running as root without chattr: cannot make a file read-only for this process")
    modes = {p: p.stat().st_mode for p in paths}
    for p in paths:
        if root:
            if subprocess.run(["chattr", "+i", str(p)], capture_output=True).returncode:
                pytest.skip(f"chattr +i is not supported for {p}")
        else:
            p.chmod(0o555 if p.is_dir() else 0o444)
    try:
        yield
    finally:
        for p in reversed(paths):
            if root:
                subprocess.run(["chattr", "-i", str(p)], capture_output=True)
            p.chmod(modes[p])


def test_a_read_only_store_is_read_by_results_and_refused_by_run_in_one_line(tmp_path):
    """Defects 4-5: `results` reads a store it may not write (file and folder read-only); `run`, which must write,
    says so in one line instead of a traceback."""
    path = _store_with_rows(tmp_path / "store", count=3)
    with _read_only(path, path.parent):
        out = egbench("results", path.parent, "--markdown")
        assert out.returncode == 0, out.stderr
        assert "| mujoco | parallel_jaw | floating | random | analytic | 3 |" in out.stdout
        run = egbench("run", path.parent / "s.yaml", "--out", path.parent, "--no-record")
        lines = run.stderr.strip().splitlines()
        assert run.returncode != 0 and len(lines) == 1 and "Traceback" not in run.stderr, run.stderr
        assert str(path.parent) in lines[0], lines[0]
