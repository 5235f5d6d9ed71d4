"""One process's plugins, grippers, objects and scenes, built once and reused across its trials, and one trial run
with them (in this process or as a pool worker)."""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from egbench.config.presets import ProtocolSettings
from egbench.hands.arm import FLOATING, Arm
from egbench.hands.folders import resolve_arm, resolve_gripper
from egbench.hands.gripper import Gripper
from egbench.interfaces import Scene
from egbench.objects.asset import ObjectAsset
from egbench.objects.selection import open_object_set
from egbench.registry import Registry
from egbench.results.outcome import capture_error, trial_result
from egbench.results.recorder import record_trial
from egbench.trial.types import TrialResult, TrialSpec

MAX_SCENES = 2  # per worker; trials are sorted so that those sharing a scene run together


class WorkerContext:
    """Plugins, grippers, objects and scenes of one process, built once and reused across its trials."""

    def __init__(self, registry: Registry | None = None):
        self.registry = registry or Registry.default()
        self._cache: dict[tuple, Any] = {}

    def _cached(self, key: tuple, build: Callable[[], Any]) -> Any:
        if key not in self._cache:
            if key[0] == "scene":
                self._evict_scenes(keep=MAX_SCENES - 1)
            self._cache[key] = build()
        return self._cache[key]

    def _evict_scenes(self, keep: int) -> None:
        """Close the oldest scenes (each holds a compiled model and a GL context) beyond ``keep``."""
        scenes = [k for k in self._cache if k[0] == "scene"]
        for key in scenes[: max(0, len(scenes) - keep)]:
            self._cache.pop(key).close()

    def plugin(self, kind: str, name: str, options: dict[str, Any]) -> Any:
        """A plugin instance with these options, built once per process."""

        def build():
            cls = self.registry.get(kind, name)
            config_cls = getattr(cls, "Config", None)
            return cls(config_cls.model_validate(options)) if config_cls else cls()

        return self._cached((kind, name, json.dumps(options, sort_keys=True)), build)

    def close(self) -> None:
        """Close every scene this process built (renderers hold GL contexts)."""
        self._evict_scenes(keep=0)
        self._cache.clear()

    def arm(self, spec: TrialSpec) -> Arm | None:
        if spec.arm == FLOATING:
            return None

        return self._cached(("arm", spec.arm), lambda: resolve_arm(self.registry, spec.arm))

    def gripper(self, spec: TrialSpec) -> Gripper:
        path = spec.plugin_options.get("gripper", {}).get("path")
        return self._cached(("gripper", spec.gripper, path), lambda: resolve_gripper(self.registry, spec.gripper, path))

    def asset(self, spec: TrialSpec) -> ObjectAsset:
        options = spec.plugin_options["object_set"]
        object_set = self._cached(
            ("object_set", spec.object_set, json.dumps(options, sort_keys=True), spec.suite_seed),
            lambda: open_object_set(self.registry, spec.object_set, options, spec.suite_seed),
        )
        return self._cached(("asset", id(object_set), spec.object_name), lambda: object_set.load(spec.object_name))

    def scene(self, spec: TrialSpec, gripper: Gripper) -> Scene:
        """The trial's scene, built once per (arm, simulator and options, gripper, camera) and reused."""
        options = spec.plugin_options["simulator"]
        simulator = self.plugin("simulators", spec.simulator, options)
        arm = self.arm(spec)
        camera = spec.protocol["camera"]
        key = (
            "scene",
            spec.arm,
            spec.simulator,
            json.dumps(options, sort_keys=True),
            gripper.name,
            gripper.content_hash,
            json.dumps(camera, sort_keys=True),
        )
        return self._cached(
            key,
            lambda: (
                simulator.make_scene(gripper, camera) if arm is None else simulator.make_scene(gripper, camera, arm=arm)
            ),
        )

    def run(self, spec: TrialSpec, out_dir: Path | None, record: bool) -> TrialResult:
        return self.run_group([spec], out_dir, record)[0]

    def run_group(self, specs: list[TrialSpec], out_dir: Path | None, record: bool) -> list[TrialResult]:
        """One trial under each of its protocols (``specs`` differ in the protocol only; ``plan_group``): planned
        once, executed under each, one result per spec."""
        from egbench.trial.protocol import run_trials

        spec = specs[0]
        settings = [ProtocolSettings.model_validate({**s.protocol, **s.run_limits}) for s in specs]
        results: list[dict[str, Any]] = [{"timings_s": {}} for _ in specs]
        failures: list[Any] = [None] * len(specs)
        backend: dict[str, Any] = {}
        gripper = asset = None
        try:
            gripper = self.gripper(spec)
            options = spec.plugin_options
            asset = self.asset(spec)
            scene = self.scene(spec, gripper)
            generator = self.plugin("contact_generators", spec.generator, options["generator"])
            ik = self.plugin("ik_solvers", spec.ik_solver, options["ik_solver"])
            results = run_trials(specs, scene, gripper, asset, generator, ik, settings, record, self.arm(spec))
            backend = scene.info()
            failures = [r["failure"] for r in results]
        except Exception as exc:  # a trial's bug must not lose the suite: record it and go on
            results = [{"timings_s": {}} for _ in specs]
            failures = [capture_error(exc, r) for r in results]

        out = []
        for s, result, failure in zip(specs, results, failures, strict=True):
            recording = None
            if record and out_dir is not None and gripper is not None and asset is not None and "trace" in result:
                why = None if failure is None else str(failure)
                recording = record_trial(out_dir, s, gripper, asset, result, why)
            out.append(trial_result(s, result, failure, backend, recording))
        return out


def plan_key(spec: TrialSpec) -> str:
    """What a trial is but for its protocol's execution settings: trials with one key share one plan (a list
    ``protocol:``; ``egbench.config.presets.EXECUTION``)."""
    from egbench.config.presets import EXECUTION

    identity = json.loads(spec.canonical_json())
    identity.pop("run_limits")
    identity["protocol"] = {k: v for k, v in identity["protocol"].items() if k not in EXECUTION and k != "name"}
    return json.dumps(identity, sort_keys=True)


def plan_groups(specs: list[TrialSpec]) -> list[list[TrialSpec]]:
    """The specs as groups that share one plan, in the order their first members come."""
    groups: dict[str, list[TrialSpec]] = {}
    for spec in specs:
        groups.setdefault(plan_key(spec), []).append(spec)
    return list(groups.values())


_WORKER: WorkerContext | None = None


def die_with_parent(parent_pid: int) -> None:
    """Have the kernel kill this process when its parent dies, however it dies (kill -9 included), so no worker
    outlives its run; on Linux (prctl PR_SET_PDEATHSIG), elsewhere a no-op."""
    import ctypes
    import ctypes.util
    import signal
    import sys

    if not sys.platform.startswith("linux"):
        return
    libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
    PR_SET_PDEATHSIG = 1
    if libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG) failed")
    if os.getppid() != parent_pid:  # the parent died before the line above: nobody would kill us
        os._exit(1)


def worker_init(parent_pid: int | None = None) -> None:
    """A pool worker's initializer: dies with its parent, builds its context (closed when the process exits)."""
    import atexit

    global _WORKER
    if parent_pid is not None:
        die_with_parent(parent_pid)
    _WORKER = WorkerContext()
    atexit.register(_WORKER.close)


def worker_run(spec_json: str | list[str], out_dir: str | None, record: bool) -> TrialResult | list[TrialResult]:
    """One trial in a pool worker, with the context ``worker_init`` built; a list of specs is one plan group
    (``WorkerContext.run_group``) and gives a list of results."""
    assert _WORKER is not None
    where = Path(out_dir) if out_dir else None
    if isinstance(spec_json, list):
        return _WORKER.run_group([TrialSpec.from_json(s) for s in spec_json], where, record)
    return _WORKER.run(TrialSpec.from_json(spec_json), where, record)


def ray_worker_run(spec_json: str | list[str], out_dir: str | None, record: bool) -> TrialResult | list[TrialResult]:
    """One trial as a Ray task; the worker process builds its context on its first trial and keeps it (Ray reuses
    worker processes, so scenes are reused across its trials as in the pool)."""
    global _WORKER
    if _WORKER is None:
        import atexit

        _WORKER = WorkerContext()
        atexit.register(_WORKER.close)
    return worker_run(spec_json, out_dir, record)
