"""Other benchmarks' trial protocols (issue 18), with real simulators: a firm grasp passes every protocol, a loose
one fails the force tests, the presets are frozen (a change is a new version), and one plan serves a list of
protocols (planned once, one row per protocol, each row what that protocol gives alone)."""

import hashlib
import json
from pathlib import Path

import pytest
from conftest import simulators
from test_fidelity import _box_faces, _gripper, _planned, _scene

from egbench.backend.conformance import conformance_objects
from egbench.config.presets import PRESETS, resolve_protocol
from egbench.trial.execute import execute
from egbench.trial.judge import judge
from egbench.trial.trace import Trace

SIMULATORS = simulators()
HERE = Path(__file__).resolve().parent
FORCE_TESTS = ("dro-force-v1", "dexgraspbench-fc-v1")
EVERY = ("efficientgrasp-v2", *FORCE_TESTS, "dexgraspbench-lift-v1")


def _parallel_jaw(grip_force: float | None = None):
    from egbench.hands.gripper import Gripper

    base = _gripper("parallel_jaw")
    if grip_force is None:
        return base
    actuator = base.spec.actuators[0].model_copy(update={"grip_force": grip_force})
    return Gripper(base.folder, base.spec.model_copy(update={"actuators": [actuator]}))


def _box_trial(simulator: str, preset: str, gripper, executed_by=None):
    """The parallel jaw planned on the conformance box's ±y faces and executed under ``preset`` (by
    ``executed_by(plan)``, where given: a hand that differs from the planned one)."""
    box, _ = conformance_objects()
    settings = resolve_protocol(preset)
    scene = _scene(simulator, gripper, settings)
    hand = gripper
    try:
        plan = _planned(scene, gripper, box, *_box_faces(box, (-1.0, 1.0)), settings)
        assert plan.reachable
        if executed_by is not None:
            hand = executed_by(plan)
            scene.close()
            scene = _scene(simulator, hand, settings)
            _planned(scene, hand, box, *_box_faces(box, (-1.0, 1.0)), settings)  # the same placement, settled
        outcome = execute(scene, hand, box, plan, settings, Trace(scene, box, None))
        return judge(outcome, hand, settings), outcome
    finally:
        scene.close()


@pytest.mark.slow
@pytest.mark.parametrize("preset", EVERY)
@pytest.mark.parametrize("simulator", SIMULATORS)
def test_a_firm_parallel_jaw_grasp_passes_every_protocol(simulator, preset):
    failure, outcome = _box_trial(simulator, preset, _parallel_jaw())
    assert failure is None, (failure, outcome)


def _jaws_stopping_short(gap_m: float):
    """For a plan: the parallel jaw whose close actuator ends ``gap_m`` before where the plan touches the faces
    (each jaw slides on its own by the actuator's value): it never grips."""
    from egbench.hands.gripper import Gripper

    def hand(plan):
        base = _gripper("parallel_jaw")
        actuator = base.spec.actuators[0]
        actuator = actuator.model_copy(update={"range": [actuator.range[0], float(plan.actuators[0]) - gap_m]})
        return Gripper(base.folder, base.spec.model_copy(update={"actuators": [actuator]}))

    return hand


@pytest.mark.slow
@pytest.mark.mujoco
def test_a_loose_grasp_fails_the_force_tests():
    """A 0.3 N squeeze on the 100 g object with μ 0.6 holds at most 0.36 N against DexGraspBench's 1 N: its force
    test and its lift fail; D(R,O)'s 0.5 m/s² against μ 3 is held by any touch (its validator's own leniency), so
    the loose grasp that fails it is a hand whose jaws stop 3 mm short of the faces."""
    weak = _parallel_jaw(grip_force=0.3)
    failure, outcome = _box_trial("mujoco", "dexgraspbench-fc-v1", weak)
    assert failure == "moved_by_force" and outcome.force_moved_m > 0.05, (failure, outcome)
    failure, outcome = _box_trial("mujoco", "dexgraspbench-lift-v1", weak)
    assert failure == "slipped" and outcome.lift_pose_error[0] > 0.05, (failure, outcome)
    short = _jaws_stopping_short(0.003)
    for preset in FORCE_TESTS:
        failure, outcome = _box_trial("mujoco", preset, _parallel_jaw(), executed_by=short)
        assert failure is not None and outcome.force_moved_m > 0.02, (preset, failure, outcome)


# Each preset's identity (what its trials hash to) when it was published: a preset changed in place would give old
# trial ids new meaning, so a change is a new -vN and this table gains a line.
FROZEN = {
    "efficientgrasp-v1": "9c21e414fc38faf6",
    "efficientgrasp-v2": "135663d2b8fb48a0",
    "dro-force-v1": "b9ac9a2ac23d0edc",
    "dexgraspbench-fc-v1": "40ba3b82daab24c9",
    "dexgraspbench-lift-v1": "f998fe7fa6781b8b",
}


def _digest(preset: str) -> str:
    identity = resolve_protocol(preset).identity()
    return hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()[:16]


def test_a_preset_cannot_change_without_a_new_version():
    assert set(FROZEN) == set(PRESETS), "a new preset gets its frozen digest here"
    assert {name: _digest(name) for name in PRESETS} == FROZEN


def test_every_new_preset_observes_and_plans_as_efficientgrasp_v2():
    plan = resolve_protocol("efficientgrasp-v2").plan_settings()
    for preset in (*FORCE_TESTS, "dexgraspbench-lift-v1"):
        assert resolve_protocol(preset).plan_settings() == plan, preset


# --- a list of protocols ----------------------------------------------------------------------------------------
LIST = ["efficientgrasp-v2", "dro-force-v1", "dexgraspbench-lift-v1"]


def _counting_registry():
    from test_plugin_outputs import registry_with

    return registry_with({"egbench.contact_generators": {"counting": "counting_plugins:CountingGenerator"}})


@pytest.mark.slow
@pytest.mark.mujoco
def test_a_list_of_protocols_plans_once_and_gives_one_row_per_protocol(tmp_path, monkeypatch):
    """Two objects × one trial under three protocols: two ``propose`` calls, six rows, and each protocol's row is the
    row that protocol gives run alone (same trial id, same outcome)."""
    from conftest import write_suite

    from egbench.config.suite import load_suite
    from egbench.results.runner import run_suite
    from egbench.results.store import ResultStore

    monkeypatch.syspath_prepend(str(HERE / "plugins_for_tests"))
    from counting_plugins import CountingGenerator

    registry = _counting_registry()
    fields = {"generators": ["counting"], "trials_per_object": 1, "object_sets": [{"name": "primitives", "count": 2}]}
    CountingGenerator.CALLS = 0
    listed = write_suite(tmp_path / "list.yaml", protocol=LIST, **fields)
    summary = run_suite(load_suite(listed), tmp_path / "list", registry, workers=1, record=False)
    assert (summary.total, summary.ran, CountingGenerator.CALLS) == (6, 6, 2)
    store = ResultStore(tmp_path / "list", create=False)
    rows = {r["trial_id"]: r for r in store.rows()}
    store.close()
    names = sorted(json.loads(r["spec_json"])["protocol"]["name"] for r in rows.values())
    assert names == sorted(LIST * 2)
    for preset in LIST[1:]:  # the first protocol runs as a single one would; the others after a reset
        alone = write_suite(tmp_path / f"{preset}.yaml", protocol=preset, **fields)
        run_suite(load_suite(alone), tmp_path / preset, registry, workers=1, record=False)
        store = ResultStore(tmp_path / preset, create=False)
        for row in store.rows():
            listed_row = rows[row["trial_id"]]
            assert (listed_row["success"], listed_row["failure"]) == (row["success"], row["failure"]), preset
            assert json.loads(listed_row["payload_json"])["details"] == json.loads(row["payload_json"])["details"]
        store.close()


def test_a_list_whose_protocols_plan_differently_is_refused_in_one_line(tmp_path, registry):
    from conftest import write_suite

    from egbench.config.suite import expand, load_suite
    from egbench.errors import ConfigError

    path = write_suite(tmp_path / "s.yaml", protocol=["efficientgrasp-v1", "dro-force-v1"])
    with pytest.raises(ConfigError) as info:
        expand(load_suite(path), registry)
    message = str(info.value)
    assert len(message.splitlines()) == 1 and "s.yaml" in message and "executed_set" in message, message
    path = write_suite(tmp_path / "t.yaml", protocol=["dro-force-v1", "dro-force-v1"])
    with pytest.raises(ConfigError, match="list each once"):
        load_suite(path)


def _stored_row(protocol: str, index: int, success: bool, simulator: str = "mujoco") -> dict:
    spec = {"protocol": {"name": protocol}, "plugin_options": {}}
    fields = {"suite": "s", "gripper": "g", "arm": "floating", "generator": "random", "ik_solver": "analytic"}
    fields |= {"object_set": "o", "object_name": "a", "trial_index": index, "simulator": simulator}
    failure = None if success else "slipped"
    fields |= {"gqs": 0.5, "ik_error_mm": 1.0, "success": success, "failure": failure}
    return {**fields, "spec_json": json.dumps(spec), "payload_json": "{}"}


def test_compare_puts_protocols_side_by_side():
    from egbench.results.compare import compare_backends, to_markdown

    row = _stored_row
    rows = [row("efficientgrasp-v2", 0, True), row("dro-force-v1", 0, True)]
    rows += [row("efficientgrasp-v2", 1, True), row("dro-force-v1", 1, False)]
    comparison = compare_backends(rows, by="protocol")
    assert comparison.simulators == ["dro-force-v1", "efficientgrasp-v2"]
    assert comparison.agreement == {("dro-force-v1", "efficientgrasp-v2"): (1, 2)}
    text = to_markdown(comparison)
    assert "same plan, same outcome" in text and "| mujoco | g |" in text


def test_tables_of_a_protocol_list_name_the_protocols_instead_of_flagging_mixed_configurations():
    """A suite run under a list of protocols: ``egbench results`` and ``egbench compare`` (by backend) give each
    protocol its own named row, and no "mixed configurations" note, since the protocol tells the rows apart."""
    from egbench.results.compare import compare_backends
    from egbench.results.compare import to_markdown as compare_markdown
    from egbench.results.report import notes, summarise, to_markdown

    rows = [
        _stored_row(protocol, index, success, simulator)
        for simulator in ("mujoco", "sapien")
        for protocol, success in (("efficientgrasp-v2", True), ("dro-force-v1", False))
        for index in (0, 1)
    ]
    summaries = summarise(rows)
    assert [(s.key[0], s.protocol) for s in summaries] == [
        ("mujoco", "dro-force-v1"),
        ("mujoco", "efficientgrasp-v2"),
        ("sapien", "dro-force-v1"),
        ("sapien", "efficientgrasp-v2"),
    ]
    table = to_markdown(summaries)
    assert "| protocol |" in table and "| config |" not in table
    assert "| mujoco | g | floating | random | analytic | dro-force-v1 | 2 | 0.0% |" in table
    assert notes(summaries) == []
    comparison = compare_backends(rows)
    assert comparison.names[-1] == "protocol" and comparison.notes() == []
    text = compare_markdown(comparison)
    assert "| g | floating | random | analytic | efficientgrasp-v2 | 100% (2/2) | 100% (2/2) |" in text, text
