"""Training samples from an ``egbench data generate`` directory, and the fingertip workspaces of its grippers.

A sample is one (gripper, view): the label cloud (``label_points``/``label_normals``: 2048 points over the whole
surface of the settled object — the cloud every stage's labels are defined on, docs/dataset.md) centred in x and y
(the table stays at z = 0), and per stage the ground truth as point indices: the points, pairs and (N ≥ 3)
triples that belong to a positive set. Views without a positive are left out (the losses need a positive).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from egbench.dataset.shards import read_index, read_manifest, read_shard
from egbench.errors import ConfigError


@dataclasses.dataclass
class Sample:
    key: str
    gripper: str
    split: str
    n_fingers: int
    xyz: np.ndarray  # (M, 3) float32, centred in x, y
    normals: np.ndarray  # (M, 3) float32, outward
    truth: list[np.ndarray]  # stage s (0-based) → (G, s + 1) int64 index sets


def centre_xy(points: np.ndarray) -> np.ndarray:
    """Points with the centroid moved to x = y = 0 (z, the height above the table, kept)."""
    out = np.asarray(points, np.float32).copy()
    out[:, :2] -= out[:, :2].mean(axis=0)
    return out


def view_sample(arrays: dict[str, np.ndarray], entry: dict) -> Sample | None:
    """The sample of one shard, or None when the view has no positive (or no label cloud)."""
    if "label_points" not in arrays or "point_count" not in arrays:
        return None
    n = int(entry["n_fingers"])
    points = np.flatnonzero(arrays["point_count"] > 0)
    if len(points) == 0:
        return None
    truth = [points[:, None].astype(np.int64), arrays["pairs"].astype(np.int64).reshape(-1, 2)]
    if n >= 3:
        truth.append(arrays["triples"].astype(np.int64).reshape(-1, 3))
    return Sample(
        key=entry["key"],
        gripper=entry["gripper"],
        split=entry["split"],
        n_fingers=n,
        xyz=centre_xy(arrays["label_points"]),
        normals=np.asarray(arrays["label_normals"], np.float32),
        truth=truth,
    )


def load_samples(
    root: Path, splits: tuple[str, ...] = ("train",), grippers: list[str] | None = None, exclude: list[str] = ()
) -> list[Sample]:
    """Every sample of the given splits (and grippers), in index order."""
    root = Path(root)
    read_manifest(root)  # a clear error for a directory that is not a dataset
    out = []
    for entry in read_index(root):
        if entry["split"] not in splits or entry["gripper"] in exclude:
            continue
        if grippers and entry["gripper"] not in grippers:
            continue
        arrays, _ = read_shard(root / entry["shard"])
        sample = view_sample(arrays, entry)
        if sample is not None:
            out.append(sample)
    if not out:
        raise ConfigError(f"{root}: no view of split {'/'.join(splits)} has a positive contact set to learn from")
    return out


def dataset_grippers(root: Path) -> dict[str, str]:
    """Gripper name → content hash, as the dataset was labelled."""
    return dict(read_manifest(Path(root))["gripper_content_hashes"])


def gripper_folders(root: Path) -> dict[str, str]:
    """Gripper name → the folder the dataset spec gave it (``{name, path}`` entries: generated grippers, grippers in
    progress), where that folder exists; registered grippers are absent (looked up by name)."""
    spec = read_manifest(Path(root)).get("spec") or {}
    out = {}
    for ref in spec.get("grippers", []):
        if isinstance(ref, dict) and ref.get("path") and Path(ref["path"]).expanduser().is_dir():
            out[ref["name"]] = str(Path(ref["path"]).expanduser())
    return out


def workspace_tips(gripper_name: str, rows: int = 4096) -> np.ndarray:
    """(rows, N, 3) fingertips in the palm frame of a registered gripper (or a gripper folder)."""
    from egbench.hands.folders import gripper_by_name_or_folder
    from egbench.hands.workspace import fingertip_workspace

    return fingertip_workspace(gripper_by_name_or_folder(gripper_name), rows=rows).tips_palm
