"""The example distribution's own tests: one egbench.testing call per plugin (run with `pytest tests/` once the
distribution is installed)."""

from pathlib import Path

import egbench_example
from egbench_example.generator import AntipodalContactGenerator
from egbench_example.objects import CubeObjectSet
from egbench_example.simulator import NoisyMujocoSimulator
from egbench_example.solver import RigidIKSolver

from egbench.testing import (
    check_contact_generator,
    check_gripper_folder,
    check_ik_solver,
    check_object_set,
    check_simulator,
)


def test_generator():
    check_contact_generator(
        AntipodalContactGenerator(), ["parallel_jaw", "barrett_bh8_280", Path(str(egbench_example.tri_jaw))]
    )


def test_ik_solver():
    check_ik_solver(RigidIKSolver(), ["parallel_jaw"])


def test_simulator():
    check_simulator(NoisyMujocoSimulator(), ["parallel_jaw"], name="noisy_mujoco_example")


def test_object_set():
    check_object_set(CubeObjectSet)


def test_gripper_folder():
    check_gripper_folder(str(egbench_example.tri_jaw))
