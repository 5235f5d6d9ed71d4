"""``egbench export clouds``: the clouds a suite's trials see, for working on a plugin offline.

A trial's cloud depends on its simulator, gripper scene, object and seed, not on its generator or IK solver, so one
cloud is written per (simulator, gripper, arm, object set, object, trial index): settled and observed exactly as
``run_trial`` does (``egbench.trial.observe.settle_and_observe``, the same seed), so the same seeds give the same
clouds as the trials. ``egbench.testing.load_clouds`` reads them back.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from pathlib import Path

import numpy as np

from egbench.config.presets import ProtocolSettings
from egbench.config.suite import LoadedSuite, expand
from egbench.registry import Registry
from egbench.trial.types import TrialSpec

INDEX = "index.json"


def _scene_key(spec: TrialSpec) -> str:
    options = spec.plugin_options
    key = [spec.simulator, options.get("simulator"), spec.gripper, options.get("gripper"), spec.arm]
    key += [spec.object_set, options.get("object_set"), spec.object_name, spec.trial_index, spec.seed, spec.protocol]
    return json.dumps(key, sort_keys=True)


def cloud_groups(specs: list[TrialSpec]) -> dict[str, list[TrialSpec]]:
    """The suite's trials by the cloud they see, in suite order."""
    groups: dict[str, list[TrialSpec]] = {}
    for spec in specs:
        groups.setdefault(_scene_key(spec), []).append(spec)
    return groups


def export_clouds(
    loaded: LoadedSuite,
    out_dir: Path,
    registry: Registry | None = None,
    limit: int | None = None,
    on_cloud: Callable[[str, int], None] | None = None,
) -> list[dict]:
    """Write each distinct trial cloud of a suite to ``out_dir`` as ``<name>.npz`` (``points``, ``normals``,
    ``T_object_world``) and an ``index.json`` naming its trials; returns the index entries."""
    from egbench.results.workers import WorkerContext
    from egbench.trial.observe import settle_and_observe

    registry = registry or Registry.default()
    groups = cloud_groups(expand(loaded, registry))
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    context = WorkerContext(registry)
    entries = []
    try:
        for key, specs in list(groups.items())[:limit]:
            spec = specs[0]
            settings = ProtocolSettings.model_validate({**spec.protocol, **spec.run_limits})
            gripper = context.gripper(spec)
            asset = context.asset(spec)
            scene = context.scene(spec, gripper)
            cloud, T_object_world = settle_and_observe(scene, asset, settings, spec.seed)
            digest = hashlib.sha256(key.encode()).hexdigest()[:8]
            obj = spec.object_name.replace("/", "-")
            name = f"{spec.simulator}.{spec.gripper}.{spec.arm}.{spec.object_set}-{obj}.{spec.trial_index:03d}.{digest}"
            np.savez_compressed(
                out_dir / f"{name}.npz", points=cloud.points, normals=cloud.normals, T_object_world=T_object_world
            )
            entries.append(
                {
                    "file": f"{name}.npz",
                    "simulator": spec.simulator,
                    "gripper": spec.gripper,
                    "arm": spec.arm,
                    "object_set": spec.object_set,
                    "object_name": spec.object_name,
                    "trial_index": spec.trial_index,
                    "seed": spec.seed,
                    "points": len(cloud.points),
                    "observed_at_s": scene.time,
                    "trial_ids": [s.trial_id for s in specs],
                    "spec": json.loads(spec.canonical_json()),
                }
            )
            if on_cloud:
                on_cloud(name, len(cloud.points))
    finally:
        context.close()
    index = {"suite": loaded.suite.name, "suite_hash": loaded.hash, "clouds": entries}
    (out_dir / INDEX).write_text(json.dumps(index, indent=1, sort_keys=True))
    return entries
