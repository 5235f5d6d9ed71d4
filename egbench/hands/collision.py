"""The hand's collision shapes as points in the palm frame: what must clear the table.

Every URDF collision shape counts: a box by its 8 corners, a sphere by 26 points on it, a cylinder by two rims of
16 points, a mesh by the vertices of its convex hull (scaled). The lowest of them along the table normal is where
the hand comes nearest the table; a sphere's lowest point is missed by at most 0.11 r and a cylinder's by 0.02 r.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from egbench.errors import ConfigError

_CORNER_SIGNS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
_GRID = np.array([[x, y, z] for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1) if (x, y, z) != (0, 0, 0)])
_SPHERE = _GRID / np.linalg.norm(_GRID, axis=1, keepdims=True)  # 26 unit directions
_RIM = np.linspace(0.0, 2 * np.pi, 16, endpoint=False)
KINDS = ("box", "sphere", "cylinder", "mesh")


def shape_points(kind: str, size: list[float], mesh_file: str, link: str = "?") -> np.ndarray:
    """Points of one collision shape in its own frame (URDF conventions: a cylinder along z): (P, 3)."""
    if kind == "box":
        return _CORNER_SIGNS * np.array(size) / 2
    if kind == "sphere":
        return _SPHERE * size[0]
    if kind == "cylinder":
        radius, length = size
        rim = np.stack([radius * np.cos(_RIM), radius * np.sin(_RIM), np.zeros_like(_RIM)], axis=1)
        return np.concatenate([rim - np.array([0, 0, length / 2]), rim + np.array([0, 0, length / 2])])
    if kind == "mesh":
        return _mesh_hull(Path(mesh_file), np.array(size), link)
    raise ConfigError(f"link {link!r}: collision shape <{kind}> is not supported ({', '.join(KINDS)})")


def _mesh_hull(path: Path, scale: np.ndarray, link: str) -> np.ndarray:
    import trimesh

    try:
        mesh = trimesh.load(path, force="mesh", process=False)
        vertices = np.asarray(mesh.vertices, float) * scale
    except Exception as exc:  # any reader failure is the same bad input
        raise ConfigError(f"{path}: cannot read the collision mesh of link {link!r} ({exc})") from exc
    if len(vertices) == 0 or not np.all(np.isfinite(vertices)):
        raise ConfigError(f"{path}: the collision mesh of link {link!r} has no finite vertices")
    try:
        from scipy.spatial import ConvexHull

        return vertices[ConvexHull(vertices).vertices]
    except Exception:  # a flat or degenerate mesh: its vertices are its own hull
        return vertices


def collision_points_palm(
    collision_shapes: list[tuple],
    points: list[np.ndarray],
    frames: dict[str, np.ndarray],
    T_root_palm: np.ndarray,
    batch: int,
) -> np.ndarray:
    """Every collision shape's points (``points``, one (P, 3) array per shape, from ``shape_points``) in the palm
    frame, from ``batch`` sets of link frames in the root frame {link: (B, 4, 4)}: (B, K, 3)."""
    out = []
    for (link, _, _, T_shape_link, _), in_shape in zip(collision_shapes, points, strict=True):
        T = T_root_palm @ frames[link] @ T_shape_link  # (B, 4, 4)
        out.append(np.einsum("bij,kj->bki", T[:, :3, :3], in_shape) + T[:, None, :3, 3])
    return np.concatenate(out, axis=1) if out else np.zeros((batch, 0, 3))
