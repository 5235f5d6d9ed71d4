"""Shared fixtures. Tests run real MuJoCo, real meshes and real plugins; nothing is mocked."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest

from egbench_mujoco.gl import choose_gl_backend

# Before any test imports mujoco itself: MuJoCo fixes its GL backend at import, and a test that imported it first
# would leave later trials in this process unable to render headless (the outcome then depends on test order).
choose_gl_backend()

REPO = Path(__file__).resolve().parents[1]
SHARED_ASSETS = REPO.parent / "shared" / "assets"


@pytest.fixture(scope="session")
def shared_assets() -> Path:
    """../shared/assets; skipped when absent, except under EGBENCH_REQUIRE_SHARED=1 (CI), where it fails."""
    if not SHARED_ASSETS.is_dir():
        if os.environ.get("EGBENCH_REQUIRE_SHARED") == "1":
            pytest.fail(f"EGBENCH_REQUIRE_SHARED=1 but {SHARED_ASSETS} does not exist")
        pytest.skip(f"third-party assets not found at {SHARED_ASSETS} (set EGBENCH_REQUIRE_SHARED=1 to fail)")
    return SHARED_ASSETS


def require_learning(*modules: str) -> None:
    """Skip a test module whose learning stack (torch, torchrl, ...) is missing, saying which and how to install it;
    under EGBENCH_REQUIRE_LEARNING=1 (CI with the `learning` extra) fail instead of skipping."""
    import importlib.util

    missing = [m for m in modules if importlib.util.find_spec(m) is None]
    if not missing:
        return
    why = (
        f"{', '.join(missing)} not installed (pip install 'egbench[learning]'; `egbench plugins` shows the plugins "
        "that need it as 'missing')"
    )
    if os.environ.get("EGBENCH_REQUIRE_LEARNING") == "1":
        pytest.fail(f"EGBENCH_REQUIRE_LEARNING=1 but {why}", pytrace=False)
    pytest.skip(f"{why}; set EGBENCH_REQUIRE_LEARNING=1 to fail", allow_module_level=True)


@pytest.fixture(scope="session")
def rerun_cli() -> str:
    """The rerun CLI of the environment running the tests (its bin folder need not be on PATH)."""
    import shutil
    import sys

    beside = Path(sys.executable).with_name("rerun")
    path = str(beside) if beside.is_file() else shutil.which("rerun")
    assert path, "the rerun CLI comes with rerun-sdk"
    return path


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)


@pytest.fixture(scope="session")
def registry():
    from egbench.registry import Registry

    return Registry.default()


@pytest.fixture(scope="session")
def camera():
    from egbench.config.presets import resolve_protocol

    return resolve_protocol("efficientgrasp-v1").camera.model_dump()


def registered(kind: str) -> list[str]:
    """Names registered in a plugin group, for parametrising tests (the registry, not a hard-coded list)."""
    from egbench.registry import Registry

    return Registry.default().names(kind)


ENGINE_MARKS = {"mujoco": pytest.mark.mujoco, "pybullet": pytest.mark.pybullet, "sapien": pytest.mark.sapien}


def simulators(exclude: tuple[str, ...] = ()) -> list:
    """Registered simulators as parameters carrying their engine's marker (``-m "not sapien"`` deselects them)."""
    return [
        pytest.param(name, marks=ENGINE_MARKS.get(name, ()), id=name)
        for name in registered("simulators")
        if name not in exclude
    ]


def every_engine(test):
    """Marks a test that runs every registered simulator at once with each engine's marker."""
    for name in registered("simulators"):
        if name in ENGINE_MARKS:
            test = ENGINE_MARKS[name](test)
    return test


# The CLI as a fresh process of this interpreter: the `egbench` script on PATH may belong to another environment.
EGBENCH_CLI = [sys.executable, "-c", "from egbench.cli import main; main()"]


def egbench_command(*args: object) -> list[str]:
    """``egbench ARGS...`` as a subprocess command line."""
    return [*EGBENCH_CLI, *map(str, args)]


def sigint_as_in_a_terminal() -> None:
    """A ``preexec_fn``: SIGINT at its default in the child, as a terminal's foreground job has it. Tests started in
    the background (``nohup pytest … &``) pass SIGINT on as ignored, and Python then never raises KeyboardInterrupt."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def write_suite(path: Path, **fields) -> Path:
    """A small valid suite, with fields overridden, as YAML."""
    import yaml

    suite = {
        "name": "test",
        "seed": 7,
        "simulators": ["mujoco"],
        "grippers": ["parallel_jaw"],
        "generators": ["random"],
        "ik_solvers": ["analytic"],
        "object_sets": [{"name": "primitives", "count": 2}],
        "trials_per_object": 2,
        "overrides": {"hold_s": 1.0},
    }
    suite.update(fields)
    path.write_text(yaml.safe_dump(suite, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def one_torch_thread():
    """torch on one thread for a test module (the machine's cores are shared), restored afterwards."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)
