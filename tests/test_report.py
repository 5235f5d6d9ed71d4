"""``egbench report``: Table III tables recounted from a real store, the plots written, the interval function, the
one-line errors."""

import csv
import math
import sqlite3
import subprocess
import sys

import pytest
from conftest import REPO, egbench_command, write_suite

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def egbench(*args, cwd=REPO):
    return subprocess.run(egbench_command(*args), capture_output=True, text=True, cwd=cwd, timeout=900)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A real run: 2 grippers × 2 primitives, random contacts + analytic IK, in MuJoCo under efficientgrasp-v1, then
    into the same store in MuJoCo and PyBullet under efficientgrasp-v2, with recordings."""
    tmp = tmp_path_factory.mktemp("report")
    out = tmp / "run"
    fields = dict(
        grippers=["parallel_jaw", "barrett_bh8_280"],
        object_sets=[{"name": "primitives", "count": 2}],
        trials_per_object=1,
    )
    for protocol, simulators in (("efficientgrasp-v1", ["mujoco"]), ("efficientgrasp-v2", ["mujoco", "pybullet"])):
        suite = write_suite(tmp / f"{protocol}.yaml", protocol=protocol, simulators=simulators, **fields)
        done = egbench("run", suite, "--out", out, "--workers", "1")
        assert done.returncode == 0, done.stderr
    return out


def store_rows(run_dir):
    db = sqlite3.connect(f"file:{run_dir / 'results.sqlite'}?mode=ro", uri=True)
    db.row_factory = sqlite3.Row
    rows = [dict(r) for r in db.execute("SELECT * FROM trials")]
    db.close()
    return rows


@pytest.mark.mujoco
@pytest.mark.pybullet
def test_tables_match_the_store(run_dir, tmp_path):
    import json

    report = tmp_path / "report"
    done = egbench("report", run_dir, "--out", report, "--all")
    assert done.returncode == 0, done.stderr
    with (report / "table3.csv").open() as f:
        table = list(csv.DictReader(f))
    rows = store_rows(run_dir)
    assert len(rows) == 12
    expected = {}
    for r in rows:
        protocol = json.loads(r["spec_json"])["protocol"]["name"]
        key = (protocol, r["simulator"], r["ik_solver"], r["gripper"], r["arm"], r["generator"])
        expected.setdefault(key, []).append(r)
    got = {(t["protocol"], t["simulator"], t["ik_solver"], t["gripper"], t["arm"], t["generator"]): t for t in table}
    pooled = {key: t for key, t in got.items() if key[1] == "all backends"}
    got = {key: t for key, t in got.items() if key[1] != "all backends"}
    assert set(got) == set(expected)  # two protocols: their trials never add up
    # The pooled table adds up the backends of one protocol: v2 ran two, v1 one (nothing to pool).
    assert {key[0] for key in pooled} == {"efficientgrasp-v2"} and len(pooled) == 2
    for key, t in pooled.items():
        backends = [got[(key[0], sim, *key[2:])] for sim in ("mujoco", "pybullet")]
        for column in ("trials", "successes", "executed", "force_closure_executed"):
            assert int(t[column]) == sum(int(b[column]) for b in backends)
    for key, rs in expected.items():
        t = got[key]
        done_rows = [r for r in rs if not (r["failure"] or "").startswith("error:")]
        executed = [r["gqs"] for r in done_rows if r["gqs"] is not None]
        assert int(t["trials"]) == len(done_rows)
        assert int(t["successes"]) == sum(r["success"] for r in done_rows)
        assert int(t["executed"]) == len(executed)
        assert int(t["force_closure_executed"]) == sum(g >= 0.75 for g in executed)
        if executed:
            assert float(t["mean_gqs_executed"]) == pytest.approx(sum(executed) / len(executed), rel=1e-5)
        else:
            assert t["mean_gqs_executed"] == ""
        low, high = float(t["ci_low"]), float(t["ci_high"])
        assert low <= float(t["success_rate"]) <= high
    with (report / "failures.csv").open() as f:
        outcomes = list(csv.DictReader(f))
    assert sum(int(o["count"]) for o in outcomes) == len(rows)

    index = (report / "index.md").read_text()
    for protocol in ("efficientgrasp-v1", "efficientgrasp-v2"):
        assert f"### mujoco · IK analytic · protocol {protocol}" in index
    # The recordings are linked relative to the report folder and resolve to the run's files.
    links = [
        link.split(")")[0]
        for line in index.splitlines()
        if line.startswith(("- mujoco", "- pybullet"))
        for link in line.split("](")[1:]
    ]
    assert len(links) == 12 and all((report / link).is_file() for link in links)

    # Without --all only the configurations last run (efficientgrasp-v2) are reported.
    last = tmp_path / "last"
    assert egbench("report", run_dir, "--out", last).returncode == 0
    with (last / "table3.csv").open() as f:
        assert {t["protocol"] for t in csv.DictReader(f)} == {"efficientgrasp-v2"}


@pytest.mark.mujoco
@pytest.mark.pybullet
def test_plots_are_written_and_not_empty(run_dir, tmp_path):
    import matplotlib.image

    report = tmp_path / "report"
    checkpoints = REPO / "plugins" / "egbench_efficientgrasp" / "checkpoints"
    done = egbench("report", run_dir, "--out", report, "--training", checkpoints, "--training", f"u={checkpoints}")
    assert done.returncode == 0, done.stderr
    for name in ("success", "gqs", "failures", "ik_error", "pssn_accuracy"):
        path = report / f"{name}.png"
        data = path.read_bytes()
        assert data.startswith(PNG_SIGNATURE) and len(data) > 5000, name
        image = matplotlib.image.imread(path)
        assert image.shape[0] > 100 and image.shape[1] > 100
        assert image[..., :3].std() > 0.01, f"{name}.png is blank"  # something is drawn
        assert f"![{name}]({name}.png)" in (report / "index.md").read_text()


def test_binomial_interval_on_known_values():
    from egbench.results.paper import binomial_ci

    # Wilson score interval, z = 1.96: 8/10 → (0.4902, 0.9433); 0/10 → (0, 0.2775); 10/10 → (0.7225, 1).
    assert binomial_ci(8, 10) == pytest.approx((0.49016, 0.94332), abs=1e-4)
    assert binomial_ci(0, 10) == pytest.approx((0.0, 0.27753), abs=1e-4)
    assert binomial_ci(10, 10) == pytest.approx((0.72247, 1.0), abs=1e-4)
    assert all(math.isnan(x) for x in binomial_ci(0, 0))


def test_missing_empty_and_foreign_stores_are_one_line(tmp_path):
    missing = egbench("report", tmp_path / "nope")
    assert missing.returncode == 1 and "no results store" in missing.stderr
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "results.sqlite").write_bytes(b"")
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    db = sqlite3.connect(foreign / "results.sqlite")
    db.execute("CREATE TABLE songs (title TEXT)")
    db.commit()
    db.close()
    no_trials = tmp_path / "no_trials"
    from egbench.results.store import ResultStore

    ResultStore(no_trials).close()
    for directory, text in (
        (empty, "an empty file"),
        (foreign, "not an egbench results store"),
        (no_trials, "holds no trials"),
    ):
        out = egbench("report", directory)
        lines = out.stderr.strip().splitlines()
        assert out.returncode == 1 and len(lines) == 1 and text in lines[0], out.stderr
        assert not (directory / "report").exists()


def test_matplotlib_is_imported_only_by_the_command():
    code = (
        "import sys, egbench, egbench.cli, egbench.results.paper, egbench.results.plots\n"
        "print(','.join(m for m in ('matplotlib', 'scipy.stats') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == ""
