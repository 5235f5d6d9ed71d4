"""Dataset files: one npz shard per (gripper, object, view), written atomically with fixed zip timestamps so the same
labels give the same bytes; ``index.jsonl`` (one line per shard, sorted) and ``manifest.json``."""

from __future__ import annotations

import hashlib
import io
import json
import os
import tempfile
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from egbench.errors import StoreError

SHARDS = "shards"
INDEX = "index.jsonl"
MANIFEST = "manifest.json"
FORMAT_VERSION = 1
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)


def cloud_digest(points: np.ndarray) -> str:
    """Identity of an observed cloud: a trial that sees the same view reproduces these bytes."""
    return hashlib.sha256(np.ascontiguousarray(points, dtype=np.float64).tobytes()).hexdigest()[:16]


def shard_path(root: Path, key: str) -> Path:
    return root / SHARDS / f"{key}.npz"


def write_shard(path: Path, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
    """An npz (readable by ``np.load``) with the arrays in name order and ``meta`` as JSON; tmp file + rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    entries = {**arrays, "meta": np.frombuffer(json.dumps(meta, sort_keys=True).encode(), np.uint8)}
    with (
        tempfile.NamedTemporaryFile(dir=path.parent, suffix=".tmp", delete=False) as tmp,
        zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf,
    ):
        for name in sorted(entries):
            buffer = io.BytesIO()
            np.lib.format.write_array(buffer, np.asarray(entries[name]), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            zf.writestr(info, buffer.getvalue())
    os.replace(tmp.name, path)


def read_shard(path: Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError, zipfile.BadZipFile) as exc:
        raise StoreError(f"{path}: not a readable dataset shard ({exc})") from exc
    meta = json.loads(arrays.pop("meta").tobytes().decode())
    return arrays, meta


def read_meta(path: Path) -> dict[str, Any]:
    with zipfile.ZipFile(path) as zf, zf.open("meta.npy") as f:
        return json.loads(np.lib.format.read_array(f).tobytes().decode())


def write_json(path: Path, payload: Any, lines: bool = False) -> None:
    text = (
        "".join(json.dumps(p, sort_keys=True) + "\n" for p in payload)
        if lines
        else json.dumps(payload, indent=2, sort_keys=True) + "\n"
    )
    with tempfile.NamedTemporaryFile("w", dir=path.parent, suffix=".tmp", delete=False) as tmp:
        tmp.write(text)
    os.replace(tmp.name, path)


def read_index(root: Path) -> list[dict[str, Any]]:
    path = Path(root) / INDEX
    if not path.is_file():
        raise StoreError(f"{root}: not a dataset directory (no {INDEX}; run `egbench data generate` first)")
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def read_manifest(root: Path) -> dict[str, Any]:
    path = Path(root) / MANIFEST
    if not path.is_file():
        raise StoreError(f"{root}: not a dataset directory (no {MANIFEST})")
    return json.loads(path.read_text())
