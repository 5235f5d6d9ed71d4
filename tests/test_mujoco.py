"""The MuJoCo backend and the trial protocol, end to end, with real physics, rendering and meshes."""

import subprocess

import numpy as np
import pytest
from conftest import REPO, write_suite

from egbench.config.presets import resolve_protocol
from egbench.geometry import make_transform
from egbench.hands.gripper import Gripper

pytestmark = pytest.mark.mujoco


def test_observed_cloud_lies_on_the_object(camera, registry):
    from egbench.objects.selection import open_object_set
    from egbench.trial.observe import observe, settle
    from egbench.trial.placement import random_object_pose
    from egbench_mujoco.simulator import MujocoSimulator

    settings = resolve_protocol("efficientgrasp-v1")
    asset = open_object_set(registry, "primitives", {"shapes": ["sphere"]}, 0).load("sphere_000")
    gripper = Gripper.load(REPO / "grippers" / "parallel_jaw")
    scene = MujocoSimulator().make_scene(gripper, camera)
    rng = np.random.default_rng(0)
    scene.load_object(asset)
    scene.place_object(random_object_pose(asset, settings, rng))
    settle(scene, settings)
    cloud = observe(scene, settings, rng)
    T = scene.object_pose()
    radius = asset.extents[0] / 2
    distance = np.linalg.norm(cloud.points - T[:3, 3], axis=1)
    assert cloud.points.shape == (2048, 3)
    assert np.abs(distance - radius).max() < 0.003  # depth quantisation and mesh facets
    radial = (cloud.points - T[:3, 3]) / distance[:, None]
    assert np.median(np.sum(radial * cloud.normals, axis=1)) > 0.97
    eye = np.array(camera["eye"])
    assert np.all(np.sum((eye - cloud.points) * cloud.normals, axis=1) > 0)  # the visible side only
    scene.close()


def _one_spec(tmp_path, registry, **fields):
    from egbench.config.suite import expand, load_suite

    return expand(load_suite(write_suite(tmp_path / "s.yaml", **fields)), registry)[0]


def test_one_full_trial_end_to_end_with_recording(tmp_path, registry, rerun_cli):
    from egbench.results.workers import WorkerContext

    spec = _one_spec(
        tmp_path, registry, object_sets=[{"name": "primitives", "count": 1, "options": {"shapes": ["cylinder"]}}]
    )
    result = WorkerContext(registry).run(spec, tmp_path, record=True)
    # The random generator and the analytic IK close the jaw across a standing cylinder: it is lifted with both
    # fingers and held (measured: 9.98 cm of the 10 cm lift, the object pushed 5e-9 m on the approach).
    assert result.failure is None, (result.failure, result.details)
    assert result.details["object_lift_m"] >= 0.05 and result.details["fingers_at_end"] == 2, result.details
    assert result.details["displacement_on_approach_m"] < 0.02, result.details
    assert set(result.timings_s) >= {"settle", "observe", "propose", "ik"}
    assert result.backend["backend"] == "mujoco" and result.backend["timestep"] == pytest.approx(0.002)
    assert 0 < result.gqs <= 1
    recording = tmp_path / result.recording
    assert recording.is_file() and recording.stat().st_size > 10_000
    verify = subprocess.run([rerun_cli, "rrd", "verify", str(recording)], capture_output=True, text=True, timeout=120)
    assert verify.returncode == 0, verify.stderr


def test_parallel_jaw_lifts_the_round_primitives(tmp_path, registry):
    """Random contacts + analytic IK lift every round primitive (cylinder, sphere, capsule, ellipsoid) with the
    parallel jaw; the box is closed on and, as measured, slips (a corner grasp): an executed outcome either way."""
    from egbench.config.suite import expand, load_suite
    from egbench.results.workers import WorkerContext

    path = write_suite(
        tmp_path / "p.yaml", seed=0, object_sets=[{"name": "primitives", "count": 5}], trials_per_object=1
    )
    context = WorkerContext(registry)
    results = [context.run(s, None, record=False) for s in expand(load_suite(path), registry)]
    outcomes = {r.spec.object_name.split("_")[0]: r.failure for r in results}
    assert outcomes.keys() == {"box", "cylinder", "sphere", "capsule", "ellipsoid"}, outcomes
    assert all(outcomes[shape] is None for shape in ("cylinder", "sphere", "capsule", "ellipsoid")), outcomes
    assert outcomes["box"] in (None, "slipped"), outcomes  # the fingers closed on it: never a plan or contact miss
    lifted = [r for r in results if r.success]
    assert all(r.details["object_lift_m"] >= 0.05 and r.details["fingers_at_end"] == 2 for r in lifted)


def test_same_seed_same_outcome(tmp_path, registry):
    from egbench.results.workers import WorkerContext

    spec = _one_spec(tmp_path, registry)
    a = WorkerContext(registry).run(spec, None, record=False)
    b = WorkerContext(registry).run(spec, None, record=False)
    assert (a.success, a.failure, a.gqs, a.ik_error_mm) == (b.success, b.failure, b.gqs, b.ik_error_mm)
    assert a.details == b.details


def test_ruth_palm_loop_stays_closed_at_rest_and_while_the_palm_sweeps(camera, registry):
    from egbench.hands.folders import resolve_gripper
    from egbench_mujoco.simulator import MujocoSimulator

    ruth = resolve_gripper(registry, "ruth")
    scene = MujocoSimulator().make_scene(ruth, camera)
    T = make_transform(np.eye(3), np.array([0.3, 0.2, 0.6]))
    lo, hi = ruth.actuator_ranges.T
    rng = np.random.default_rng(3)
    for a in lo + rng.random((3, 3)) * (hi - lo):
        scene.set_gripper(T, a)
        scene.step(0.5)
        assert ruth.loop_gaps_at(scene.link_poses_world()).max() < 1e-4
    # Both palm motors across their whole ranges, min-jerk ramps, the tendon moving too.
    start = ruth.open_actuators.copy()
    scene.set_gripper(T, start)
    worst = 0.0
    for target in (np.array([hi[0], lo[1], hi[2]]), np.array([lo[0], hi[1], lo[2]]), ruth.open_actuators):
        for s in np.linspace(0, 1, 101)[1:]:
            s = 10 * s**3 - 15 * s**4 + 6 * s**5
            scene.command(T, start + s * (target - start))
            scene.step(0.01)
            worst = max(worst, ruth.loop_gaps_at(scene.link_poses_world()).max())
        start = target
    assert worst < 1e-4  # 0.1 mm
    scene.close()


def test_outcome_does_not_depend_on_recording_or_on_what_ran_before(tmp_path, registry):
    from egbench.config.suite import expand, load_suite
    from egbench.results.workers import WorkerContext

    specs = expand(load_suite(write_suite(tmp_path / "s.yaml", trials_per_object=1)), registry)
    fresh = WorkerContext(registry).run(specs[1], None, record=False)
    reused = WorkerContext(registry)
    reused.run(specs[0], None, record=False)  # another object first: the scene is rebuilt, then reused
    recorded = reused.run(specs[1], tmp_path, record=True)
    key = lambda r: (r.success, r.failure, r.gqs, r.ik_error_mm, r.details.get("sim_steps"))  # noqa: E731
    assert key(fresh) == key(recorded)


def test_mujoco_warnings_go_to_the_run_folder_never_the_working_folder(tmp_path, monkeypatch, registry, camera):
    """MuJoCo writes MUJOCO_LOG.TXT into the working folder for each warning unless a handler is installed: the
    backend's handler appends to the run's engines.log (egbench run and data generate name the folder)."""
    import mujoco

    from egbench.backend.logs import logs_in
    from egbench.hands.folders import resolve_gripper

    monkeypatch.chdir(tmp_path)
    scene = registry.get("simulators", "mujoco")().make_scene(resolve_gripper(registry, "parallel_jaw"), camera)
    out = tmp_path / "out"
    out.mkdir()
    with logs_in(out) as log:
        scene.data.qvel[:] = np.nan  # what a blown-up simulation does: MuJoCo warns and resets
        mujoco.mj_step(scene.model, scene.data)
    scene.close()
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert "mujoco [pid" in log.read_text() and "Nan, Inf or huge value in QVEL" in log.read_text()


def test_mujoco_imported_before_egbench_names_the_fix_in_one_line(tmp_path):
    """MuJoCo fixes its GL backend when imported: a headless script that imports it before egbench can choose one
    gets a trial error that says so and what to set, not a bare GLFW message."""
    import os
    import sys

    suite = write_suite(tmp_path / "s.yaml", trials_per_object=1, object_sets=[{"name": "primitives", "count": 1}])
    script = f"""
import mujoco
from pathlib import Path
from egbench.config.suite import load_suite
from egbench.registry import Registry
from egbench.results.runner import run_suite
summary = run_suite(load_suite({str(suite)!r}), Path({str(tmp_path / "out")!r}), Registry.default(), workers=1)
print(next(iter(summary.error_messages)))
"""
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY")}
    done = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    message = done.stdout.strip().splitlines()[-1]
    assert "mujoco was imported before egbench could choose its off-screen GL backend" in message, message
    assert "set MUJOCO_GL=" in message, message
