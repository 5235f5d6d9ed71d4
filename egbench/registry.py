"""Name → plugin registry over entry-point groups, lazy and with provenance.

Listing reads entry-point metadata only; ``get`` imports the one plugin asked for and caches it. A plugin that
fails to import is reported by name, distribution and original error, and never breaks the others.
"""

from __future__ import annotations

import dataclasses
import difflib
import importlib.metadata as md
import importlib.util
import os
import re
from collections.abc import Iterable
from typing import Any

from egbench.errors import ConfigError, PluginLoadError, UnknownPluginError

GROUPS: dict[str, str] = {
    "simulators": "egbench.simulators",
    "grippers": "egbench.grippers",
    "contact_generators": "egbench.contact_generators",
    "ik_solvers": "egbench.ik_solvers",
    "object_sets": "egbench.object_sets",
    "arms": "egbench.arms",
}

# What a suite accepts as a plugin name (an entry point named otherwise is listed, marked invalid, and never usable).
PLUGIN_NAME = r"^[a-z][a-z0-9_]*$"

# The distribution that usually provides a plugin, for the "is it installed?" hint.
_KNOWN_DISTRIBUTIONS = {"pybullet": "egbench-pybullet", "sapien": "egbench-sapien", "pssn": "egbench-pssn"}

# The extra of egbench (pyproject's optional-dependencies) that provides each top-level import a plugin may lack.
EXTRA_MODULES: dict[str, tuple[str, ...]] = {
    "mujoco": ("mujoco",),
    "pybullet": ("pybullet", "pybullet_data"),
    "sapien": ("sapien",),
    "learning": ("torch", "torchrl", "tensordict", "gymnasium"),
    "ray": ("ray",),
    "fast": ("numba",),  # no plugin needs it: farthest point sampling runs compiled where it is installed
}
_EXTRA_OF_MODULE = {module: extra for extra, modules in EXTRA_MODULES.items() for module in modules}


def install_hint(extra: str) -> str:
    return f"pip install 'egbench[{extra}]'"


def extra_for_import_error(exc: BaseException | None) -> str | None:
    """The extra that provides the module a ``ModuleNotFoundError`` (or its cause) names, if egbench has one."""
    while exc is not None:
        if isinstance(exc, ModuleNotFoundError) and exc.name:
            return _EXTRA_OF_MODULE.get(exc.name.split(".")[0])
        exc = exc.__cause__
    return None


def _installed(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):  # a module set to None in sys.modules, a broken package
        return False


@dataclasses.dataclass(frozen=True)
class Requirement:
    """One module a plugin declares in ``requires``: ``"module"`` or ``"module install hint"``. A module that an extra
    of egbench provides gets that extra's install command as its hint."""

    module: str
    hint: str
    extra: str | None

    @staticmethod
    def parse(text: str) -> Requirement:
        module, _, hint = text.partition(" ")
        extra = _EXTRA_OF_MODULE.get(module.split(".")[0])
        return Requirement(module, hint or (install_hint(extra) if extra else ""), extra)

    def __str__(self) -> str:
        return f"{self.module} ({self.hint})" if self.hint else self.module


@dataclasses.dataclass(frozen=True)
class PluginInfo:
    name: str
    group: str
    value: str
    distribution: str
    version: str

    @staticmethod
    def from_entry_point(ep: md.EntryPoint) -> PluginInfo:
        dist = ep.dist
        return PluginInfo(
            name=ep.name,
            group=ep.group,
            value=ep.value,
            distribution=dist.name if dist is not None else "?",
            version=dist.version if dist is not None else "?",
        )


class Registry:
    """Plugins of every group. Built from an injectable list of entry points so tests need no global state."""

    def __init__(self, entry_points: Iterable[md.EntryPoint] | None = None, disabled: Iterable[str] = ()):
        if entry_points is None:
            entry_points = [ep for group in GROUPS.values() for ep in md.entry_points(group=group)]
        self._disabled = set(disabled)
        self._entry_points: dict[str, dict[str, md.EntryPoint]] = {g: {} for g in GROUPS}
        self.conflicts: list[str] = []
        self._conflicting: set[tuple[str, str]] = set()
        group_by_value = {v: k for k, v in GROUPS.items()}
        for ep in entry_points:
            kind = group_by_value.get(ep.group)
            if kind is None or ep.name in self._disabled:
                continue
            existing = self._entry_points[kind].get(ep.name)
            if existing is not None:
                first, second = PluginInfo.from_entry_point(existing), PluginInfo.from_entry_point(ep)
                if first.distribution != second.distribution:
                    self.conflicts.append(
                        f"{kind} plugin {ep.name!r} is declared by both {first.distribution} and "
                        f"{second.distribution}; uninstall one of them"
                    )
                    self._conflicting.add((kind, ep.name))
                continue  # the same distribution seen twice on sys.path: keep the first
            self._entry_points[kind][ep.name] = ep
        self._loaded: dict[tuple[str, str], Any] = {}

    @staticmethod
    def default() -> Registry:
        disabled = [n.strip() for n in os.environ.get("EGBENCH_DISABLE_PLUGINS", "").split(",") if n.strip()]
        return Registry(disabled=disabled)

    def names(self, kind: str) -> list[str]:
        return sorted(self._entry_points[_check_kind(kind)])

    def info(self, kind: str, name: str) -> PluginInfo:
        return PluginInfo.from_entry_point(self._entry_point(kind, name))

    def all_info(self) -> list[PluginInfo]:
        return [self.info(kind, name) for kind in GROUPS for name in self.names(kind)]

    def check_name(self, kind: str, name: str) -> None:
        self._entry_point(kind, name)

    def get(self, kind: str, name: str) -> Any:
        """Import and return the object an entry point names (a class, factory or gripper folder)."""
        key = (kind, name)
        if key in self._conflicting:
            raise PluginLoadError(next(c for c in self.conflicts if f"plugin {name!r}" in c and c.startswith(kind)))
        if key in self._loaded:
            return self._loaded[key]
        ep = self._entry_point(kind, name)
        info = PluginInfo.from_entry_point(ep)
        try:
            obj = ep.load()
        except Exception as exc:
            extra = extra_for_import_error(exc)
            hint = f" (it needs the {extra} extra: {install_hint(extra)})" if extra else ""
            raise PluginLoadError(
                f"{kind} plugin {name!r} ({info.distribution} {info.version}, {ep.value}) failed to load: "
                f"{type(exc).__name__}: {exc}{hint}"
            ) from exc
        _validate(kind, name, info, obj)
        self._loaded[key] = obj
        return obj

    def load_status(self, kind: str, name: str) -> str:
        """One path for every plugin, built-in or not: it loads, or the import it failed on names an extra; it
        loaded, and what it declares in ``requires`` is installed, or the missing modules name their extra."""
        if not re.match(PLUGIN_NAME, name):
            return f"invalid name: suites accept only {PLUGIN_NAME} (rename the entry point)"
        try:
            self.get(kind, name)
        except PluginLoadError as exc:
            if extra := extra_for_import_error(exc):
                missing = ", ".join(m for m in EXTRA_MODULES[extra] if not _installed(m))
                return f"needs the {extra} extra ({missing} missing): {install_hint(extra)}"
            return f"failed: {exc.__cause__!r}" if exc.__cause__ else f"failed: {exc}"
        missing = self.missing_requirements(kind, name)
        extras = {r.extra for r in missing}
        if len(extras) == 1 and (extra := extras.pop()) is not None:
            return f"needs the {extra} extra ({', '.join(r.module for r in missing)} missing): {install_hint(extra)}"
        if missing:
            return f"missing: {', '.join(map(str, missing))}"
        return "ok"

    def missing_requirements(self, kind: str, name: str) -> list[Requirement]:
        """What a loaded plugin declares it imports when first used (its ``requires``) and is not installed: a
        plugin that lists fine but cannot run."""
        plugin = self.get(kind, name)
        requirements = [Requirement.parse(text) for text in getattr(plugin, "requires", ())]
        return [r for r in requirements if not _installed(r.module)]

    def check_requirements(self, kind: str, name: str, where: str = "") -> None:
        """A one-line ``PluginLoadError`` for a plugin whose declared dependencies are not installed."""
        if missing := self.missing_requirements(kind, name):
            raise PluginLoadError(
                f"{where + ' ' if where else ''}{kind[:-1].replace('_', ' ')} {name!r} needs "
                f"{', '.join(map(str, missing))}, which is not installed"
            )

    def _entry_point(self, kind: str, name: str) -> md.EntryPoint:
        eps = self._entry_points[_check_kind(kind)]
        if name in eps:
            return eps[name]
        known = sorted(n for n in eps if re.match(PLUGIN_NAME, n))
        hint = difflib.get_close_matches(name, known, n=1)
        did_you_mean = f" Did you mean {hint[0]!r}?" if hint else ""
        installed = f" Is {_KNOWN_DISTRIBUTIONS[name]} installed?" if name in _KNOWN_DISTRIBUTIONS else ""
        disabled = " (disabled by EGBENCH_DISABLE_PLUGINS)" if name in self._disabled else ""
        raise UnknownPluginError(
            f"unknown {kind[:-1].replace('_', ' ')} {name!r}{disabled}; known: "
            f"{', '.join(known) or '(none)'}.{did_you_mean}{installed}"
        )


def _check_kind(kind: str) -> str:
    if kind not in GROUPS:
        raise ConfigError(f"unknown plugin kind {kind!r}; known: {', '.join(GROUPS)}")
    return kind


_REQUIRED_METHODS = {
    "simulators": ("make_scene",),
    "contact_generators": ("propose",),
    "ik_solvers": ("solve",),
    "object_sets": ("list_objects", "load"),
}


def _validate(kind: str, name: str, info: PluginInfo, obj: Any) -> None:
    """Reject a plugin that lacks its group's methods when it is loaded, not in trial 3,000."""
    if kind in ("grippers", "arms"):
        return  # a folder (Traversable or path); its YAML is validated when it is opened
    missing = [m for m in _REQUIRED_METHODS[kind] if not callable(getattr(obj, m, None))]
    if missing:
        raise PluginLoadError(
            f"{kind} plugin {name!r} from {info.distribution} {info.version} ({info.value}) lacks {', '.join(missing)}"
        )
