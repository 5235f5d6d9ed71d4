"""Which plugin code made a stored trial: each row keeps the distribution, version and a hash of the source of the
plugins it ran (simulator, contact generator, IK solver, object set), and a resumed run compares them with what is
installed now. A trial made by other plugin code is stale: it runs again and its row is replaced.

Plugin options are not here: they are in the trial's spec, so a changed option or default is a new trial id. Gripper
and arm folders are in the spec too (their content hashes).
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path
from typing import Any

from egbench.registry import Registry
from egbench.trial.types import TrialSpec

# TrialSpec field -> registry kind, for the plugins a trial runs
TRIAL_PLUGINS = {
    "simulator": "simulators",
    "generator": "contact_generators",
    "ik_solver": "ik_solvers",
    "object_set": "object_sets",
}
KIND_WORDS = {
    "simulator": "simulator",
    "generator": "contact generator",
    "ik_solver": "IK solver",
    "object_set": "object set",
}


def source_files(obj: Any) -> list[Path]:
    """The Python source behind a plugin: every ``*.py`` of its top-level package (a helper module's change counts),
    or only its own module for a plugin inside egbench itself (the core changes with egbench's version)."""
    module = sys.modules.get(getattr(obj, "__module__", "") or "")
    if module is None or not getattr(module, "__file__", None):
        return []
    top = module.__name__.split(".")[0]
    package = sys.modules.get(top)
    if top == "egbench" or package is None or not getattr(package, "__path__", None):
        return [Path(module.__file__)]
    files: list[Path] = []
    for root in package.__path__:
        files += [p for p in Path(root).rglob("*.py") if "__pycache__" not in p.parts]
    return sorted(files)


def source_hash(files: list[Path]) -> str:
    digest = hashlib.sha256()
    for path in files:
        digest.update(path.name.encode())
        try:
            digest.update(path.read_bytes())
        except OSError:
            digest.update(b"?")
    return digest.hexdigest()[:12]


class Fingerprints:
    """Fingerprints of the plugins a registry holds, each computed once (the plugin is imported to find its source;
    a suite's run has imported it already to check its options)."""

    def __init__(self, registry: Registry):
        self.registry = registry
        self._cache: dict[tuple[str, str], dict[str, str]] = {}

    def plugin(self, kind: str, name: str) -> dict[str, str]:
        key = (kind, name)
        if key not in self._cache:
            info = self.registry.info(kind, name)
            self._cache[key] = {
                "name": name,
                "distribution": info.distribution,
                "version": info.version,
                "source": source_hash(source_files(self.registry.get(kind, name))),
            }
        return self._cache[key]

    def of(self, spec: TrialSpec) -> dict[str, dict[str, str]]:
        """What a trial's row stores: the fingerprint of each plugin it runs, by its TrialSpec field."""
        return {field: self.plugin(kind, getattr(spec, field)) for field, kind in TRIAL_PLUGINS.items()}


def changes(stored: dict[str, dict[str, str]], now: dict[str, dict[str, str]]) -> list[str]:
    """How the plugins of a stored trial differ from the installed ones, one phrase per plugin."""
    out = []
    for field, fp in now.items():
        old = stored.get(field)
        if old == fp:
            continue
        what = f"{KIND_WORDS[field]} {fp['name']!r}"
        if old is None:
            out.append(f"{what}: not recorded")
        elif (old.get("distribution"), old.get("version")) != (fp["distribution"], fp["version"]):
            new = (
                fp["version"]
                if old.get("distribution") == fp["distribution"]
                else f"{fp['distribution']} {fp['version']}"
            )
            out.append(f"{what}: {old.get('distribution')} {old.get('version')} → {new}")
        else:
            out.append(f"{what}: source changed ({fp['distribution']} {fp['version']})")
    return out
