"""The meshes the pybullet wheel ships (no download): named objects and random_urdfs/000..999."""

from __future__ import annotations

from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field

from egbench.errors import ConfigError
from egbench.objects import filter_names, fit_extent, load_mesh, make_asset
from egbench.objects._urdf_mesh import urdf_mesh
from egbench.objects.asset import ObjectAsset

# name -> (file relative to pybullet_data, scale for bare meshes)
NAMED = {
    "duck": ("duck_vhacd.urdf", None),
    "teddy": ("teddy_vhacd.urdf", None),
    "mug": ("objects/mug.urdf", None),
    "lego": ("lego/lego.urdf", None),
    "jenga": ("jenga/jenga.urdf", None),
    "bunny": ("bunny.obj", 0.6),
    "torus": ("torus/torus_textured.obj", 0.03),
}


class PybulletDataConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    include: list[str] = Field(["*"], description="glob patterns over names (duck, random_urdfs/007, …)")
    exclude: list[str] = []
    max_extent: float | None = Field(0.09, gt=0, description="scale larger objects down to this size (m)")


class PybulletDataObjectSet:
    Config = PybulletDataConfig
    requires = ("pybullet_data",)  # the object files ship with pybullet

    def __init__(self, config: PybulletDataConfig, seed: int):
        self.config = config
        self.seed = seed

    @staticmethod
    def _root() -> Path:
        try:
            import pybullet_data
        except ImportError as exc:
            raise ConfigError("object set pybullet_data needs the pybullet wheel: pip install pybullet") from exc
        return Path(pybullet_data.getDataPath())

    def list_objects(self) -> list[str]:
        names = list(NAMED) + [f"random_urdfs/{i:03d}" for i in range(1000)]
        return filter_names(names, self.config.include, self.config.exclude)

    def load(self, name: str) -> ObjectAsset:
        root = self._root()
        if name in NAMED:
            rel, scale = NAMED[name]
        elif name.startswith("random_urdfs/") and name[13:].isdigit():
            rel, scale = f"{name}/{name[13:]}.urdf", None
        else:
            raise ConfigError(f"pybullet_data: no object {name!r}; known: {', '.join(NAMED)}, random_urdfs/000..999")
        path = root / rel
        mass = None
        if path.suffix == ".urdf":
            path, scale, mass = urdf_mesh(path)
        vertices, faces = load_mesh(path, scale if scale is not None else 1.0)
        vertices = fit_extent(vertices, self.config.max_extent)
        # Masses in these URDFs are placeholders (0.1 kg with unit inertia); use a density instead.
        del mass
        return make_asset(name, vertices, faces, "pybullet_data")
