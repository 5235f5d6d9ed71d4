"""``egbench new KIND NAME``: a working, installable plugin distribution to start from.

Each skeleton is a setuptools project ``egbench-<name>`` with the import package ``egbench_<name>``, one entry
point, a plugin that runs as written (a generator that ranks workspace-fitting tuples by GQS, an IK solver that
keeps the core planner's rigid alignment, a MuJoCo-based simulator, a copy of the parallel-jaw gripper), its
conformance test (one ``egbench.testing`` call) and a suite that uses it.
"""

from __future__ import annotations

import re
import shutil
import textwrap
from pathlib import Path

from egbench.errors import ConfigError

KINDS = {
    "generator": ("egbench.contact_generators", "generator", "ContactGenerator"),
    "ik-solver": ("egbench.ik_solvers", "solver", "IKSolver"),
    "simulator": ("egbench.simulators", "simulator", "Simulator"),
    "gripper": ("egbench.grippers", None, None),
}
NAME = re.compile(r"^[a-z][a-z0-9_]*$")

GENERATOR = '''\
"""``{name}``: a contact generator. Random N-tuples of cloud points (N = the gripper's fingers) whose pairwise
distances some fingertip-workspace row matches, ranked by GQS. Replace ``propose`` with your method."""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from egbench import ContactSet, Gripper, ObjectCloud
from egbench.grasp.metrics import cloud_frame, gqs
from egbench.hands.workspace import workspace_index


class {cls}Config(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    candidates: int = Field(4096, ge=1, description="random tuples drawn per observation")
    top_k: int = Field(20, ge=1, description="how many ranked sets are returned")
    signature_tolerance: float = Field(0.01, gt=0, description="largest signature distance to a workspace row (m)")


class {cls}ContactGenerator:
    Config = {cls}Config

    def __init__(self, config: {cls}Config | None = None):
        self.config = config or {cls}Config()

    def propose(self, cloud: ObjectCloud, gripper: Gripper, rng: np.random.Generator) -> list[ContactSet]:
        cfg, n = self.config, gripper.n_fingers
        if len(cloud.points) < n:
            return []
        idx = rng.integers(len(cloud.points), size=(cfg.candidates, n))  # all randomness from rng
        idx = idx[(np.diff(np.sort(idx, axis=1), axis=1) > 0).all(axis=1)]  # n distinct points
        # A tuple the hand can span: its pairwise distances are near some workspace row's (any finger order).
        fits = workspace_index(gripper).signature_distance(cloud.points[idx]) <= cfg.signature_tolerance
        idx = idx[fits]
        if len(idx) == 0:
            return []
        centre, scale = cloud_frame(cloud.points)
        scores = gqs(cloud.points[idx], cloud.normals[idx], centre, scale)
        best = np.argsort(-scores, kind="stable")[: cfg.top_k]  # best first; stable: reproducible ties
        return [
            ContactSet(points=cloud.points[idx[i]], normals=cloud.normals[idx[i]], score=float(scores[i]))
            for i in best
        ]
'''

SOLVER = '''\
"""``{name}``: an IK solver on the core's wrist planner. The planner matches the contacts to fingertip-workspace
rows (every finger assignment), aligns each rigidly and ranks the candidates; ``actuate`` turns one into a wrist
pose and actuator values. Here it keeps the alignment and the row's actuators: refine them with your method."""

from __future__ import annotations

import numpy as np

from egbench import ContactSet, GraspPlan, Gripper, ObjectCloud
from egbench.grasp.planning import PlanSettings, WristPlanner
from egbench.hands.workspace import workspace_index


class {cls}Config(PlanSettings):
    """The planner's settings (workspace_rows, neighbours, tolerance, clearances); add your own fields."""


class {cls}IKSolver:
    Config = {cls}Config

    def __init__(self, config: {cls}Config | None = None):
        self.config = config or {cls}Config()
        self.planner = WristPlanner(self.config)

    def solve(self, gripper: Gripper, contacts: ContactSet, cloud: ObjectCloud) -> GraspPlan:
        rows = workspace_index(gripper, self.config.workspace_rows).actuators

        def actuate(target, outward, n_world, row: int, T_palm_world: np.ndarray):
            # target (N, 3): contacts in this candidate's finger order; outward (N, 3): their normals;
            # T_palm_world: the rigid alignment of workspace row ``row``. Return (T_palm_world, actuators (A,)).
            return T_palm_world, rows[row]

        return self.planner.plan(gripper, contacts, cloud, actuate)
'''

SIMULATOR = '''\
"""``{name}``: a simulator backend. It starts as egbench's MuJoCo scene under its own name; a backend for another
engine subclasses ``egbench.backend.kit.SceneKit`` and implements its ``_engine_*`` methods instead (see
docs/plugins.md, "The scene kit", and plugins/egbench_mujoco for the reference)."""

from __future__ import annotations

from typing import Any

from egbench import Gripper
from egbench.hands.arm import Arm
from egbench_mujoco.simulator import MujocoConfig, MujocoScene


class {cls}Config(MujocoConfig):
    """MuJoCo's settings (timestep, impratio, ...); add your own fields."""


class {cls}Scene(MujocoScene):
    backend = "{name}"  # info()["backend"]: the entry-point name


class {cls}Simulator:
    Config = {cls}Config

    def __init__(self, config: {cls}Config | None = None):
        self.config = config or {cls}Config()

    def make_scene(self, gripper: Gripper, camera: dict[str, Any], arm: Arm | None = None) -> {cls}Scene:
        return {cls}Scene(gripper, camera, self.config, arm)
'''

TESTS = {
    "generator": """\
from egbench.testing import check_contact_generator
from egbench_{name}.generator import {cls}ContactGenerator


def test_conformance():
    check_contact_generator({cls}ContactGenerator())  # parallel_jaw, barrett_bh8_280, ruth
""",
    "ik-solver": """\
from egbench.testing import check_ik_solver
from egbench_{name}.solver import {cls}IKSolver


def test_conformance():
    check_ik_solver({cls}IKSolver(), ["parallel_jaw"])
""",
    "simulator": """\
from egbench.testing import check_simulator
from egbench_{name}.simulator import {cls}Simulator


def test_conformance():
    check_simulator({cls}Simulator(), ["parallel_jaw"], name="{name}")
""",
    "gripper": """\
import egbench_{name}
from egbench.testing import check_gripper_folder


def test_conformance():
    check_gripper_folder(str(egbench_{name}.{name}))
""",
}

SUITE_PLUGINS = {
    "generator": {"generators": "[{name}]"},
    "ik-solver": {"ik_solvers": "[{name}]"},
    "simulator": {"simulators": "[{name}]"},
    "gripper": {"grippers": "[{name}]"},
}


def _suite(kind: str, name: str) -> str:
    fields = {
        "simulators": "[mujoco]",
        "grippers": "[parallel_jaw]",
        "generators": "[random]",
        "ik_solvers": "[analytic]",
    }
    fields.update({k: v.format(name=name) for k, v in SUITE_PLUGINS[kind].items()})
    lines = [f"# A small suite with {name}:  egbench run suite.yaml --no-record", f"name: {name}_demo", "seed: 0"]
    lines += [f"{k}: {v}" for k, v in fields.items()]
    lines += ["object_sets:", "  - {name: primitives, count: 2}", "trials_per_object: 2", ""]
    return "\n".join(lines)


def _pyproject(kind: str, name: str, cls: str) -> str:
    group, module, suffix = KINDS[kind]
    dist = f"egbench-{name.replace('_', '-')}"
    target = f"egbench_{name}:{name}" if kind == "gripper" else f"egbench_{name}.{module}:{cls}{suffix}"
    data = ""
    if kind == "gripper":
        data = f'\n[tool.setuptools.package-data]\negbench_{name} = ["{name}/*.yaml", "{name}/*.urdf", "{name}/*.md"]\n'
    return (
        textwrap.dedent(
            f"""\
        [build-system]
        requires = ["setuptools>=69"]
        build-backend = "setuptools.build_meta"

        [project]
        name = "{dist}"
        version = "0.1.0"
        description = "egbench {kind} plugin {name}"
        requires-python = ">=3.11"
        dependencies = ["egbench"]

        [project.entry-points."{group}"]
        {name} = "{target}"

        [tool.setuptools]
        packages = ["egbench_{name}"]
        """
        )
        + data
    )


def write_skeleton(kind: str, name: str, out: Path) -> Path:
    """Write the skeleton of a ``kind`` plugin called ``name`` into ``out/egbench-<name>``; returns that folder."""
    if kind not in KINDS:
        raise ConfigError(f"unknown plugin kind {kind!r}; known: {', '.join(KINDS)}")
    if not NAME.match(name):
        raise ConfigError(f"plugin name {name!r}: suites accept only names matching {NAME.pattern}")
    root = Path(out) / f"egbench-{name.replace('_', '-')}"
    if root.exists():
        raise ConfigError(f"{root}: already exists; pick another --out or name")
    cls = "".join(part.capitalize() for part in name.split("_"))
    package = root / f"egbench_{name}"
    package.mkdir(parents=True)
    (root / "tests").mkdir()
    (root / "pyproject.toml").write_text(_pyproject(kind, name, cls))
    (root / "suite.yaml").write_text(_suite(kind, name))
    (root / "tests" / "test_conformance.py").write_text(TESTS[kind].format(name=name, cls=cls))
    if kind == "gripper":
        from egbench.registry import Registry

        folder = package / name
        shutil.copytree(
            str(Registry.default().get("grippers", "parallel_jaw")),
            folder,
            ignore=shutil.ignore_patterns("CHANGELOG.md", "LICENSE"),
        )
        (folder / f"{name}.urdf").write_text(
            (folder / "parallel_jaw.urdf").read_text().replace('<robot name="parallel_jaw">', f'<robot name="{name}">')
        )
        (folder / "parallel_jaw.urdf").unlink()
        spec = (folder / "gripper.yaml").read_text()
        spec = spec.replace("name: parallel_jaw", f"name: {name}").replace("parallel_jaw.urdf", f"{name}.urdf")
        (folder / "gripper.yaml").write_text(spec.replace("authored (box geometry)", "egbench new (from parallel_jaw)"))
        (folder / "README.md").write_text(f"# {name}\n\nStarted from egbench's parallel_jaw (egbench new gripper).\n")
        init = f'"""The {name} gripper folder, shipped as package data."""\n\nfrom importlib.resources import files\n\n'
        (package / "__init__.py").write_text(init + f"{name} = files(__name__) / {name!r}\n")
    else:
        template = {"generator": GENERATOR, "ik-solver": SOLVER, "simulator": SIMULATOR}[kind]
        (package / "__init__.py").write_text(f'"""egbench {kind} plugin {name}."""\n')
        (package / f"{KINDS[kind][1]}.py").write_text(template.format(name=name, cls=cls))
    (root / "README.md").write_text(_readme(kind, name, root.name))
    return root


def _readme(kind: str, name: str, dist: str) -> str:
    return textwrap.dedent(
        f"""\
        # {dist}

        An egbench {kind} plugin, `{name}` (made by `egbench new {kind} {name}`). See egbench's
        docs/plugin_author.md for the interfaces, the helpers and the conformance kit.

        ```bash
        pip install -e .              # registers the entry point
        egbench plugins               # {name} ... ok
        pytest tests/                 # the conformance check (egbench.testing)
        egbench run suite.yaml --no-record
        ```
        """
    )
