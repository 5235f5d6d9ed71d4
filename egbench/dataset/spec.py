"""Dataset spec YAML: grippers, the simulator and protocol that render views, object splits and label settings."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, field_validator, model_validator

from egbench.config.presets import ProtocolSettings, resolve_protocol
from egbench.config.seeding import derive_seed
from egbench.config.suite import GripperRef, ObjectSetRef, PluginRef, ProtocolName, _as_ref, as_refs
from egbench.config.yamlio import Positions, format_validation_error, line_of, load_yaml
from egbench.errors import ConfigError
from egbench.grasp.planning import PlanSettings
from egbench.hands.folders import resolve_gripper
from egbench.registry import Registry

MUS = (0.2, 0.4, 0.6, 0.8, 1.0, 1.2)  # graspnetAPI's friction sweep


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class LabelSettings(_Strict):
    """What makes a contact set a positive, and how many sets each view scores."""

    contacts_on: Literal["observed", "complete"] = Field(
        "complete",
        description="'complete' (the default): contacts on 2048 points over the whole surface of the settled object; "
        "'observed': on the trial's cloud, one side of the object, where force-closure sets barely exist (the "
        "observed cloud is stored as the input either way)",
    )
    transfer_radius: float = Field(
        0.005, gt=0, description="'complete': observed points this close to a positive contact get its point label"
    )
    torsion: float = Field(0.005, ge=0, description="soft-finger torsional friction of ε (m; MuJoCo condim 4)")
    candidates: int = Field(8192, ge=1, description="random N-tuples drawn per view and gripper")
    min_separation: float = Field(0.01, ge=0, description="smallest distance between two contacts (m)")
    signature_tolerance: float = Field(0.01, gt=0, description="pairwise distances within this of a workspace row")
    gqs_threshold: float = Field(0.75, gt=0, lt=1, description="GQS above this counts as force closure (paper)")
    mu: float = Field(0.5, gt=0, description="friction coefficient of the ε-quality criterion")
    friction_edges: int = Field(8, ge=3, description="edges of the linearised friction cones")
    max_checked: int = Field(256, ge=1, description="GQS- and signature-passing sets scored fully, best GQS first")
    reach_tolerance: float = Field(
        0.005,
        gt=0,
        description="largest fingertip distance of the aligned workspace row (m); at most plan.tolerance, so that "
        "the IK accepts every positive",
    )
    neighbours: int = Field(
        8,
        ge=1,
        description="workspace rows aligned per finger assignment (at most plan.neighbours: a subset of the IK's)",
    )
    plan: PlanSettings = Field(
        PlanSettings(rigid_candidates=True, table_clearance=0.0, approach_clearance=0.005),
        description="the IK's wrist planner the labels accept with (egbench.grasp.planning): the same alignment, "
        "clearance and pad rules; `egbench data validate` runs the analytic IK with these settings. The hand, as "
        "planned and as opened for the approach, clears the table (table_clearance 0, not the planner's default "
        "-1 cm: a finger planned into the table is stopped by it, and its grasp fails as no_contact), and every "
        "fingertip opened for the approach stands 5 mm back from its contact (approach_clearance: a finger planned "
        "at its open stop pushes the object away while the hand approaches)",
    )
    audit: int = Field(48, ge=0, description="uniformly drawn candidates scored fully: negatives and statistics")
    mu_sweep: list[float] = Field(list(MUS), min_length=1, description="μ values of the force-closure sweep (audit)")

    @model_validator(mode="after")
    def _within_plan(self) -> LabelSettings:
        if self.reach_tolerance > self.plan.tolerance:
            raise ValueError(
                f"reach_tolerance {self.reach_tolerance} exceeds plan.tolerance {self.plan.tolerance}: the IK would "
                "refuse positives"
            )
        return self

    @field_validator("mu_sweep")
    @classmethod
    def _positive(cls, value: list[float]) -> list[float]:
        if any(m <= 0 for m in value):
            raise ValueError("every μ must be positive")
        return value


class Split(_Strict):
    object_sets: Annotated[list[ObjectSetRef], BeforeValidator(as_refs)] = Field(min_length=1)
    views: int = Field(1, ge=1, description="seeded views per object")


class DatasetSpec(_Strict):
    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    seed: int = 0
    simulator: PluginRef = PluginRef(name="mujoco")
    protocol: ProtocolName = "efficientgrasp-v1"
    overrides: dict[str, Any] = {}
    grippers: Annotated[list[GripperRef], BeforeValidator(as_refs)] = Field(min_length=1)
    splits: dict[str, Split] = Field(min_length=1)
    labels: LabelSettings = LabelSettings()
    workers: int = Field(1, ge=1)

    @field_validator("simulator", mode="before")
    @classmethod
    def _name_to_ref(cls, value: Any) -> Any:
        return _as_ref(value)

    @model_validator(mode="after")
    def _floating(self) -> DatasetSpec:
        for ref in self.grippers:
            if ref.arm != "floating":
                raise ValueError(f"gripper {ref.name}: datasets use floating grippers (arm: floating)")
        return self


@dataclasses.dataclass(frozen=True)
class View:
    """One unit of work: a gripper's labels for one seeded view of one object."""

    gripper: str
    split: str
    object_set: str
    object_name: str
    view: int
    seed: int  # the trial seed of (object set, object, view): a trial with trial_index = view sees this view

    @property
    def key(self) -> str:
        return f"{self.gripper}/{self.object_set}/{self.object_name.replace('/', '-')}/v{self.view:03d}"


@dataclasses.dataclass
class LoadedSpec:
    spec: DatasetSpec
    source: str
    positions: Positions

    def where(self, *loc: Any) -> str:
        line = line_of(self.positions, loc)
        return f"{self.source}:{line}" if line else self.source

    @property
    def hash(self) -> str:
        return hashlib.sha256(self.spec.model_dump_json().encode()).hexdigest()[:12]

    @property
    def base(self) -> Path | None:
        """The folder relative paths in the spec resolve against: the spec file's (None for a spec from the
        command line: the working folder)."""
        source = Path(self.source)
        return source.parent if source.is_file() else None

    @property
    def settings(self) -> ProtocolSettings:
        try:
            return resolve_protocol(self.spec.protocol, self.spec.overrides)
        except ValidationError as exc:
            raise ConfigError(format_validation_error(exc, self.source, self.positions, prefix=("overrides",))) from exc


def load_spec(path: str | Path) -> LoadedSpec:
    path = Path(path)
    data, positions = load_yaml(path)
    if isinstance(data, dict) and isinstance(data.get("grippers"), list):
        # Gripper folders are relative to the spec, as in suites; absolute from here on, so the manifest and the
        # validation suites written elsewhere still find them.
        for ref in data["grippers"]:
            if isinstance(ref, dict) and isinstance(ref.get("path"), str):
                ref["path"] = str((path.parent / Path(ref["path"]).expanduser()).resolve())
    return spec_from_data(data, str(path), positions)


def spec_from_data(data: Any, source: str, positions: Positions | None = None) -> LoadedSpec:
    if not isinstance(data, dict):
        raise ConfigError(f"{source}:1: a dataset spec is a mapping of fields (name, grippers, splits, …)")
    try:
        spec = DatasetSpec.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, source, positions or {})) from exc
    return LoadedSpec(spec, source, positions or {})


def gripper_hashes(loaded: LoadedSpec, registry: Registry) -> dict[str, str]:
    """Content hash of every gripper folder; a missing gripper names its line."""
    out = {}
    for i, ref in enumerate(loaded.spec.grippers):
        try:
            out[ref.name] = resolve_gripper(registry, ref.name, ref.path).content_hash
        except ConfigError as exc:
            raise ConfigError(f"{loaded.where('grippers', i)} grippers.{i}: {exc}") from exc
    return out


def split_objects(loaded: LoadedSpec, registry: Registry) -> dict[str, list[tuple[str, str, dict[str, Any]]]]:
    """(object set, object, resolved options) per split. An object in two splits is an error: splits are by object,
    so no view of a test object is ever seen in training."""
    from egbench.config.suite import check_plugin_options
    from egbench.objects.selection import select_objects

    owner: dict[tuple[str, str], str] = {}
    out: dict[str, list[tuple[str, str, dict[str, Any]]]] = {}
    for split_name, split in loaded.spec.splits.items():
        out[split_name] = []
        for i, ref in enumerate(split.object_sets):
            field = ("splits", split_name, "object_sets")
            try:
                registry.check_name("object_sets", ref.name)
            except ConfigError as exc:
                raise ConfigError(f"{loaded.where(*field, i, 'name')} {'.'.join(field)}.{i}.name: {exc}") from exc
            options = check_plugin_options(loaded, registry, "object_sets", (*field, i), ref, loaded.base)
            names = select_objects(registry, ref, options, loaded.spec.seed, loaded.where(*field, i))
            for name in names:
                other = owner.setdefault((ref.name, name), split_name)
                if other != split_name:
                    raise ConfigError(
                        f"{loaded.where(*field, i)} splits: {ref.name}/{name} is in both {other!r} and "
                        f"{split_name!r}; splits are by object"
                    )
                out[split_name].append((ref.name, name, options))
    return out


def expand_views(loaded: LoadedSpec, registry: Registry) -> tuple[list[View], dict[str, dict[str, Any]]]:
    """Every (gripper, object, view) of a spec in a stable order, plus each object set's resolved options."""
    spec = loaded.spec
    objects = split_objects(loaded, registry)
    views, set_options = [], {}
    for ref in spec.grippers:
        for split_name, entries in objects.items():
            for set_name, obj, options in entries:
                set_options[set_name] = options
                for v in range(spec.splits[split_name].views):
                    seed = derive_seed(spec.seed, set_name, obj, v)
                    views.append(View(ref.name, split_name, set_name, obj, v, seed))
    return views, set_options


def spec_json(loaded: LoadedSpec) -> dict[str, Any]:
    return json.loads(loaded.spec.model_dump_json())
