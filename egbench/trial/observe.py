"""A trial's view: the object dropped, settled and seen by the depth camera as a segmented cloud with normals."""

from __future__ import annotations

import numpy as np

from egbench.config.presets import ProtocolSettings
from egbench.grasp.pointcloud import estimate_normals, farthest_point_sampling
from egbench.interfaces import ObjectCloud, Scene
from egbench.objects.asset import ObjectAsset
from egbench.trial.placement import random_object_pose
from egbench.trial.timing import timed


def settle(scene: Scene, settings: ProtocolSettings) -> None:
    elapsed = 0.0
    while elapsed < settings.settle_max_s:
        scene.step(0.1)
        elapsed += 0.1
        if elapsed >= 0.3 and scene.object_speed() < settings.settle_speed:
            break


def observe(scene: Scene, settings: ProtocolSettings, rng: np.random.Generator) -> ObjectCloud:
    """Segmented depth points → normals (PCA, towards the camera) → farthest point sampling."""
    points, camera = scene.observe_points()
    if len(points) > 4 * settings.cloud_points:
        points = points[rng.choice(len(points), 4 * settings.cloud_points, replace=False)]
    if len(points) < 16:
        return ObjectCloud(points=np.zeros((0, 3)), normals=np.zeros((0, 3)))
    keep = farthest_point_sampling(points, settings.cloud_points, rng)
    normals = estimate_normals(points, k=16, viewpoint=camera, at=keep)
    return ObjectCloud(points=points[keep], normals=normals)


def settle_and_observe(
    scene: Scene, asset: ObjectAsset, settings: ProtocolSettings, seed: int, timings: dict[str, float] | None = None
) -> tuple[ObjectCloud, np.ndarray]:
    """A trial's view for a seed: the seeded drop pose, settling, the observed cloud and the settled object pose.

    Datasets render their views through this too, so a stored view and a trial with the same seed see the same cloud.
    The scene simulates the asset with the protocol's ``object_mass``.
    """
    timings = {} if timings is None else timings
    scene_rng = np.random.default_rng(seed)
    with timed(timings, "settle"):
        _place_and_settle(scene, asset, settings, scene_rng)
    with timed(timings, "observe"):
        cloud = observe(scene, settings, scene_rng)
        T_object_world = scene.object_pose()
    return cloud, T_object_world


def _place_and_settle(scene: Scene, asset: ObjectAsset, settings: ProtocolSettings, rng: np.random.Generator) -> None:
    scene.load_object(asset.with_protocol_mass(settings.object_mass))
    scene.place_object(random_object_pose(asset, settings, rng))
    settle(scene, settings)


def settle_placement(scene: Scene, asset: ObjectAsset, settings: ProtocolSettings, seed: int) -> None:
    """The scene put back where ``settle_and_observe`` left it for this seed (the object reloaded, dropped in the
    same pose and settled again; the engine's own state rebuilt as on any load), without observing: another
    protocol, or another force direction, executes the same plan from the same start."""
    _place_and_settle(scene, asset, settings, np.random.default_rng(seed))
