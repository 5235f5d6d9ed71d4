"""Trial recordings as the rerun viewer reads them: each .rrd is read back (``rerun.chunk.RrdReader``) and checked for
what makes it readable at a glance. One small MuJoCo suite gives an executed trial (the Barrett hand slips off a box)
and one that executed nothing (its IK cannot reach the contacts)."""

from __future__ import annotations

import dataclasses
import itertools
import json
import os
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from conftest import EGBENCH_CLI, REPO, write_suite

from egbench.results.recording.browse import RecordingFilter
from egbench.results.recording.story import application_id

pytestmark = pytest.mark.mujoco

SUITE = "recordings"
PHASES = {"settle", "pregrasp", "approach", "close", "squeeze", "lift", "hold", "not executed"}


@dataclasses.dataclass
class Rrd:
    """A recording read back: per entity, its chunks' columns (static or on ``sim_time``), plus its identity."""

    path: Path
    application_id: str
    recording_id: str
    entities: dict[str, list[dict]]
    blueprint: dict[str, dict]

    def static(self, entity: str, column: str) -> list:
        """The instances of a static component (the last logged)."""
        rows = [c[column] for c in self.entities[entity] if c["static"] and column in c]
        assert rows, f"{entity} has no static {column}"
        return rows[-1][-1]

    def timed(self, entity: str, column: str, timeline: str = "sim_time") -> list[tuple[float, list]]:
        """(time, instances) of every row that has ``column``, in time order (seconds for ``sim_time``)."""
        scale = 1e-9 if timeline == "sim_time" else 1
        out = []
        for c in self.entities.get(entity, []):
            if not c["static"] and column in c:
                out += [(t * scale, v) for t, v in zip(c[timeline], c[column], strict=True) if v is not None]
        return sorted(out, key=lambda tv: tv[0])

    def properties(self, name: str) -> dict:
        (chunk,) = self.entities[f"/__properties/{name}"]
        return {
            k: v[-1][0] if isinstance(v[-1], list) and len(v[-1]) == 1 else v[-1]
            for k, v in chunk.items()
            if k != "static"
        }

    @property
    def name(self) -> str:
        return next(c["RecordingInfo:name"][-1][0] for c in self.entities["/__properties"] if "RecordingInfo:name" in c)


def read_rrd(path: Path) -> Rrd:
    from rerun.chunk import RrdReader

    def columns(chunk) -> dict:
        batch = chunk.to_record_batch()
        out = {"static": chunk.is_static}
        for name in batch.schema.names:
            if name.startswith("rerun.controls") or name == "log_time":
                continue
            column = batch.column(name)
            out[name] = column.cast("int64").to_pylist() if name in chunk.timeline_names else column.to_pylist()
        return out

    reader = RrdReader(path)
    (store,) = reader.recordings()
    entities: dict[str, list[dict]] = {}
    for chunk in reader.stream().to_chunks():
        entities.setdefault(chunk.entity_path, []).append(columns(chunk))
    blueprint: dict[str, dict] = {}
    for entry in reader.blueprints():
        assert entry.application_id == store.application_id
        for chunk in reader.stream(store=entry).to_chunks():
            blueprint.setdefault(chunk.entity_path, {}).update(columns(chunk))
    return Rrd(path, store.application_id, store.recording_id, entities, blueprint)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """The suite run with recordings: (output directory, {trial_id: store row}, {trial_id: Rrd})."""
    from egbench.config.suite import load_suite
    from egbench.registry import Registry
    from egbench.results.runner import run_suite
    from egbench.results.store import ResultStore

    tmp = tmp_path_factory.mktemp("recordings")
    suite = write_suite(
        tmp / "s.yaml",
        name=SUITE,
        grippers=["barrett_bh8_280"],
        object_sets=[{"name": "primitives", "count": 1}],
        workers=1,
    )
    out = tmp / "out"
    run_suite(load_suite(suite), out, Registry.default(), record=True)
    store = ResultStore(out, create=False)
    rows = {r["trial_id"]: r for r in store.rows()}
    store.close()
    assert all(r["recording"] for r in rows.values()), rows
    return out, rows, {t: read_rrd(out / r["recording"]) for t, r in rows.items()}


def _executed(run) -> tuple[dict, Rrd]:
    _, rows, rrds = run
    for t, rrd in rrds.items():
        if "/world/fingertips/achieved" in rrd.entities:
            return rows[t], rrd
    pytest.fail(f"the suite no longer gives an executed trial: {[r['failure'] for r in rows.values()]}")


def _unexecuted(run) -> tuple[dict, Rrd]:
    _, rows, rrds = run
    for t, rrd in rrds.items():
        if rows[t]["failure"] == "ik_unreachable":
            return rows[t], rrd
    pytest.fail(f"the suite no longer gives an ik_unreachable trial: {[r['failure'] for r in rows.values()]}")


def test_every_recording_passes_rerun_rrd_verify(run, rerun_cli):
    out, rows, _ = run
    paths = [str(out / r["recording"]) for r in rows.values()]
    verify = subprocess.run([rerun_cli, "rrd", "verify", *paths], capture_output=True, text=True, timeout=120)
    assert verify.returncode == 0, verify.stderr


def test_a_suites_recordings_share_an_application_id_and_are_named_by_their_outcome(run):
    _, rows, rrds = run
    assert {rrd.application_id for rrd in rrds.values()} == {application_id(SUITE)} == {"egbench-recordings"}
    for trial_id, rrd in rrds.items():
        assert rrd.recording_id == trial_id
        row = rows[trial_id]
        assert rrd.name.startswith(f"{row['failure'] or 'success'} · {row['object_name']} #{row['trial_index']}")


def test_application_ids_keep_to_the_characters_rerun_accepts():
    assert application_id("quick.start/v2 run") == "egbench-quick_start_v2_run"


def test_properties_hold_the_stored_result(run):
    _, rows, rrds = run
    for trial_id, rrd in rrds.items():
        row = rows[trial_id]
        payload = json.loads(row["payload_json"])
        trial, result = rrd.properties("trial"), rrd.properties("result")
        for key in ("trial_id", "simulator", "gripper", "arm", "generator", "ik_solver", "object_set", "seed"):
            assert trial[key] == row[key], key
        assert trial["object"] == row["object_name"] and trial["suite"] == SUITE
        assert result["outcome"] == (row["failure"] or "success") and result["success"] == bool(row["success"])
        for key in ("gqs", "ik_error_mm", "ik_residual_mm"):
            assert result.get(key) == pytest.approx(payload[key]), key
        details = payload["details"]
        assert result["ik_residual_per_finger_mm"] == pytest.approx(details["residual_per_finger_mm"])
        assert result.get("object_lift_m") == pytest.approx(details.get("object_lift_m"))
        assert result["detail"]  # the sentence the summary panel opens with


def test_the_summary_panel_opens_with_the_outcome_and_its_reason(run):
    _, rows, rrds = run
    for trial_id, rrd in rrds.items():
        row = rows[trial_id]
        (text,) = rrd.static("/summary", "TextDocument:text")
        assert rrd.static("/summary", "TextDocument:media_type") == ["text/markdown"]
        outcome = row["failure"] or "success"
        assert text.startswith(f"## {'✓' if row['success'] else '✗'} {outcome}\n")
        for fact in ("GQS", "IK error per finger", "lift", "simulator", "gripper", "generator", "IK solver", "object"):
            assert f"**{fact}**" in text, fact
        assert row["trial_id"] in text and str(row["seed"]) in text and "orange f1" in text


def test_the_default_blueprint_shows_the_3d_view_first_and_largest(run):
    _, _, rrds = run
    for rrd in rrds.values():
        bp = rrd.blueprint
        views = {p: v for p, v in bp.items() if "ViewBlueprint:class_identifier" in v}
        by_origin = {v["ViewBlueprint:space_origin"][0][0]: v for v in views.values()}
        assert set(by_origin) == {"world", "summary", "timeline", "plots/lift", "plots/touching", "plots/force"}
        assert by_origin["timeline"]["ViewBlueprint:class_identifier"] == [["StateTimeline"]]
        names = [v["ViewBlueprint:display_name"][0][0] for v in views.values()]
        assert {"Object lift (mm above the table)", "Fingers touching (count)", "Normal force per finger (N)"} <= set(
            names
        )
        root = bp["/viewport"]["ViewportBlueprint:root_container"]
        assert bp["/viewport"]["ViewportBlueprint:auto_views"] == [[False]]
        (top,) = [c for p, c in bp.items() if p.startswith("/container/") and "ContainerBlueprint:col_shares" in c]
        shares = top["ContainerBlueprint:col_shares"][0]
        left = bp["/" + top["ContainerBlueprint:contents"][0][0]]
        first = "/" + left["ContainerBlueprint:contents"][0][0]
        assert root and shares[0] > shares[1] and views[first]["ViewBlueprint:class_identifier"] == [["3D"]]
        lift_axis = next(
            bp[p + "/ScalarAxis"] for p, v in views.items() if v["ViewBlueprint:space_origin"] == [["plots/lift"]]
        )
        assert lift_axis["ScalarAxis:range"] == [[[-10.0, 130.0]]]  # fixed: a 5 mm dip stays small
        assert bp["/time_panel"]["TimePanelBlueprint:timeline"] == [["sim_time"]]


def test_the_cloud_and_the_contacts_are_in_the_objects_frame(run, registry):
    from egbench.objects.selection import open_object_set

    row, rrd = _executed(run)
    asset = open_object_set(registry, "primitives", {}, 7).load(row["object_name"])
    lo, hi = asset.vertices.min(axis=0) - 0.003, asset.vertices.max(axis=0) + 0.003
    for entity, column in (
        ("/world/object/cloud", "Points3D:positions"),
        ("/world/object/fingertips/targets", "Ellipsoids3D:centers"),
    ):
        points = np.array(rrd.static(entity, column))
        assert len(points) and np.all((points >= lo) & (points <= hi)), entity  # object-local, not world (x ≈ 0.5)
    executed = np.array(rrd.static("/world/object/contacts/executed", "LineStrips3D:strips")[0])
    assert np.all((executed >= lo) & (executed <= hi))
    # The object's frame moves: its pose at t = 0 (settled) and after the lift differ.
    poses = rrd.timed("/world/object", "Transform3D:translation")
    assert poses[0][0] == 0.0 and len(poses) > 100
    assert not np.allclose(poses[0][1], poses[-1][1], atol=1e-3) or row["failure"] == "slipped"


def test_nothing_is_drawn_before_its_first_pose(run):
    for row, rrd in (_executed(run), _unexecuted(run)):
        first_object_pose = rrd.timed("/world/object", "Transform3D:translation")[0][0]
        assert first_object_pose == 0.0 and rrd.static("/world/object/mesh", "Mesh3D:vertex_positions")
        links = [e for e in rrd.entities if e.startswith("/world/gripper/") and e.count("/") == 3]
        assert links
        for link in links:
            poses = rrd.timed(link, "Transform3D:translation")
            for shape in (e for e in rrd.entities if e.startswith(link + "/")):
                assert not any(c["static"] for c in rrd.entities[shape]), shape
                drawn = [t * 1e-9 for c in rrd.entities[shape] for t in c["sim_time"]]
                assert min(drawn) >= poses[0][0], (row["failure"], shape)
        assert all("log_time" not in c for chunks in rrd.entities.values() for c in chunks)  # simulated time only


def test_the_mesh_has_vertex_normals_and_the_hand_is_see_through(run):
    _, rrd = _executed(run)
    positions = rrd.static("/world/object/mesh", "Mesh3D:vertex_positions")
    normals = np.array(rrd.static("/world/object/mesh", "Mesh3D:vertex_normals"))
    assert len(normals) == len(positions) and np.allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-3)
    box = next(e for e in rrd.entities if e.startswith("/world/gripper/palm/"))
    colour = next(c["Boxes3D:colors"][0][0] for c in rrd.entities[box] if "Boxes3D:colors" in c)
    assert colour & 0xFF < 255  # RGBA: alpha below opaque


def test_fingers_have_their_own_colours_and_labels_and_lines_to_their_targets(run):
    _, rrd = _executed(run)
    labels = rrd.static("/world/object/fingertips/targets", "Ellipsoids3D:labels")
    colours = rrd.static("/world/object/fingertips/targets", "Ellipsoids3D:colors")
    assert labels == ["f1", "f2", "f3"] and len(set(colours)) == 3
    predicted = rrd.static("/world/object/fingertips/predicted", "Points3D:labels")
    assert [p.split()[:2] for p in predicted] == [["f1", "predicted"], ["f2", "predicted"], ["f3", "predicted"]]
    errors = rrd.timed("/world/fingertips/error", "LineStrips3D:strips")
    assert errors and all(len(strips) == 3 for _, strips in errors)
    lines = rrd.timed("/world/fingertips/error", "LineStrips3D:labels")[-1][1]
    assert lines[0].startswith("f1: ") and lines[0].endswith(" mm from target")
    achieved = rrd.timed("/world/fingertips/achieved", "Points3D:positions")
    assert len(achieved) == len(errors)


def test_proposed_sets_are_faint_and_the_executed_one_is_labelled(run):
    _, rrd = _executed(run)
    proposed = rrd.static("/world/object/contacts/proposed", "LineStrips3D:colors")
    assert proposed and all(c & 0xFF < 255 for c in proposed)  # faint
    (label,) = rrd.static("/world/object/contacts/executed", "LineStrips3D:labels")
    assert re.fullmatch(r"executed #\d+ of \d+", label), label
    assert rrd.static("/world/object/contacts/executed", "LineStrips3D:show_labels") == [True]
    assert (
        rrd.static("/world/object/contacts/executed", "LineStrips3D:radii")[0]
        > rrd.static("/world/object/contacts/proposed", "LineStrips3D:radii")[0]
    )


def test_plots_have_units_and_the_success_threshold_and_phases_change_only(run):
    row, rrd = _executed(run)
    threshold = rrd.timed("/plots/lift/threshold", "Scalars:scalars")
    assert [v for _, v in threshold] == [[50.0], [50.0]] and threshold[0][0] == 0.0
    assert rrd.static("/plots/lift/threshold", "SeriesLines:names") == ["success ≥ 50 mm"]
    assert rrd.static("/plots/lift/object", "SeriesLines:names") == ["object lift (mm)"]
    lift = rrd.timed("/plots/lift/object", "Scalars:scalars")
    payload = json.loads(row["payload_json"])
    assert lift[-1][1][0] == pytest.approx(payload["details"]["object_lift_m"] * 1000, abs=1.0)
    assert rrd.static("/plots/force/f1", "SeriesLines:names") == ["f1 (N)"]
    phases = [v[0] for _, v in rrd.timed("/timeline/phase", "StateChange:state")]
    assert phases[0] == "settle" and set(phases) <= PHASES
    assert all(a != b for a, b in itertools.pairwise(phases))  # only where it changes
    assert {"approach", "close", "lift"} <= set(phases)
    outcome = {v[0] for _, v in rrd.timed("/timeline/outcome", "StateChange:state")}
    assert outcome == {row["failure"] or "success"}


def test_an_unexecuted_trial_shows_its_plan_as_a_ghost_hand(run):
    _, rrd = _unexecuted(run)
    assert "/world/fingertips/achieved" not in rrd.entities and not rrd.timed("/plots/lift/object", "Scalars:scalars")
    shapes = [e for e in rrd.entities if e.startswith("/world/gripper/") and e.count("/") == 4]
    assert shapes and all(rrd.timed(s, "Boxes3D:colors")[0][0] == 0.0 for s in shapes if "box" in s)
    lines = rrd.timed("/world/fingertips/error", "LineStrips3D:labels")
    assert lines and lines[0][1][0].startswith("f1: predicted ")
    (label,) = rrd.static("/world/object/contacts/executed", "LineStrips3D:labels")
    assert re.fullmatch(r"planned #\d+ of \d+ \(not executed\)", label), label
    assert rrd.timed("/timeline/phase", "StateChange:state")[-1][1] == ["not executed"]
    (text,) = rrd.static("/summary", "TextDocument:text")
    assert "ghost" in text and "Unreachable" in text


def test_recording_filters_match_gripper_object_failure_and_trial():
    row = {
        "trial_id": "mujoco.ruth.random.analytic.primitives-box_000.001.abc",
        "success": 0,
        "failure": "slipped",
        "gripper": "ruth",
        "simulator": "mujoco",
        "object_set": "primitives",
        "object_name": "box_000",
    }
    assert RecordingFilter(failed=True, gripper="ruth", object_name="box_*").matches(row)
    assert RecordingFilter(object_name="primitives/box_000", failure="slipped", simulator="mu*").matches(row)
    assert RecordingFilter(trial="mujoco.ruth").matches(row)
    assert not RecordingFilter(gripper="barrett_bh8_280").matches(row)
    assert not RecordingFilter(failure="no_contact").matches(row)
    assert not RecordingFilter(failed=True).matches({**row, "success": 1, "failure": None})


def _view(*args, env_extra=None):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    cli = [*EGBENCH_CLI, "view", *map(str, args)]
    return subprocess.run(cli, capture_output=True, text=True, cwd=REPO, env={**env, **(env_extra or {})}, timeout=120)


def test_view_opens_the_filtered_recordings(run):
    out, rows, _ = run
    failed = sorted(t for t, r in rows.items() if not r["success"])
    listed = _view(out, "--failed")
    assert listed.returncode == 0, listed.stderr
    assert "no display here" in listed.stdout
    command = listed.stdout.strip().splitlines()[-1].split()
    assert command[0] == "rerun" and [Path(p).stem for p in command[1:]] == failed
    by_object = _view(out, "--object", "box_*", "--gripper", "barrett_*")
    assert by_object.returncode == 0 and by_object.stdout.count(".rrd") == len(rows)
    one = _view(out, "--trial", failed[0][:-3])
    assert one.returncode == 0 and one.stdout.count(".rrd") == 1
    none = _view(out, "--gripper", "ruth")
    assert none.returncode == 1 and "no trial matches (gripper=ruth)" in none.stderr
    assert "Traceback" not in none.stderr


def test_the_gripper_sweep_has_a_legend_finger_labels_and_each_rows_actuator_values(tmp_path, registry):
    from egbench.hands.folders import resolve_gripper
    from egbench.hands.workspace import fingertip_workspace
    from egbench.results.recorder import write_gripper_sweep

    gripper = resolve_gripper(registry, "barrett_bh8_280")
    ws = fingertip_workspace(gripper, rows=64)
    rrd = read_rrd(write_gripper_sweep(tmp_path / "g.rrd", gripper, ws))
    legend = rrd.timed("/legend", "TextDocument:text", "row")
    assert len(legend) > 10
    for actuator in gripper.spec.actuators:
        assert f"| {actuator.name} | {actuator.joint} |" in legend[0][1][0]
        assert len(rrd.timed(f"/actuators/{actuator.name}", "Scalars:scalars", "row")) == len(legend)
    assert "orange: f1" in legend[0][1][0]
    assert rrd.timed("/palm/fingertips", "Points3D:labels", "row")[0][1] == ["f1", "f2", "f3"]
    views = [v for v in rrd.blueprint.values() if "ViewBlueprint:class_identifier" in v]
    eye = next(v for p, v in rrd.blueprint.items() if p.endswith("/EyeControls3D"))
    assert np.linalg.norm(eye["EyeControls3D:position"][0]) > 0.25  # outside the base box
    assert {v["ViewBlueprint:class_identifier"][0][0] for v in views} == {"3D", "TextDocument", "TimeSeries"}


def test_a_trial_where_no_finger_touched_still_has_its_recording(tmp_path):
    """Under efficientgrasp-v2 the IK error is the contact error, which no untouched finger has: the lego brick
    with seed 0 is a parallel-jaw trial whose fingers close on nothing (its ik_error_mm is None)."""
    from egbench.config.suite import load_suite
    from egbench.registry import Registry
    from egbench.results.runner import run_suite
    from egbench.results.store import ResultStore

    suite = write_suite(
        tmp_path / "s.yaml",
        seed=0,
        object_sets=[{"name": "pybullet_data", "include": ["lego"]}],
        trials_per_object=1,
        protocol="efficientgrasp-v2",
        workers=1,
        overrides={},
    )
    run_suite(load_suite(suite), tmp_path / "out", Registry.default(), record=True)
    store = ResultStore(tmp_path / "out", create=False)
    (row,) = store.rows()
    store.close()
    assert row["failure"] == "no_contact" and row["ik_error_mm"] is None, "the case this test is about is gone"
    assert row["recording"], json.loads(row["payload_json"])["details"].get("recording_error")
    (text,) = read_rrd(tmp_path / "out" / row["recording"]).static("/summary", "TextDocument:text")
    assert "untouched" in text and "no finger touched" in text
