"""Suite YAML: a validated description of a benchmark that expands to the cartesian product of TrialSpecs."""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, ValidationError, field_validator

from egbench.config.presets import PRESETS, resolve_protocol
from egbench.config.seeding import derive_seed
from egbench.config.yamlio import Positions, format_validation_error, line_of, load_yaml
from egbench.errors import ConfigError
from egbench.hands.folders import resolve_arm, resolve_gripper
from egbench.registry import PLUGIN_NAME, Registry
from egbench.trial.types import TrialSpec

_NAME = PLUGIN_NAME
# suite field -> registry kind, for the fields that name plugins
_PLUGIN_FIELDS = (
    ("simulators", "simulators"),
    ("generators", "contact_generators"),
    ("ik_solvers", "ik_solvers"),
    ("object_sets", "object_sets"),
)


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class PluginRef(_Strict):
    name: str = Field(pattern=_NAME)
    options: dict[str, Any] = {}


class GripperRef(_Strict):
    name: str = Field(pattern=_NAME)
    arm: str = Field("floating", pattern=_NAME, description="'floating' or a registered arm (e.g. ur5)")
    path: str | None = Field(None, description="a gripper folder on disk instead of a registered gripper")


class ObjectSetRef(_Strict):
    name: str = Field(pattern=_NAME)
    count: int | None = Field(None, ge=1, description="use this many objects of the set")
    pick: Literal["first", "random"] = Field("first", description="which objects count keeps")
    include: list[str] = Field([], description="names (globs) to keep, before count")
    options: dict[str, Any] = {}


def _as_ref(value: Any) -> Any:
    return {"name": value} if isinstance(value, str) else value


def as_refs(value: Any) -> Any:
    """Plugin entries may be bare names: ``[mujoco]`` means ``[{name: mujoco}]``."""
    return [_as_ref(v) for v in value] if isinstance(value, list) else value


def _known_protocol(value: str) -> str:
    if value not in PRESETS:
        raise ValueError(f"unknown protocol preset {value!r}; known: {', '.join(PRESETS)}")
    return value


ProtocolName = Annotated[str, AfterValidator(_known_protocol)]


MAX_TRIALS = 1_000_000  # per suite: each trial is a row in memory before the run and in the store after


class Suite(_Strict):
    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    seed: int = 0
    simulators: list[PluginRef] = Field(min_length=1)
    grippers: list[GripperRef] = Field(min_length=1)
    generators: list[PluginRef] = Field(min_length=1)
    ik_solvers: list[PluginRef] = Field(min_length=1)
    object_sets: list[ObjectSetRef] = Field(min_length=1)
    trials_per_object: int = Field(5, ge=1, le=10_000)
    protocol: ProtocolName | list[ProtocolName] = Field(
        "efficientgrasp-v1",
        description="a preset, or a list of presets that one plan per trial is executed under (each its own row); a "
        "list's presets must observe and plan alike (ProtocolSettings.plan_settings)",
    )
    overrides: dict[str, Any] = {}
    output: str | None = Field(None, description="output directory (relative to the suite file)")
    workers: int = Field(1, ge=1)

    @property
    def protocols(self) -> list[str]:
        """The suite's protocol presets, in order (one, or a list's)."""
        return [self.protocol] if isinstance(self.protocol, str) else list(self.protocol)

    @field_validator("protocol")
    @classmethod
    def _a_list_names_each_once(cls, value: Any) -> Any:
        if isinstance(value, list):
            if not value:
                raise ValueError("an empty list: name at least one preset")
            if len(set(value)) != len(value):
                raise ValueError(f"{value}: a preset twice would give the same trials twice; list each once")
        return value

    @field_validator("simulators", "grippers", "generators", "ik_solvers", "object_sets", mode="before")
    @classmethod
    def _names_to_refs(cls, value: Any) -> Any:
        return as_refs(value)


@dataclasses.dataclass
class LoadedSuite:
    suite: Suite
    path: Path
    positions: Positions

    @property
    def source(self) -> str:
        return str(self.path)

    def where(self, *loc: Any) -> str:
        line = line_of(self.positions, loc)
        return f"{self.path}:{line}" if line else str(self.path)

    @property
    def hash(self) -> str:
        return hashlib.sha256(self.suite.model_dump_json().encode()).hexdigest()[:12]

    def output_dir(self, override: str | Path | None = None) -> Path:
        if override is not None:
            return Path(override)
        if self.suite.output:
            return (self.path.parent / self.suite.output).resolve()
        return Path("runs") / self.suite.name


def load_suite(path: str | Path) -> LoadedSuite:
    path = Path(path)
    data, positions = load_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}:1: a suite is a mapping of fields (name, simulators, grippers, …)")
    try:
        suite = Suite.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, str(path), positions)) from exc
    return LoadedSuite(suite, path, positions)


def absolute_paths(config_cls: type[BaseModel] | None, options: dict[str, Any], base: Path) -> dict[str, Any]:
    """``options`` with every path option (a Config field marked ``json_schema_extra={"path": True}``, such as
    ycb's ``root``) made absolute against ``base``; absolute paths and ``~`` are kept as they point."""
    out = dict(options)
    for name, field in (config_cls.model_fields if config_cls else {}).items():
        extra = field.json_schema_extra
        if isinstance(extra, dict) and extra.get("path") and isinstance(out.get(name), str):
            out[name] = str((base / Path(out[name]).expanduser()).resolve())
    return out


def check_plugin_options(
    loaded, registry: Registry, kind: str, loc: tuple[Any, ...], ref, base: Path | None = None
) -> dict[str, Any]:
    """Validate a plugin's options against its own Config; errors carry the file, line and field path ``loc``.
    With ``base``, relative path options resolve against it (a suite's: the suite file's folder)."""
    plugin = registry.get(kind, ref.name)
    registry.check_requirements(kind, ref.name, f"{loaded.where(*loc)} {'.'.join(map(str, loc))}:")
    config_cls = getattr(plugin, "Config", None)
    if config_cls is None:
        if ref.options:
            field = ".".join(map(str, loc))
            raise ConfigError(f"{loaded.where(*loc, 'options')} {field}.options: {ref.name} takes no options")
        return {}
    try:
        options = config_cls.model_validate(ref.options).model_dump(mode="json")
    except ValidationError as exc:
        raise ConfigError(
            format_validation_error(exc, loaded.source, loaded.positions, prefix=(*loc, "options"))
        ) from exc
    return absolute_paths(config_cls, options, base) if base is not None else options


def _duplicates(loaded: LoadedSuite, field: str, keys: list[str]) -> list[str]:
    """One line per entry that repeats an earlier one: both would give the same trials (same ids)."""
    first: dict[str, int] = {}
    errors = []
    for i, key in enumerate(keys):
        j = first.setdefault(key, i)
        if j != i:
            errors.append(
                f"{loaded.where(field, i)} {field}.{i}: the same entry as {field}.{j} (line "
                f"{line_of(loaded.positions, (field, j))}), so the same trials twice; list it once"
            )
    return errors


def expand(loaded: LoadedSuite, registry: Registry) -> list[TrialSpec]:
    """All trials of a suite, in a stable order, each with a seed from the suite seed and its coordinates.

    The seed depends only on (object set, object, trial index), so every simulator, gripper, generator and IK
    solver meets the same object in the same pose: comparisons are paired.
    """
    from egbench.objects.selection import select_objects

    suite = loaded.suite
    errors = []
    for field, kind in _PLUGIN_FIELDS:
        for i, ref in enumerate(getattr(suite, field)):
            try:
                registry.check_name(kind, ref.name)
            except ConfigError as exc:
                errors.append(f"{loaded.where(field, i, 'name')} {field}.{i}.name: {exc}")
    hardware: dict[int, dict[str, Any]] = {}  # per gripper entry: its folder's identity, part of every trial id
    for i, ref in enumerate(suite.grippers):
        path = str((loaded.path.parent / Path(ref.path).expanduser()).resolve()) if ref.path else None
        entry: dict[str, Any] = {"path": path} if path else {}
        try:
            entry["content_hash"] = resolve_gripper(registry, ref.name, path).content_hash
        except ConfigError as exc:
            field = "path" if path else "name"
            errors.append(f"{loaded.where('grippers', i, field)} grippers.{i}.{field}: {exc}")
        if ref.arm != "floating":
            try:
                entry["arm_content_hash"] = resolve_arm(registry, ref.arm).content_hash
            except ConfigError as exc:
                errors.append(f"{loaded.where('grippers', i, 'arm')} grippers.{i}.arm: {exc} (or 'floating')")
        hardware[i] = entry
    errors += _duplicates(
        loaded,
        "grippers",
        [json.dumps([ref.name, ref.arm, hardware[i].get("path")]) for i, ref in enumerate(suite.grippers)],
    )
    if "name" in suite.overrides:
        errors.append(
            f"{loaded.where('overrides', 'name')} overrides.name: the protocol is chosen by `protocol:` "
            f"({', '.join(PRESETS)}), not overridden"
        )
    if errors:
        raise ConfigError("\n".join(errors))

    try:
        resolved = [resolve_protocol(name, suite.overrides) for name in suite.protocols]
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, loaded.source, loaded.positions, prefix=("overrides",))) from exc
    for other in resolved[1:]:
        plan_a, plan_b = resolved[0].plan_settings(), other.plan_settings()
        if plan_a != plan_b:
            fields = sorted(k for k in plan_a.keys() | plan_b.keys() if plan_a.get(k) != plan_b.get(k))
            raise ConfigError(
                f"{loaded.where('protocol')} protocol: {resolved[0].name} and {other.name} differ in what they "
                f"observe or plan with ({', '.join(fields)}), so one plan cannot serve both; run them as two suites"
            )
    protocols = [(settings.identity(), settings.run_limits()) for settings in resolved]

    options: dict[str, dict[str, Any]] = {}
    for field, kind in _PLUGIN_FIELDS:
        for i, ref in enumerate(getattr(suite, field)):
            try:
                options[f"{field}:{i}"] = check_plugin_options(
                    loaded, registry, kind, (field, i), ref, base=loaded.path.parent
                )
            except ConfigError as exc:
                errors.append(str(exc))
    if errors:
        raise ConfigError("\n".join(errors))
    for field, _ in _PLUGIN_FIELDS[:3]:
        refs = getattr(suite, field)
        keys = [json.dumps([ref.name, options[f"{field}:{i}"]], sort_keys=True) for i, ref in enumerate(refs)]
        errors += _duplicates(loaded, field, keys)
    if errors:
        raise ConfigError("\n".join(errors))

    objects: list[tuple[str, str, dict[str, Any]]] = []
    seen_objects: dict[str, int] = {}
    for i, ref in enumerate(suite.object_sets):
        resolved = options[f"object_sets:{i}"]
        names = select_objects(registry, ref, resolved, suite.seed, loaded.where("object_sets", i))
        for name in names:
            key = json.dumps([ref.name, name, resolved], sort_keys=True)
            j = seen_objects.setdefault(key, i)
            if j != i:
                errors.append(
                    f"{loaded.where('object_sets', i)} object_sets.{i}: {ref.name}/{name} is also selected by "
                    f"object_sets.{j} with the same options, so its trials twice; select each object once"
                )
            objects.append((ref.name, name, resolved))
    if errors:
        raise ConfigError("\n".join(errors))
    total = len(objects) * suite.trials_per_object * len(protocols)
    for field in ("simulators", "grippers", "generators", "ik_solvers"):
        total *= len(getattr(suite, field))
    if total > MAX_TRIALS:
        raise ConfigError(
            f"{loaded.where('trials_per_object')} trials_per_object: the suite expands to {total} trials, more than "
            f"the {MAX_TRIALS} one suite may hold; split it"
        )

    specs = []
    for si, sim in enumerate(suite.simulators):
        for gripper_index, grip in enumerate(suite.grippers):
            for gi, gen in enumerate(suite.generators):
                for ii, ik in enumerate(suite.ik_solvers):
                    for set_name, obj, set_options in objects:
                        for t, (protocol, run_limits) in itertools.product(range(suite.trials_per_object), protocols):
                            plugin_options = {
                                "simulator": options[f"simulators:{si}"],
                                "generator": options[f"generators:{gi}"],
                                "ik_solver": options[f"ik_solvers:{ii}"],
                                "object_set": set_options,
                                "gripper": hardware[gripper_index],
                            }
                            specs.append(
                                TrialSpec(
                                    suite=suite.name,
                                    simulator=sim.name,
                                    gripper=grip.name,
                                    arm=grip.arm,
                                    generator=gen.name,
                                    ik_solver=ik.name,
                                    object_set=set_name,
                                    object_name=obj,
                                    trial_index=t,
                                    seed=derive_seed(suite.seed, set_name, obj, t),
                                    suite_seed=suite.seed,
                                    protocol=protocol,
                                    run_limits=run_limits,
                                    plugin_options=json.loads(json.dumps(plugin_options, sort_keys=True)),
                                )
                            )
    return specs
