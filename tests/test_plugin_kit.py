"""The conformance kit for every plugin kind (``egbench.testing``, issue 19): the built-in plugins pass it with the
same one-line calls a third-party test file makes, it catches what a broken plugin does, and ``egbench export
clouds`` writes exactly the clouds a suite's trials see."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess

import numpy as np
import pytest
from conftest import EGBENCH_CLI, registered, write_suite
from test_plugin_outputs import FAULTY, FAULTY_EPS, registry_with

from egbench.config.suite import load_suite
from egbench.errors import ConfigError
from egbench.registry import Registry
from egbench.testing import (
    CONFORMANCE_GRIPPERS,
    check_contact_generator,
    check_gripper_folder,
    check_ik_solver,
    check_object_set,
    kit_clouds,
    load_clouds,
)


def test_the_random_generator_passes_the_kit():
    from egbench_random.generator import RandomConfig, RandomContactGenerator

    result = check_contact_generator(RandomContactGenerator(RandomConfig(candidates=4096)))
    assert set(result) == set(CONFORMANCE_GRIPPERS)
    assert all(sum(r["sets"].values()) > 0 for r in result.values())


def test_the_analytic_solver_passes_the_kit():
    from egbench_analytic.solver import AnalyticIKSolver

    result = check_ik_solver(AnalyticIKSolver(), ["parallel_jaw", "ruth"])
    assert all(r["reachable"] >= 1 for r in result.values())


def test_the_built_in_object_sets_pass_the_kit(shared_assets):
    from egbench.objects.primitives import PrimitiveObjectSet
    from egbench.objects.pybullet_data import PybulletDataObjectSet
    from egbench.objects.ycb import YcbConfig, YcbObjectSet

    assert check_object_set(PrimitiveObjectSet)["objects"] == 10
    assert check_object_set(PybulletDataObjectSet)["objects"] > 0
    assert check_object_set(YcbObjectSet(YcbConfig(root=str(shared_assets / "ycb")), seed=0))["objects"] > 0


@pytest.mark.parametrize("name", registered("grippers"))
def test_every_built_in_gripper_folder_passes_the_kit(name):
    folder = Registry.default().get("grippers", name)
    result = check_gripper_folder(str(folder))
    assert len(result["fingers"]) >= 2 and max(result["extents_m"]) > 0.01


def test_the_kit_catches_a_broken_generator(monkeypatch):
    monkeypatch.syspath_prepend(str(FAULTY))
    from faulty_plugins import FaultyGenerator

    clouds = kit_clouds(n_points=256)[:1]
    with pytest.raises(AssertionError, match="on parallel_jaw, box_000: contact set 0 has 3 points, but parallel_jaw"):
        check_contact_generator(FaultyGenerator(FaultyGenerator.Config(fault="one_too_many")), clouds=clouds)
    with pytest.raises(AssertionError, match="propose returned a ndarray"):
        check_contact_generator(FaultyGenerator(FaultyGenerator.Config(fault="ndarray")), clouds=clouds)

    class Unseeded:
        def propose(self, cloud, gripper, rng):
            i = np.random.default_rng().integers(len(cloud.points), size=gripper.n_fingers)
            return [
                FaultyGenerator.__init__ and __import__("egbench").ContactSet(cloud.points[i], cloud.normals[i], 1.0)
            ]

    with pytest.raises(AssertionError, match="the same rng seed gave other sets"):
        check_contact_generator(Unseeded(), clouds=clouds)


def test_the_kit_catches_a_broken_solver_object_set_and_gripper_folder(monkeypatch, tmp_path):
    monkeypatch.syspath_prepend(str(FAULTY))
    from faulty_plugins import FaultySolver

    clouds = kit_clouds(n_points=256)[:1]
    with pytest.raises(AssertionError, match=r"actuator 'close' = 1\.045 is outside its range"):
        check_ik_solver(
            FaultySolver(FaultySolver.Config(fault="actuator_out_of_range")), ["parallel_jaw"], clouds=clouds
        )

    class Forgiving:  # unknown names give an object instead of an error
        def list_objects(self):
            return ["a"]

        def load(self, name):
            from egbench.objects.primitives import PrimitiveObjectSet, PrimitivesConfig

            return PrimitiveObjectSet(PrimitivesConfig(), 0).load("box_000")

    with pytest.raises(AssertionError, match=r"must raise egbench\.errors\.ConfigError"):
        check_object_set(Forgiving())

    folder = tmp_path / "jaw"
    folder.mkdir()
    (folder / "gripper.yaml").write_text("name: jaw\ndescription: missing.urdf\n")
    with pytest.raises(ConfigError, match=r"gripper\.yaml"):
        check_gripper_folder(folder)


@pytest.mark.mujoco
def test_exported_clouds_are_the_clouds_the_trials_see(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(FAULTY))
    seen = tmp_path / "seen"
    seen.mkdir()
    suite = write_suite(
        tmp_path / "s.yaml",
        generators=[{"name": "faulty", "options": {"dump_dir": str(seen)}}, "random"],
        object_sets=[{"name": "primitives", "count": 2}],
        trials_per_object=2,
        overrides={"hold_s": 0.3},
    )
    from egbench.results.runner import run_suite

    registry = registry_with(FAULTY_EPS)
    run_suite(load_suite(suite), tmp_path / "run", registry, record=False)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(FAULTY), os.environ.get("PYTHONPATH")]))}
    # The CLI: the faulty plugin is not registered there, so export a copy of the suite without it.
    plain = write_suite(tmp_path / "plain.yaml", object_sets=[{"name": "primitives", "count": 2}], trials_per_object=2)
    cmd = [*EGBENCH_CLI, "export", "clouds", str(plain)]
    done = subprocess.run([*cmd, "--out", str(tmp_path / "clouds")], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "wrote 4 clouds (seen by 4 trials) and index.json" in done.stdout
    clouds = load_clouds(tmp_path / "clouds")
    assert len(clouds) == 4 and {c.object_name for c in clouds} == {"box_000", "cylinder_001"}
    digests = {hashlib.sha256(c.cloud.points.tobytes() + c.cloud.normals.tobytes()).hexdigest()[:16] for c in clouds}
    assert digests == {p.stem for p in seen.iterdir()}  # the very clouds the faulty generator was given
    # and the ids name the trials of the plain suite, whose generator reproduces its trial offline
    index = json.loads((tmp_path / "clouds" / "index.json").read_text())
    assert all(len(e["trial_ids"]) == 1 and ".random.analytic." in e["trial_ids"][0] for e in index["clouds"])
    c = clouds[0]
    assert c.T_object_world.shape == (4, 4) and np.isfinite(c.T_object_world).all()
    from egbench.hands.folders import gripper_by_name_or_folder
    from egbench_random.generator import RandomContactGenerator

    gripper = gripper_by_name_or_folder(c.gripper)
    first = RandomContactGenerator().propose(c.cloud, gripper, c.plugin_rng("random", "analytic"))
    again = RandomContactGenerator().propose(c.cloud, gripper, c.plugin_rng("random", "analytic"))
    assert np.array_equal(first[0].points, again[0].points)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["parallel_jaw", "kinova_kg3"])
def test_the_shipped_efficientgrasp_generator_passes_the_kit(name):
    from egbench_efficientgrasp.generator import EfficientGraspContactGenerator

    result = check_contact_generator(EfficientGraspContactGenerator(), [name])
    assert sum(result[name]["sets"].values()) > 0


@pytest.mark.slow
def test_the_sac_solver_with_its_shipped_policy_passes_the_kit():
    from egbench_sac.solver import SacIKSolver

    assert check_ik_solver(SacIKSolver(), ["parallel_jaw"])["parallel_jaw"]["reachable"] >= 1
