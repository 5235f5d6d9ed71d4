"""Every backend against MuJoCo: same object pose → same observed cloud; every backend runs a trial end to end.

(Fingertip agreement with the kinematic model, and so between backends, is in test_backends.py.)"""

import numpy as np
import pytest
from conftest import REPO, every_engine, registered, simulators, write_suite

from egbench.config.presets import resolve_protocol
from egbench.hands.workspace import chamfer

OTHER_BACKENDS = simulators(exclude=("mujoco",))


@pytest.mark.mujoco
@pytest.mark.parametrize("simulator", OTHER_BACKENDS)
def test_observed_clouds_agree_with_mujoco(simulator, camera, registry):
    from egbench.hands.folders import resolve_gripper
    from egbench.objects.selection import open_object_set
    from egbench.trial.placement import random_object_pose

    settings = resolve_protocol("efficientgrasp-v1")
    gripper = resolve_gripper(registry, "parallel_jaw")
    objects = open_object_set(registry, "primitives", {}, 0)
    scenes = [registry.get("simulators", name)().make_scene(gripper, camera) for name in ("mujoco", simulator)]
    for name in ("box_000", "cylinder_001", "sphere_002"):
        asset = objects.load(name)
        pose = random_object_pose(asset, settings, np.random.default_rng(1))
        clouds = []
        for scene in scenes:
            scene.load_object(asset)
            scene.place_object(pose)
            clouds.append(scene.observe_points()[0])
        assert abs(len(clouds[0]) - len(clouds[1])) < 0.01 * len(clouds[0]), (len(clouds[0]), len(clouds[1]))
        assert chamfer(clouds[0], clouds[1]) < 2e-3
    for scene in scenes:
        scene.close()


@pytest.mark.mujoco
@pytest.mark.parametrize("simulator", OTHER_BACKENDS)
def test_the_same_seed_settles_the_object_in_the_same_pose_as_mujoco(simulator, camera, registry):
    from egbench.hands.folders import resolve_gripper
    from egbench.objects.selection import open_object_set
    from egbench.trial.observe import settle
    from egbench.trial.placement import random_object_pose

    settings = resolve_protocol("efficientgrasp-v1")
    gripper = resolve_gripper(registry, "parallel_jaw")
    scenes = [registry.get("simulators", name)().make_scene(gripper, camera) for name in ("mujoco", simulator)]
    objects = [
        (open_object_set(registry, "primitives", {}, 0), ["box_000", "cylinder_001", "capsule_003"]),
        (open_object_set(registry, "pybullet_data", {"include": ["duck", "mug"]}, 0), ["duck", "mug"]),
    ]
    offsets = []
    for object_set, names in objects:
        for name in names:
            asset = object_set.load(name)
            for seed in range(2):
                poses = []
                for scene in scenes:
                    scene.load_object(asset)
                    scene.place_object(random_object_pose(asset, settings, np.random.default_rng(seed)))
                    settle(scene, settings)
                    poses.append(scene.object_pose())
                offset_mm = np.linalg.norm(poses[1][:3, 3] - poses[0][:3, 3]) * 1000
                cos = (np.trace(poses[1][:3, :3] @ poses[0][:3, :3].T) - 1) / 2
                angle_deg = np.degrees(np.arccos(np.clip(cos, -1, 1)))
                offsets.append((offset_mm, angle_deg))
    for scene in scenes:
        scene.close()
    offsets = np.array(offsets)
    # Rounded hulls (the capsule) can still roll a little differently; nearly every rest pose agrees to a fraction
    # of a millimetre.
    assert np.median(offsets, axis=0).max() < 0.5, offsets
    assert np.mean((offsets[:, 0] < 1.0) & (offsets[:, 1] < 1.0)) >= 0.8, offsets


def _judged(result, registry) -> str | None:
    from egbench.config.presets import ProtocolSettings
    from egbench.hands.folders import resolve_gripper
    from egbench.trial.judge import judge
    from egbench.trial.types import ExecutionOutcome

    d = result.details
    outcome = ExecutionOutcome(
        d["displacement_on_approach_m"], d["fingers_after_close"], d["fingers_at_end"], d["object_lift_m"],
        result.failure == "sim_unstable", np.zeros((0, 3)), d["sim_steps"],
    )  # fmt: skip
    settings = ProtocolSettings.model_validate(result.spec.protocol)
    return judge(outcome, resolve_gripper(registry, result.spec.gripper), settings)


@pytest.mark.parametrize("simulator", simulators())
def test_a_trial_runs_end_to_end_and_records_the_physics_settings(simulator, tmp_path, registry):
    from egbench.config.suite import expand, load_suite
    from egbench.results.workers import WorkerContext

    spec = expand(load_suite(write_suite(tmp_path / "s.yaml", simulators=[simulator])), registry)[0]
    result = WorkerContext(registry).run(spec, tmp_path, record=True)
    # The plan is executed (the first primitive, a box, is in reach of the jaw in every backend) and the stored
    # outcome is the success rule applied to the trial's own observations.
    assert result.failure not in ("ik_unreachable", "generator_empty") and result.details["sim_steps"] > 0
    assert result.failure == _judged(result, registry), result.details
    forces = result.details["approach_force_n"]  # each finger's push on the object as the approach ended
    assert len(forces) == 2 and all(np.isfinite(f) and f >= 0 for f in forces), forces
    assert result.backend["backend"] == simulator and result.recording
    assert result.backend["timestep"] > 0 and result.backend["solver"] and result.backend["gripper_friction"] > 0


@every_engine
def test_compare_pairs_the_same_trials_across_every_backend(tmp_path, registry):
    from egbench.config.suite import load_suite
    from egbench.results.compare import compare_backends, to_markdown
    from egbench.results.runner import run_suite
    from egbench.results.store import ResultStore

    engines = registered("simulators")
    suite = write_suite(tmp_path / "s.yaml", simulators=engines, object_sets=[{"name": "primitives", "count": 1}])
    run_suite(load_suite(suite), tmp_path / "out", registry, record=False)
    store = ResultStore(tmp_path / "out", create=False)
    comparison = compare_backends(store.rows())
    store.close()
    assert comparison.simulators == sorted(engines)
    assert all(n == 2 for _, n in comparison.agreement.values()), comparison.agreement
    (cells,) = comparison.success.values()
    assert {sim: n for sim, (_, n) in cells.items()} == dict.fromkeys(engines, 2)
    for sim in engines:
        assert float(comparison.settings[sim]["timestep"]) > 0 and comparison.settings[sim]["solver"]
    report = to_markdown(comparison)
    assert all(f"| {sim}" in report or f" {sim} |" in report for sim in engines)


@pytest.mark.parametrize("simulator", simulators())
def test_a_trial_outcome_does_not_depend_on_the_trials_before_it(simulator, tmp_path, registry):
    from egbench.config.suite import expand, load_suite
    from egbench.results.workers import WorkerContext

    # Three quickstart trials (two objects) whose outcomes changed with their order while SAPIEN reused a scene.
    specs = expand(load_suite(REPO / "suites" / "quickstart.yaml"), registry)
    specs = sorted(
        (spec for spec in specs if spec.simulator == simulator and spec.gripper == "parallel_jaw"),
        key=lambda spec: spec.trial_id,
    )[:3]

    def outcome(worker, spec):
        result = worker.run(spec, tmp_path, record=False)
        return result.failure, result.details.get("object_lift_m"), result.details.get("fingers_at_end")

    worker = WorkerContext(registry)  # keeps its scene between trials, as a suite's worker does
    forward = [outcome(worker, spec) for spec in specs]
    backward = [outcome(worker, spec) for spec in reversed(specs)][::-1]
    assert forward == backward
