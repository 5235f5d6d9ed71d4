"""Resume against changed plugins (issue 19): a stored trial keeps the distribution, version and source hash of the
plugins that made it; `egbench run` names the plugins that changed and runs their trials again; `--fresh` moves the
old store aside; the report counts rows made by other plugin code."""

from __future__ import annotations

import json
import os
import sqlite3
import subprocess
from pathlib import Path

import pytest
from conftest import EGBENCH_CLI, write_suite
from test_plugin_outputs import write_distribution

pytestmark = pytest.mark.mujoco

GENERATOR = """
from egbench_random.generator import RandomConfig, RandomContactGenerator


class MyGenerator(RandomContactGenerator):
    Config = RandomConfig
"""


def _run(site: Path, *args: str) -> str:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}
    cmd = [*EGBENCH_CLI, *args]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def _rows(out: Path) -> list[tuple[str, dict]]:
    with sqlite3.connect(out / "results.sqlite") as db:
        return [(tid, json.loads(p)["plugins"]) for tid, p in db.execute("SELECT trial_id, payload_json FROM trials")]


def test_a_changed_plugin_version_or_source_reruns_its_trials_and_fresh_moves_the_store_aside(tmp_path):
    site = tmp_path / "site"
    (site / "mygen").mkdir(parents=True)
    (site / "mygen" / "__init__.py").write_text(GENERATOR)
    eps = {"egbench.contact_generators": {"mygen": "mygen:MyGenerator"}}
    write_distribution(site, "egbench-mygen", "0.1.0", eps)
    suite = write_suite(
        tmp_path / "s.yaml",
        generators=[{"name": "mygen", "options": {"candidates": 2048}}],
        object_sets=[{"name": "primitives", "count": 1}],
        trials_per_object=1,
        overrides={"hold_s": 0.3},
    )
    out = tmp_path / "out"
    run = ["run", str(suite), "--out", str(out), "--no-record"]
    assert "ran 1 new trials" in _run(site, *run)
    ((tid, plugins),) = _rows(out)
    assert plugins["generator"]["version"] == "0.1.0" and plugins["generator"]["distribution"] == "egbench-mygen"
    assert plugins["simulator"]["name"] == "mujoco" and len(plugins["generator"]["source"]) == 12
    assert "ran 0 new trials" in _run(site, *run)

    (site / "egbench_mygen-0.1.0.dist-info").rename(site / "egbench_mygen-0.2.0.dist-info")
    info = site / "egbench_mygen-0.2.0.dist-info" / "METADATA"
    info.write_text(info.read_text().replace("0.1.0", "0.2.0"))
    printed = _run(site, *run)
    assert "1 finished trials run again: their plugins changed since they were stored" in printed
    assert "contact generator 'mygen': egbench-mygen 0.1.0 → 0.2.0 (1 trials)" in printed, printed
    assert "ran 1 new trials" in printed
    ((again, plugins),) = _rows(out)
    assert again == tid and plugins["generator"]["version"] == "0.2.0"  # the row replaced, under the same id
    with sqlite3.connect(out / "results.sqlite") as db:
        (meta,) = db.execute("SELECT value FROM meta WHERE key = 'plugin_fingerprints'").fetchone()
    assert json.loads(meta)["generator:mygen"]["version"] == "0.2.0"

    (site / "mygen" / "helper.py").write_text("SCALE = 2\n")  # any module of the plugin's package counts
    printed = _run(site, *run)
    assert "contact generator 'mygen': source changed (egbench-mygen 0.2.0) (1 trials)" in printed
    assert "ran 1 new trials" in printed

    printed = _run(site, *run, "--fresh")
    moved = [p for p in tmp_path.iterdir() if p.name.startswith("out.old-")]
    assert len(moved) == 1 and (moved[0] / "results.sqlite").is_file()
    assert f"--fresh: moved the previous results to {moved[0]}" in printed and "ran 1 new trials" in printed


def test_the_report_counts_rows_made_by_other_plugin_code(tmp_path):
    from egbench.results.report import META_PLUGIN_FINGERPRINTS, other_plugin_code

    fp = {"name": "random", "distribution": "egbench", "version": "0.1.0", "source": "abc"}
    rows = [
        {"payload_json": json.dumps({"plugins": {"generator": fp}})},
        {"payload_json": json.dumps({"plugins": {"generator": {**fp, "source": "def"}}})},
        {"payload_json": json.dumps({})},  # stored before fingerprints: not counted
    ]
    assert other_plugin_code(rows, {META_PLUGIN_FINGERPRINTS: {"generator:random": fp}}) == 1


def test_a_changed_plugin_default_is_a_new_configuration_never_mixed_into_the_old_row(tmp_path):
    site = tmp_path / "site"
    (site / "mygen").mkdir(parents=True)
    source = (
        GENERATOR
        + """

from pydantic import BaseModel, ConfigDict, Field


class DefaultsConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    candidates: int = Field(2048, ge=1)


class WithDefaults(RandomContactGenerator):
    Config = DefaultsConfig

    def __init__(self, config=None):
        super().__init__(RandomConfig(candidates=(config or DefaultsConfig()).candidates))
"""
    )
    (site / "mygen" / "__init__.py").write_text(source)
    write_distribution(site, "egbench-mygen", "0.1.0", {"egbench.contact_generators": {"mygen": "mygen:WithDefaults"}})
    suite = write_suite(
        tmp_path / "s.yaml",
        generators=["mygen"],
        object_sets=[{"name": "primitives", "count": 1}],
        trials_per_object=1,
        overrides={"hold_s": 0.3},
    )
    out = tmp_path / "out"
    run = ["run", str(suite), "--out", str(out), "--no-record"]
    _run(site, *run)
    (site / "mygen" / "__init__.py").write_text(source.replace("Field(2048", "Field(1024"))
    printed = _run(site, *run)
    assert "ran 1 new trials" in printed  # a new id: the resolved default is in the trial's options
    assert len(_rows(out)) == 2
    report = _run(site, "results", str(out))
    assert "1 stored trials of configurations the last run did not have are not shown" in report
    rows = [line for line in report.splitlines() if "│ mygen " in line]
    assert len(rows) == 1 and "│      1 │" in rows[0], report
