"""YAML loading that remembers where every key sits, so validation errors name file, line and field."""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from egbench.errors import ConfigError

Positions = dict[tuple[Any, ...], int]  # key path -> 1-based line


class _PositionLoader(yaml.SafeLoader):
    pass


# Timestamps would turn "2026-12-12" into a date object; configs want plain strings.
_PositionLoader.yaml_implicit_resolvers = {
    key: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:timestamp"]
    for key, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}


def _walk(node: yaml.Node, path: tuple[Any, ...], positions: Positions, source: str) -> None:
    positions[path] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        seen: dict[Any, int] = {}
        for key_node, value_node in node.value:
            key = key_node.value
            line = key_node.start_mark.line + 1
            if key in seen:
                raise ConfigError(f"{source}:{line}: duplicate key {key!r} (first on line {seen[key]})")
            seen[key] = line
            positions[(*path, key)] = key_node.start_mark.line + 1
            _walk(value_node, (*path, key), positions, source)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _walk(item, (*path, i), positions, source)


def load_yaml(path: Path) -> tuple[Any, Positions]:
    """Parse a YAML file; a syntax error becomes a ConfigError naming the line."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror or exc}") from exc
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        byte = raw[exc.start]
        raise ConfigError(f"{path}:{line}: not UTF-8 text (byte 0x{byte:02x}); save the file as UTF-8") from exc
    return load_yaml_text(text, str(path))


MAX_VALUES = 100_000  # a config file's values with aliases expanded; the largest shipped file has under 300


def _check_size(root: yaml.Node | None, source: str) -> None:
    """Refuse a document that expands to more values than any config needs (a YAML alias bomb) before anything
    walks or validates the expansion."""
    stack, count = ([root] if root is not None else []), 0
    while stack:
        node = stack.pop()
        count += 1
        if count > MAX_VALUES:
            line = node.start_mark.line + 1
            raise ConfigError(
                f"{source}:{line}: the document expands to more than {MAX_VALUES} values (YAML aliases repeating "
                "aliases?); refused"
            )
        if isinstance(node, yaml.MappingNode):
            stack.extend(part for pair in node.value for part in pair)
        elif isinstance(node, yaml.SequenceNode):
            stack.extend(node.value)


def load_yaml_text(text: str, source: str) -> tuple[Any, Positions]:
    try:
        node = yaml.compose(text, Loader=_PositionLoader)
        _check_size(node, source)
        data = yaml.load(text, Loader=_PositionLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{source}:{mark.line + 1}:{mark.column + 1}" if mark else source
        raise ConfigError(f"{where}: malformed YAML: {exc.problem or exc.context}") from exc
    except yaml.reader.ReaderError as exc:  # a character YAML does not allow (a NUL, a control character)
        line = text[: exc.position].count("\n") + 1
        code = exc.character if isinstance(exc.character, int) else ord(exc.character)
        raise ConfigError(f"{source}:{line}: malformed YAML: character #x{code:04x} is not allowed in YAML") from exc
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: malformed YAML: {' '.join(str(exc).split())}") from exc
    positions: Positions = {}
    if node is not None:
        _walk(node, (), positions, source)
    return data, positions


def line_of(positions: Positions, loc: tuple[Any, ...]) -> int | None:
    """The line of the deepest known ancestor of ``loc``."""
    for n in range(len(loc), -1, -1):
        line = positions.get(tuple(loc[:n]))
        if line is not None:
            return line
    return None


def format_validation_error(exc: ValidationError, source: str, positions: Positions, prefix=()) -> str:
    """All errors of a pydantic ValidationError, one line each: ``file:LINE field.path: message``."""
    lines = []
    for err in exc.errors():
        loc = (*prefix, *err["loc"])
        line = line_of(positions, loc)
        where = f"{source}:{line}" if line else source
        field = ".".join(str(p) for p in loc) or "(top level)"
        lines.append(f"{where} {field}: {err['msg']}")
    return "\n".join(lines)


M = TypeVar("M", bound=BaseModel)


def load_folder_spec(folder: Path, filename: str, model: type[M], what: str) -> tuple[Path, M]:
    """A data folder's YAML (``gripper.yaml``, ``arm.yaml``), validated; errors name the file and field."""
    folder = Path(folder)
    path = folder / filename
    if not path.is_file():
        raise ConfigError(f"{folder}: not {what} folder (no {filename})")
    data, positions = load_yaml(path)
    return folder, validate_model(model, data, str(path), positions)


def validate_model(model: type[M], data: Any, source: str, positions: Positions) -> M:
    try:
        return model.model_validate(data if data is not None else {})
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, source, positions)) from exc
