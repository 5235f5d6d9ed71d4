"""Reading the first visual mesh (file and scale) of a single-link object URDF."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from egbench.errors import ConfigError


def urdf_mesh(urdf: Path) -> tuple[Path, np.ndarray, float | None]:
    """(mesh path, scale (3,), mass or None) of an object URDF's visual mesh."""
    try:
        root = ET.parse(urdf).getroot()
    except (ET.ParseError, OSError) as exc:
        raise ConfigError(f"{urdf}: cannot read object URDF: {exc}") from exc
    mesh = root.find(".//visual/geometry/mesh")
    if mesh is None:
        mesh = root.find(".//collision/geometry/mesh")
    if mesh is None:
        raise ConfigError(f"{urdf}: no mesh in the object's visual or collision geometry")
    scale = np.array([float(v) for v in mesh.get("scale", "1 1 1").split()])
    mass_el = root.find(".//inertial/mass")
    mass = float(mass_el.get("value")) if mass_el is not None else None
    filename = mesh.get("filename").removeprefix("package://")
    return (urdf.parent / filename), scale, mass
