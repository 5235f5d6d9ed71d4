"""Generating a dataset: every (gripper, object, view) of a spec labelled into its own shard, in this process or
a pool; shards already on disk are skipped, so an interrupted run resumes."""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import multiprocessing
import os
import platform
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import egbench
from egbench.config.seeding import derive_seed
from egbench.dataset.labels import label_view
from egbench.dataset.shards import (
    FORMAT_VERSION,
    INDEX,
    MANIFEST,
    cloud_digest,
    read_manifest,
    read_meta,
    shard_path,
    write_json,
    write_shard,
)
from egbench.dataset.spec import LoadedSpec, View, expand_views, gripper_hashes, spec_from_data, spec_json
from egbench.errors import ConfigError, EgbenchError
from egbench.registry import Registry
from egbench.results.runner import completed_or_cancelled

MAX_SCENES = 2  # per worker; views are ordered so that those of one gripper run together


class ViewLabeller:
    """Grippers, objects and scenes of one process, built once and reused across views."""

    def __init__(self, loaded: LoadedSpec, set_options: dict[str, dict[str, Any]], registry: Registry | None = None):
        self.loaded = loaded
        self.set_options = set_options
        self.registry = registry or Registry.default()
        self.settings = loaded.settings
        self._grippers: dict[str, Any] = {}
        self._assets: dict[tuple[str, str], Any] = {}
        self._scenes: dict[str, Any] = {}

    def gripper(self, name: str):
        from egbench.hands.folders import resolve_gripper

        if name not in self._grippers:
            ref = next(r for r in self.loaded.spec.grippers if r.name == name)
            self._grippers[name] = resolve_gripper(self.registry, name, ref.path)
        return self._grippers[name]

    def asset(self, object_set: str, name: str):
        from egbench.objects.selection import open_object_set

        key = (object_set, name)
        if key not in self._assets:
            if len(self._assets) >= 4:
                self._assets.pop(next(iter(self._assets)))
            objects = open_object_set(self.registry, object_set, self.set_options[object_set], self.loaded.spec.seed)
            self._assets[key] = objects.load(name)
        return self._assets[key]

    def scene(self, gripper_name: str):
        if gripper_name not in self._scenes:
            while len(self._scenes) >= MAX_SCENES:
                self._scenes.pop(next(iter(self._scenes))).close()
            ref = self.loaded.spec.simulator
            cls = self.registry.get("simulators", ref.name)
            config_cls = getattr(cls, "Config", None)
            simulator = cls(config_cls.model_validate(ref.options)) if config_cls else cls()
            self._scenes[gripper_name] = simulator.make_scene(
                self.gripper(gripper_name), self.settings.camera.model_dump()
            )
        return self._scenes[gripper_name]

    def close(self) -> None:
        for scene in self._scenes.values():
            scene.close()
        self._scenes.clear()

    def label(self, view: View, out_dir: Path) -> dict[str, Any]:
        """Render, label and store one view; returns its index entry (plus timings)."""
        from egbench.geometry import apply
        from egbench.grasp.metrics import object_frame
        from egbench.grasp.pointcloud import farthest_point_sampling, sample_surface
        from egbench.interfaces import ObjectCloud
        from egbench.trial.observe import settle_and_observe

        start = time.perf_counter()
        gripper, asset = self.gripper(view.gripper), self.asset(view.object_set, view.object_name)
        observed, T_object_world = settle_and_observe(self.scene(view.gripper), asset, self.settings, view.seed)
        rendered = time.perf_counter()
        labels = self.loaded.spec.labels
        # Scores in the object's true frame (the protocol's gqs_centre), as the trial reports GQS: the same contacts
        # score the same from any view.
        centre, scale = object_frame(apply(T_object_world, asset.vertices), T_object_world, self.settings.gqs_centre)
        cloud = observed
        if labels.contacts_on == "complete":
            rng = np.random.default_rng(derive_seed(view.seed, "complete"))
            points, normals = sample_surface(asset.vertices, asset.faces, 8 * self.settings.cloud_points, rng)
            keep = farthest_point_sampling(points, self.settings.cloud_points, rng)
            cloud = ObjectCloud(apply(T_object_world, points[keep]), normals[keep] @ T_object_world[:3, :3].T)
        arrays: dict[str, np.ndarray] = {
            "points": observed.points.astype(np.float32),
            "normals": observed.normals.astype(np.float32),
            "T_object_world": T_object_world,
            "object_centre": centre,
            "object_scale": np.float64(scale),
        }
        counts: dict[str, int] = {"points": len(observed.points)}
        if len(observed.points) and len(cloud.points):
            if cloud is not observed:
                arrays["label_points"] = cloud.points.astype(np.float32)
                arrays["label_normals"] = cloud.normals.astype(np.float32)
            rng = np.random.default_rng(derive_seed(view.seed, "labels", view.gripper))
            scored, label_counts = label_view(gripper, cloud, centre, scale, labels, rng, observed)
            if cloud is not observed:
                scored.update(transfer_point_labels(observed.points, cloud.points, scored, labels.transfer_radius))
            arrays.update({k: _compact(v) for k, v in scored.items()})
            counts.update(label_counts)
        entry = {
            **dataclasses.asdict(view),
            "key": view.key,
            "shard": str(shard_path(Path("."), view.key)),
            "n_fingers": gripper.n_fingers,
            "gripper_content_hash": gripper.content_hash,
            "cloud_digest": cloud_digest(observed.points),
            "contacts_on": labels.contacts_on,
            "counts": counts,
        }
        write_shard(shard_path(out_dir, view.key), arrays, entry)
        return {**entry, "timings_s": {"render": rendered - start, "label": time.perf_counter() - rendered}}


def transfer_point_labels(
    observed: np.ndarray, label_points: np.ndarray, scored: dict[str, np.ndarray], radius: float
) -> dict[str, np.ndarray]:
    """Point-stage labels on the observed cloud from labels on the whole surface: per observed point, the positives
    with a contact within ``radius`` and the best GQS among them (the 5 mm of the paper's Top-k metric)."""
    from scipy.spatial import cKDTree

    count = np.zeros(len(observed), np.int32)
    best = np.zeros(len(observed), np.float32)
    for i, near in enumerate(cKDTree(label_points).query_ball_point(observed, radius)):
        if near:
            count[i] = scored["point_count"][near].sum()
            best[i] = scored["point_best_gqs"][near].max()
    return {"observed_point_count": count, "observed_point_best_gqs": best}


def _compact(value: np.ndarray) -> np.ndarray:
    """Scores as float32, point indices as int32: half the size, no loss that matters for labels."""
    value = np.asarray(value)
    if value.dtype == np.float64:
        return value.astype(np.float32)
    if value.dtype == np.int64:
        return value.astype(np.int32)
    return value


@dataclasses.dataclass
class GenerateSummary:
    total: int
    skipped: int
    generated: int
    seconds: float
    interrupted: bool = False


def manifest(loaded: LoadedSpec, registry: Registry, views: list[View]) -> dict[str, Any]:
    splits: dict[str, list[str]] = {}
    for v in views:
        names = splits.setdefault(v.split, [])
        if f"{v.object_set}/{v.object_name}" not in names:
            names.append(f"{v.object_set}/{v.object_name}")
    return {
        "format_version": FORMAT_VERSION,
        "egbench_version": egbench.__version__,
        "spec_hash": loaded.hash,
        "spec": spec_json(loaded),
        "seed": loaded.spec.seed,
        "gripper_content_hashes": gripper_hashes(loaded, registry),
        "protocol": loaded.settings.model_dump(mode="json"),
        "splits": splits,
        "views": len(views),
    }


_LABELLER: ViewLabeller | None = None


def _worker_init(
    spec: dict[str, Any], source: str, set_options: dict[str, dict[str, Any]], parent_pid: int | None = None
) -> None:
    import atexit

    from egbench.results.workers import die_with_parent

    if parent_pid is not None:
        die_with_parent(parent_pid)  # kill -9 of `data generate` leaves no worker labelling on
    global _LABELLER
    _LABELLER = ViewLabeller(spec_from_data(spec, source), set_options)
    atexit.register(_LABELLER.close)


def _worker_label(view: View, out_dir: str) -> dict[str, Any]:
    assert _LABELLER is not None
    return _LABELLER.label(view, Path(out_dir))


def generate(
    loaded: LoadedSpec,
    out_dir: Path,
    registry: Registry | None = None,
    workers: int | None = None,
    on_start: Callable[[int, int], None] | None = None,
    on_view: Callable[[dict[str, Any]], None] | None = None,
) -> GenerateSummary:
    """Label every view of a spec into ``out_dir``; views whose shard exists are skipped."""
    registry = registry or Registry.default()
    views, set_options = expand_views(loaded, registry)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    info = manifest(loaded, registry, views)
    if (out_dir / MANIFEST).is_file():
        old = read_manifest(out_dir)
        if (
            old.get("spec_hash") != info["spec_hash"]
            or old.get("gripper_content_hashes") != info["gripper_content_hashes"]
        ):
            raise ConfigError(
                f"{out_dir}: holds a dataset of another spec or other gripper folders (spec {old.get('spec_hash')}); "
                "use a new --out"
            )
    write_json(out_dir / MANIFEST, info)
    for stale in out_dir.rglob("*.tmp"):  # what a killed writer left half-written (shards appear by rename only)
        stale.unlink(missing_ok=True)
    todo = [v for v in views if not shard_path(out_dir, v.key).is_file()]
    summary = GenerateSummary(total=len(views), skipped=len(views) - len(todo), generated=0, seconds=0.0)
    if on_start:
        on_start(len(views), summary.skipped)
    workers = workers or loaded.spec.workers
    timings: list[dict[str, Any]] = []
    start = time.perf_counter()

    def finished(entry: dict[str, Any]) -> None:
        summary.generated += 1
        timings.append({"key": entry["key"], **entry.pop("timings_s")})
        if on_view:
            on_view(entry)

    try:
        if workers <= 1 or len(todo) <= 1:
            labeller = ViewLabeller(loaded, set_options, registry)
            try:
                for view in todo:
                    finished(labeller.label(view, out_dir))
            finally:
                labeller.close()
        else:
            ctx = multiprocessing.get_context("spawn")
            init = (spec_json(loaded), loaded.source, set_options, os.getpid())
            with cf.ProcessPoolExecutor(workers, mp_context=ctx, initializer=_worker_init, initargs=init) as pool:
                for future in completed_or_cancelled(pool.submit(_worker_label, v, str(out_dir)) for v in todo):
                    finished(future.result())
    except KeyboardInterrupt:
        summary.interrupted = True
    except cf.process.BrokenProcessPool as exc:
        write_index(out_dir, views)
        raise EgbenchError(
            f"{out_dir}: a labelling worker died ({exc}); every finished view is stored, run the same command again "
            "to generate the rest"
        ) from exc
    summary.seconds = time.perf_counter() - start
    write_index(out_dir, views)
    if timings:
        log = {
            "machine": platform.platform(),
            "workers": workers,
            "seconds": summary.seconds,
            "views": sorted(timings, key=lambda t: t["key"]),
        }
        write_json(out_dir / "generation_log.json", log)
    return summary


def write_index(out_dir: Path, views: list[View]) -> None:
    """One line per finished shard, in spec order, read back from the shards themselves."""
    entries = [read_meta(shard_path(out_dir, v.key)) for v in views if shard_path(out_dir, v.key).is_file()]
    write_json(out_dir / INDEX, entries, lines=True)
