"""Conformance checks for every plugin kind, one call each from a plugin's own test file (``egbench.testing``):
``check_contact_generator``, ``check_ik_solver``, ``check_simulator``, ``check_object_set``, ``check_gripper_folder``.

Each raises ``AssertionError`` naming what is wrong, with the numbers, and returns what it measured. They hold a
plugin to what a trial does with it: generator and solver output goes through the same boundary checks a trial
applies (``egbench.trial.checks``), on clouds made the way a trial's are seen (or clouds exported from a suite with
``egbench export clouds``). The built-in plugins' tests are the same calls.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from egbench.backend.conformance import CONFORMANCE_GRIPPERS, check_backend, conformance_objects, resting_pose
from egbench.config.presets import ProtocolSettings
from egbench.errors import ConfigError
from egbench.geometry import apply, make_transform
from egbench.hands.gripper import LOOP_TOLERANCE, Gripper
from egbench.interfaces import ContactSet, ObjectCloud
from egbench.objects.asset import ObjectAsset
from egbench.trial.checks import InvalidPluginOutput, check_contact_sets, check_plan

GripperLike = str | Path | Gripper


def _gripper(g: GripperLike) -> Gripper:
    if isinstance(g, Gripper):
        return g
    from egbench.hands.folders import gripper_by_name_or_folder

    return gripper_by_name_or_folder(str(g))


def _sphere() -> ObjectAsset:
    from egbench.objects.primitives import PrimitiveObjectSet, PrimitivesConfig

    config = PrimitivesConfig(count=3, shapes=["sphere"], min_size=0.06, max_size=0.06)
    return PrimitiveObjectSet(config, seed=0).load("sphere_002")


def view_cloud(asset: ObjectAsset, T_object_world: np.ndarray, eye: np.ndarray, n_points: int, seed: int = 0):
    """What a depth camera at ``eye`` sees of a convex object at this pose: surface points facing the camera and
    above the table, farthest-point sampled to ``n_points``, with their exact outward normals (world frame)."""
    import trimesh

    from egbench.grasp.pointcloud import farthest_point_sampling

    mesh = trimesh.Trimesh(asset.vertices, asset.faces, process=False)
    points, faces = trimesh.sample.sample_surface(mesh, 16 * n_points, seed=seed)
    p_world = apply(T_object_world, points)
    n_world = mesh.face_normals[faces] @ T_object_world[:3, :3].T
    seen = (np.einsum("ij,ij->i", n_world, eye - p_world) > 0) & (p_world[:, 2] > 1e-3)
    p_world, n_world = p_world[seen], n_world[seen]
    keep = farthest_point_sampling(p_world, n_points, np.random.default_rng(seed))
    return ObjectCloud(points=p_world[keep], normals=n_world[keep] / np.linalg.norm(n_world[keep], axis=1)[:, None])


def kit_clouds(n_points: int = 1024, seed: int = 0) -> list[tuple[str, ObjectCloud]]:
    """The kit's clouds: a 5 cm box, a 6 cm cylinder and a 6 cm sphere at rest on the table where a trial puts its
    object, turned by a seeded yaw, seen from the protocol's camera. Real clouds of a suite: ``load_clouds``."""
    from scipy.spatial.transform import Rotation

    eye = np.array(ProtocolSettings().camera.eye)
    rng = np.random.default_rng(seed)
    out = []
    for asset in (*conformance_objects(), _sphere()):
        T = resting_pose(asset)
        T = T @ make_transform(Rotation.from_euler("z", rng.uniform(0, 2 * np.pi)).as_matrix(), np.zeros(3))
        out.append((asset.name, view_cloud(asset, T, eye, n_points, seed)))
    return out


def _clouds(clouds: Iterable[Any] | None) -> list[tuple[str, ObjectCloud]]:
    if clouds is None:
        return kit_clouds()
    named = []
    for i, c in enumerate(clouds):
        if isinstance(c, ObjectCloud):
            named.append((f"cloud {i}", c))
        elif isinstance(c, tuple):
            named.append(c)
        else:  # an ExportedCloud
            named.append((c.name, c.cloud))
    return named


def _same_sets(a: list[ContactSet], b: list[ContactSet]) -> bool:
    return len(a) == len(b) and all(
        np.array_equal(x.points, y.points) and np.array_equal(x.normals, y.normals) and x.score == y.score
        for x, y in zip(a, b, strict=True)
    )


def check_contact_generator(
    generator: Any,
    grippers: Sequence[GripperLike] = CONFORMANCE_GRIPPERS,
    *,
    clouds: Iterable[Any] | None = None,
    seed: int = 0,
    surface_tolerance: float = 0.005,
    require_sets: bool = True,
) -> dict[str, dict[str, Any]]:
    """A contact generator's ``propose`` on each gripper and cloud (``kit_clouds()`` unless given): its output
    passes the trial's boundary check (a list of ``ContactSet``, one finite point and unit normal per finger, a
    finite score), the same rng seed gives the same sets, the cloud is left as it was, every contact lies within
    ``surface_tolerance`` of the cloud (of ``generator.input_cloud(cloud)`` where the generator has one: the cloud
    it plans on, e.g. completed by its unseen side), and (``require_sets``) some cloud gives each gripper at least
    one set.
    Returns, per gripper, the sets per cloud and the largest distance of a contact from the cloud."""
    from scipy.spatial import cKDTree

    results = {}
    for g in grippers:
        gripper = _gripper(g)
        counts: dict[str, int] = {}
        worst = 0.0
        for name, cloud in _clouds(clouds):
            before = (cloud.points.copy(), cloud.normals.copy())
            where = f"{type(generator).__name__} on {gripper.name}, {name}"
            try:
                sets = check_contact_sets(generator.propose(cloud, gripper, np.random.default_rng(seed)), gripper)
            except InvalidPluginOutput as exc:
                raise AssertionError(f"{where}: {exc}") from None
            assert np.array_equal(cloud.points, before[0]) and np.array_equal(cloud.normals, before[1]), (
                f"{where}: propose changed the cloud it was given"
            )
            again = check_contact_sets(generator.propose(cloud, gripper, np.random.default_rng(seed)), gripper)
            assert _same_sets(sets, again), f"{where}: the same rng seed gave other sets (take randomness from rng)"
            if sets:
                # a generator that completes the cloud (egbench.grasp.completion) says on what it planned
                planned = generator.input_cloud(cloud) if hasattr(generator, "input_cloud") else cloud
                tree = cKDTree(planned.points)
                far = max(float(tree.query(s.points)[0].max()) for s in sets)
                assert far <= surface_tolerance, (
                    f"{where}: a contact is {far * 1000:.1f} mm from the cloud"
                    f"{'' if planned is cloud else ' it planned on (input_cloud)'} "
                    f"(tolerance {surface_tolerance * 1000:g} mm)"
                )
                worst = max(worst, far)
            counts[name] = len(sets)
        if require_sets:
            assert sum(counts.values()) > 0, f"{type(generator).__name__} proposed no set for {gripper.name}"
        results[gripper.name] = {"sets": counts, "max_surface_distance_m": worst}
    return results


def _kit_sets(gripper: Gripper, cloud: ObjectCloud, seed: int, k: int) -> list[ContactSet]:
    """Contact sets to hand a solver: the built-in ``random`` generator's best ``k`` on the cloud."""
    from egbench_random.generator import RandomConfig, RandomContactGenerator

    generator = RandomContactGenerator(RandomConfig(candidates=8192, top_k=k))
    return generator.propose(cloud, gripper, np.random.default_rng(seed))


def check_ik_solver(
    solver: Any,
    grippers: Sequence[GripperLike] = CONFORMANCE_GRIPPERS,
    *,
    clouds: Iterable[Any] | None = None,
    sets_per_cloud: int = 3,
    seed: int = 0,
    model_tolerance: float = 1e-3,
    min_reachable: int = 1,
) -> dict[str, dict[str, Any]]:
    """An IK solver's ``solve`` on ranked contact sets (the ``random`` generator's best ``sets_per_cloud`` on each
    cloud, ``kit_clouds()`` unless given): every plan passes the trial's boundary check (shapes, a finite rigid
    palm pose, a unit approach, actuators within range); ``targets_world`` are the contacts in some finger order;
    ``predicted_tips_world`` is the gripper's kinematic model at the plan's pose and actuators and
    ``residual_per_finger`` its distance to the targets, both to ``model_tolerance``; the same input gives the same
    plan; at least ``min_reachable`` plans per gripper are reachable. Returns, per gripper, plans and reachable."""
    results = {}
    for g in grippers:
        gripper = _gripper(g)
        plans = reachable = 0
        worst_model = 0.0
        for name, cloud in _clouds(clouds):
            for i, contacts in enumerate(_kit_sets(gripper, cloud, seed, sets_per_cloud)):
                where = f"{type(solver).__name__} on {gripper.name}, {name}, set {i}"
                try:
                    plan = check_plan(solver.solve(gripper, contacts, cloud), gripper)
                    again = check_plan(solver.solve(gripper, contacts, cloud), gripper)
                except InvalidPluginOutput as exc:
                    raise AssertionError(f"{where}: {exc}") from None
                for field in ("T_palm_world", "actuators", "targets_world", "residual_per_finger"):
                    assert np.array_equal(getattr(plan, field), getattr(again, field)), (
                        f"{where}: the same contacts gave another {field}"
                    )
                gaps = np.linalg.norm(plan.targets_world[:, None] - contacts.points[None], axis=2)
                order = gaps.argmin(axis=1)
                assert gaps.min(axis=1).max() < 1e-6 and len(set(order.tolist())) == gripper.n_fingers, (
                    f"{where}: targets_world is not the contact points in a finger order"
                )
                model = apply(plan.T_palm_world, gripper.fingertips_palm(plan.actuators[None])[0])
                off = float(np.linalg.norm(model - plan.predicted_tips_world, axis=1).max())
                assert off <= model_tolerance, (
                    f"{where}: predicted_tips_world is {off * 1000:.2f} mm from the gripper model at the plan"
                )
                residual = np.linalg.norm(plan.predicted_tips_world - plan.targets_world, axis=1)
                assert np.abs(residual - plan.residual_per_finger).max() <= model_tolerance, (
                    f"{where}: residual_per_finger is not the predicted tips' distance to the targets"
                )
                worst_model = max(worst_model, off)
                plans += 1
                reachable += int(plan.reachable)
        assert plans > 0, f"the kit found no contact sets for {gripper.name} to give {type(solver).__name__}"
        assert reachable >= min_reachable, (
            f"{type(solver).__name__} reached {reachable} of {plans} plans on {gripper.name} (needs {min_reachable})"
        )
        results[gripper.name] = {"plans": plans, "reachable": reachable, "max_model_error_m": worst_model}
    return results


def check_simulator(
    simulator: Any, grippers: Sequence[GripperLike] = CONFORMANCE_GRIPPERS, **kwargs: Any
) -> dict[str, dict[str, Any]]:
    """``check_backend`` (every scene check: clock, kinematics, servos, contacts, determinism, order independence)
    on each gripper; keyword arguments go to it (``name=``, ``arm=``, tolerances). Returns its results by gripper."""
    results = {}
    for g in grippers:
        gripper = _gripper(g)
        results[gripper.name] = check_backend(simulator, gripper, **kwargs)
    return results


def _construct(cls: type, seed: int) -> Any:
    config_cls = getattr(cls, "Config", None)
    config = config_cls() if config_cls is not None else None
    if config is not None:
        assert config_cls.model_validate(config.model_dump(mode="json")) == config, (
            f"{cls.__name__}.Config does not accept its own JSON dump (workers rebuild it from that)"
        )
    return cls(config, seed)


def check_object_set(object_set: Any, *, sample: int = 3, seed: int = 0) -> dict[str, Any]:
    """An object set (a class, built as ``cls(Config(), seed)``, or an instance): ``list_objects`` gives unique
    names, the same each call (and from a second instance of a class); the first ``sample`` objects load as
    ``ObjectAsset`` with finite (V, 3) vertices, (F, 3) faces indexing them, a positive mass and friction and a size
    between 5 mm and 1 m, the same twice; an unknown name raises ``ConfigError``. Returns the names and extents."""
    first = _construct(object_set, seed) if isinstance(object_set, type) else object_set
    second = _construct(object_set, seed) if isinstance(object_set, type) else object_set
    kind = type(first).__name__
    names = first.list_objects()
    assert isinstance(names, list) and names and all(isinstance(n, str) for n in names), (
        f"{kind}.list_objects() must return a non-empty list of names, got {names!r:.80}"
    )
    assert len(set(names)) == len(names), f"{kind}.list_objects() repeats names"
    assert first.list_objects() == names == second.list_objects(), f"{kind}.list_objects() is not stable"
    extents = {}
    for name in names[:sample]:
        asset = first.load(name)
        assert isinstance(asset, ObjectAsset), f"{kind}.load({name!r}) returned {type(asset).__name__}"
        v, f = np.asarray(asset.vertices), np.asarray(asset.faces)
        assert v.ndim == 2 and v.shape[1] == 3 and len(v) >= 4 and np.isfinite(v).all(), (
            f"{kind}.load({name!r}): vertices must be finite (V, 3), got shape {v.shape}"
        )
        assert f.ndim == 2 and f.shape[1] == 3 and np.issubdtype(f.dtype, np.integer), (
            f"{kind}.load({name!r}): faces must be (F, 3) integers, got {f.shape} {f.dtype}"
        )
        assert f.min() >= 0 and f.max() < len(v), f"{kind}.load({name!r}): a face indexes a missing vertex"
        assert np.isfinite(asset.mass) and asset.mass > 0, f"{kind}.load({name!r}): mass {asset.mass}"
        assert np.isfinite(asset.friction) and asset.friction > 0, f"{kind}.load({name!r}): friction {asset.friction}"
        size = float(asset.extents.max())
        assert 0.005 <= size <= 1.0, f"{kind}.load({name!r}): {size:.3g} m across (metres? 5 mm to 1 m)"
        again = second.load(name)
        assert np.array_equal(again.vertices, asset.vertices) and again.mass == asset.mass, (
            f"{kind}.load({name!r}) gave another object the second time (seed it from name_seed(seed, name))"
        )
        extents[name] = asset.extents.tolist()
    unknown = "no_such_object_" + "x" * 8
    try:
        first.load(unknown)
    except ConfigError:
        pass
    else:
        raise AssertionError(f"{kind}.load({unknown!r}) must raise egbench.errors.ConfigError")
    return {"objects": len(names), "extents_m": extents}


def check_gripper_folder(folder: str | Path, *, simulator: Any = None, rows: int = 256) -> dict[str, Any]:
    """A gripper folder (``gripper.yaml`` and its URDF): it loads (a bad field raises ``ConfigError`` naming it);
    the open actuator values are within range; the model's fingertips are finite and its pad normals unit over a
    ``rows``-row workspace sample, every fingertip moves with the actuators (> 1 mm), closed loops close; with
    ``simulator``, ``check_backend`` on it too. Returns the fingers, actuators and workspace extents."""
    from egbench.hands.workspace import fingertip_workspace

    gripper = Gripper.load(folder)
    lo, hi = gripper.actuator_ranges.T
    opened = gripper.open_actuators
    assert ((opened >= lo) & (opened <= hi)).all(), f"{gripper.name}: an actuator's open value is outside its range"
    ws = fingertip_workspace(gripper, rows=rows)
    assert np.isfinite(ws.tips_palm).all(), f"{gripper.name}: the model gives non-finite fingertips"
    normals = gripper.fingertip_normals_palm(ws.actuators[:16])
    assert np.allclose(np.linalg.norm(normals, axis=-1), 1.0, atol=1e-6), f"{gripper.name}: pad normals not unit"
    travel = np.ptp(ws.tips_palm, axis=0).max(axis=1)  # (N,) each fingertip's largest extent
    still = [f.name for f, t in zip(gripper.spec.fingers, travel, strict=True) if t < 1e-3]
    assert not still, f"{gripper.name}: finger(s) {', '.join(still)} do not move with any actuator"
    if gripper.spec.closed_loops:
        gap = float(np.max(gripper.loop_gap(opened[None])))
        assert gap < LOOP_TOLERANCE, f"{gripper.name}: closed loops open by {gap * 1000:.3f} mm at the open pose"
    approach = gripper.approach_palm
    assert abs(np.linalg.norm(approach) - 1) < 1e-6, f"{gripper.name}: palm approach is not a unit vector"
    result = {
        "fingers": [f.name for f in gripper.spec.fingers],
        "actuators": [a.name for a in gripper.spec.actuators],
        "extents_m": ws.extents().tolist(),
    }
    if simulator is not None:
        result["backend"] = check_backend(simulator, gripper)
    return result


@dataclasses.dataclass(frozen=True)
class ExportedCloud:
    """A cloud a suite's trials see (``egbench export clouds``), with where it came from."""

    name: str
    cloud: ObjectCloud
    T_object_world: np.ndarray
    observed_at_s: float
    simulator: str
    gripper: str
    arm: str
    object_set: str
    object_name: str
    trial_index: int
    seed: int
    trial_ids: tuple[str, ...]  # the trials that see it (one per generator × IK solver)

    def plugin_rng(self, generator: str, ik_solver: str) -> np.random.Generator:
        """The rng a trial hands its generator: ``propose(cloud, gripper, plugin_rng(...))`` gives the trial's sets."""
        from egbench.config.seeding import derive_seed

        return np.random.default_rng(derive_seed(self.seed, self.gripper, generator, ik_solver))


def load_clouds(directory: str | Path) -> list[ExportedCloud]:
    """The clouds ``egbench export clouds SUITE --out DIR`` wrote, in its order (``index.json``)."""
    import json

    directory = Path(directory)
    index_path = directory / "index.json"
    if not index_path.is_file():
        raise ConfigError(f"{directory}: no index.json (write one with `egbench export clouds SUITE --out DIR`)")
    out = []
    for entry in json.loads(index_path.read_text())["clouds"]:
        with np.load(directory / entry["file"]) as data:
            cloud = ObjectCloud(points=data["points"], normals=data["normals"])
            T = data["T_object_world"]
        fields = {k: entry[k] for k in ("simulator", "gripper", "arm", "object_set", "object_name", "trial_index")}
        out.append(
            ExportedCloud(
                name=entry["file"].removesuffix(".npz"),
                cloud=cloud,
                T_object_world=T,
                observed_at_s=float(entry["observed_at_s"]),
                seed=int(entry["seed"]),
                trial_ids=tuple(entry["trial_ids"]),
                **fields,
            )
        )
    return out
