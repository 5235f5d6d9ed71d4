"""egbench: a plugin-based, multi-backend benchmark harness for multi-fingered grasp synthesis.

Where things live: ``config`` (suites, protocol presets, seeds), ``hands`` (gripper and arm folders, kinematics,
couplings, closed loops, workspaces), ``grasp`` (contact candidates, reachability, quality metrics, point clouds),
``trial`` (the trial protocol, one module a step), ``backend`` (the scene kit simulator plugins build on, and their
conformance checks), ``results`` (runner, store, recordings, reports), ``dataset`` (ground-truth contact sets),
``objects`` (object sets), ``cli``. The plugin interfaces are in ``interfaces``; ``registry`` finds plugins.

What a plugin author needs is importable from here (``from egbench import ContactSet, Gripper``), lazily: importing
this package imports no simulator, no torch and no rerun, and nothing heavier than the standard library until a
name is used.
"""

from __future__ import annotations

import importlib
from importlib.metadata import PackageNotFoundError, version
from typing import Any

try:
    __version__ = version("egbench")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

_EXPORTS = {
    "interfaces": [
        "ContactGenerator",
        "ContactSet",
        "FingerContacts",
        "GraspPlan",
        "IKSolver",
        "ObjectCloud",
        "ObjectSet",
        "PointScores",
        "Proposals",
        "Scene",
        "Simulator",
    ],
    "objects.asset": ["ObjectAsset"],
    "hands.gripper": ["Gripper"],
    "hands.arm": ["Arm"],
    "trial.types": ["FailureReason", "TrialResult", "TrialSpec"],
    "errors": ["ConfigError", "EgbenchError", "PluginLoadError", "SimulatorUnavailableError"],
    "registry": ["Registry"],
}
_MODULE_OF = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = ["__version__", *_MODULE_OF]


def __getattr__(name: str) -> Any:
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module 'egbench' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"egbench.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
