"""URDF kinematic trees in numpy: joints in topological order, batched forward kinematics, collision shapes.

Shared by grippers and arms; backends compile the same files with their own loaders.
"""

from __future__ import annotations

import dataclasses
import math
import xml.etree.ElementTree as ET
from functools import cached_property
from pathlib import Path
from xml.parsers import expat

import numpy as np

from egbench.errors import ConfigError
from egbench.geometry import make_transform, rpy_matrix


@dataclasses.dataclass(frozen=True)
class UrdfJoint:
    name: str
    kind: str  # revolute | continuous | prismatic | fixed
    parent: str
    child: str
    T_origin: np.ndarray
    axis: np.ndarray
    limits: tuple[float, float]  # (-inf, inf) for a continuous joint: it turns without end, in every engine too


class _Numbers:
    """Reads a URDF's numbers; one that is missing, not a number, not finite or out of bounds is a one-line error
    naming the file, the line and the attribute."""

    def __init__(self, path: Path, lines: dict[ET.Element, int]):
        self.path, self.lines = path, lines

    def where(self, element: ET.Element) -> str:
        line = self.lines.get(element)
        return f"{self.path}:{line}" if line else str(self.path)

    def floats(
        self, element: ET.Element, attribute: str, default: str | None, n: int | None, positive: bool = False
    ) -> list[float]:
        text = element.get(attribute, default)
        field = f"<{element.tag}> {attribute}"
        if text is None:
            raise ConfigError(f"{self.where(element)} {field}: missing")
        try:
            values = [float(v) for v in text.split()]
        except ValueError:
            raise ConfigError(f"{self.where(element)} {field}: not numbers: {text!r}") from None
        if n is not None and len(values) != n:
            raise ConfigError(f"{self.where(element)} {field}: {n} numbers expected, got {text!r}")
        if not all(math.isfinite(v) for v in values):
            raise ConfigError(f"{self.where(element)} {field}: must be finite, got {text!r}")
        bound = _BOUNDS.get(attribute, _BOUND)
        if any(abs(v) > bound for v in values):
            raise ConfigError(f"{self.where(element)} {field}: must lie within ±{bound:g}, got {text!r}")
        if positive and not all(v > 0 for v in values):
            raise ConfigError(f"{self.where(element)} {field}: must be greater than 0, got {text!r}")
        return values

    def origin(self, element: ET.Element) -> np.ndarray:
        origin = element.find("origin")
        if origin is None:
            return np.eye(4)
        xyz = self.floats(origin, "xyz", "0 0 0", 3)
        rpy = self.floats(origin, "rpy", "0 0 0", 3)
        return make_transform(rpy_matrix(rpy), np.array(xyz))

    def shape_size(self, shape: ET.Element) -> list[float]:
        if shape.tag == "box":
            return self.floats(shape, "size", None, 3, positive=True)
        if shape.tag == "sphere":
            return self.floats(shape, "radius", None, 1, positive=True)
        if shape.tag == "cylinder":
            return self.floats(shape, "radius", None, 1, positive=True) + self.floats(
                shape, "length", None, 1, positive=True
            )
        if shape.tag == "mesh":
            return self.floats(shape, "scale", "1 1 1", 3)
        return []


_JOINT_KINDS = ("revolute", "continuous", "prismatic", "fixed")
# Sane bounds (SI units): lengths of a hand or an arm within 100 m, a mesh scale within 1000, anything else 1e9;
# past them the kinematics overflow or the engines fail without saying which number.
_BOUNDS = {"xyz": 100.0, "size": 100.0, "radius": 100.0, "length": 100.0, "scale": 1e3}
_BOUND = 1e9
# The smallest link mass (kg) and principal moment of inertia (kg m²) accepted: the engines refuse moving bodies below
# their own floors (MuJoCo: 1e-15); a real link of a hand weighs grams and has moments of 1e-8 and more.
MIN_MASS, MIN_INERTIA = 1e-6, 1e-12

# Attributes that hold numbers, wherever they sit (inertials and dynamics included: the simulators read them all).
_NUMERIC = frozenset(
    {"xyz", "rpy", "size", "radius", "length", "scale", "lower", "upper", "effort", "velocity", "value", "damping",
     "friction", "ixx", "ixy", "ixz", "iyy", "iyz", "izz", "multiplier", "offset", "rgba"}
)  # fmt: skip


_COUNTS = {"xyz": 3, "rpy": 3, "size": 3, "scale": 3, "rgba": 4}  # numbers per attribute; any other: one


def _check_finite(root: ET.Element, numbers: _Numbers) -> None:
    for element in root.iter():
        for attribute in _NUMERIC.intersection(element.keys()):
            numbers.floats(element, attribute, None, _COUNTS.get(attribute, 1))


def _check_inertials(root: ET.Element, numbers: _Numbers) -> None:
    """A link's mass must be positive and its inertia matrix positive definite: the engines refuse a moving body
    without (MuJoCo: "inertia must have positive eigenvalues"), so every trial would fail far from the number."""
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        mass = inertial.find("mass")
        if mass is not None and numbers.floats(mass, "value", None, 1)[0] < MIN_MASS:
            raise ConfigError(
                f"{numbers.where(mass)} <mass> value: link {link.get('name')!r}: must be at least {MIN_MASS:g} kg, "
                f"got {mass.get('value')!r}"
            )
        inertia = inertial.find("inertia")
        if inertia is not None:
            ixx, ixy, ixz, iyy, iyz, izz = (
                numbers.floats(inertia, k, "0", 1)[0] for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
            )
            matrix = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
            if np.linalg.eigvalsh(matrix).min() < MIN_INERTIA:
                raise ConfigError(
                    f"{numbers.where(inertia)} <inertia>: link {link.get('name')!r}: the inertia matrix must be "
                    f"positive definite, every principal moment at least {MIN_INERTIA:g} kg m² (ixx={ixx:g} "
                    f"iyy={iyy:g} izz={izz:g} ixy={ixy:g} ixz={ixz:g} iyz={iyz:g})"
                )


def _parse_with_lines(path: Path) -> tuple[ET.Element, dict[ET.Element, int]]:
    """An ElementTree of the file plus the line each element starts on (ElementTree keeps no positions)."""
    builder, lines = ET.TreeBuilder(), {}
    parser = expat.ParserCreate()

    def start(tag: str, attributes: dict[str, str]) -> None:
        lines[builder.start(tag, attributes)] = parser.CurrentLineNumber

    parser.StartElementHandler = start
    parser.EndElementHandler = builder.end
    parser.CharacterDataHandler = builder.data
    try:
        parser.Parse(path.read_bytes(), True)
    except expat.ExpatError as exc:
        raise ConfigError(f"{path}:{exc.lineno}: malformed URDF: {expat.errors.messages[exc.code]}") from exc
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror or exc}") from exc
    return builder.close(), lines


_EYE3 = np.eye(3)
_DIAG4 = [0, 1, 2, 3]


@dataclasses.dataclass
class UrdfTree:
    path: Path
    links: list[str]
    joints: list[UrdfJoint]  # topological order: a parent's frame is known before its children's
    root_link: str
    collision_shapes: list[tuple]  # (link, kind, size, T_shape_link, mesh file) for recordings

    @cached_property
    def parent_joint(self) -> dict[str, UrdfJoint]:
        return {j.child: j for j in self.joints}

    @cached_property
    def movable_joints(self) -> list[str]:
        return [j.name for j in self.joints if j.kind != "fixed"]

    @cached_property
    def _column(self) -> dict[str, int]:
        return {name: i for i, name in enumerate(self.movable_joints)}

    @staticmethod
    def parse(path: Path) -> UrdfTree:
        root, lines = _parse_with_lines(path)
        numbers = _Numbers(path, lines)
        _check_finite(root, numbers)
        _check_inertials(root, numbers)
        links = [link.get("name") for link in root.findall("link")]
        joints = []
        for j in root.findall("joint"):
            if j.find("parent") is None or j.find("child") is None or not j.get("name") or not j.get("type"):
                raise ConfigError(f"{path}: joint {j.get('name')!r} needs a name, a type, <parent> and <child>")
            kind, limit = j.get("type"), j.find("limit")
            if kind not in _JOINT_KINDS:
                raise ConfigError(
                    f"{numbers.where(j)} joint {j.get('name')!r}: type {kind!r} is not supported "
                    f"({', '.join(_JOINT_KINDS)}); egbench would otherwise move it as the wrong kind"
                )
            if kind in ("revolute", "prismatic") and (
                limit is None or None in (limit.get("lower"), limit.get("upper"))
            ):
                raise ConfigError(
                    f"{numbers.where(j)} joint {j.get('name')!r}: a {kind} joint needs <limit lower=... upper=...> "
                    "(without, its range would be (0, 0): a frozen joint)"
                )
            axis_el = j.find("axis")
            axis = np.array(numbers.floats(axis_el, "xyz", "1 0 0", 3) if axis_el is not None else [1.0, 0.0, 0.0])
            if not axis.any():
                raise ConfigError(f"{numbers.where(axis_el)} <axis> xyz: joint {j.get('name')!r}: must not be zero")
            if not 1e-6 <= math.hypot(*axis) <= 1e6:  # normalised below: numerically zero or overflowing
                raise ConfigError(
                    f"{numbers.where(axis_el)} <axis> xyz: joint {j.get('name')!r}: its length must lie within "
                    f"[1e-6, 1e6], got {axis_el.get('xyz')!r}"
                )
            if kind == "continuous":  # URDF: a revolute joint without limits (a <limit> only sets effort/velocity)
                lo, hi = -math.inf, math.inf
            elif kind == "fixed":
                lo = hi = 0.0
            else:
                lo, hi = numbers.floats(limit, "lower", None, 1)[0], numbers.floats(limit, "upper", None, 1)[0]
                if lo > hi:
                    raise ConfigError(
                        f"{numbers.where(limit)} <limit> joint {j.get('name')!r}: lower {lo:g} is above upper {hi:g}"
                    )
            joints.append(
                UrdfJoint(
                    name=j.get("name"),
                    kind=kind,
                    parent=j.find("parent").get("link"),
                    child=j.find("child").get("link"),
                    T_origin=numbers.origin(j),
                    axis=axis / np.linalg.norm(axis),
                    limits=(lo, hi),
                )
            )
        children = {j.child for j in joints}
        roots = [name for name in links if name not in children]
        if len(roots) != 1:
            raise ConfigError(f"{path}: expected one root link, found {roots}")
        by_parent: dict[str, list[UrdfJoint]] = {}
        for j in joints:
            by_parent.setdefault(j.parent, []).append(j)
        order, frontier = [], [roots[0]]
        while frontier:
            link = frontier.pop(0)
            for j in by_parent.get(link, []):
                order.append(j)
                frontier.append(j.child)
        shapes = []
        for link in root.findall("link"):
            for col in link.findall("collision"):
                geom = col.find("geometry")
                shape = geom[0] if geom is not None and len(geom) else None
                if shape is None:
                    continue
                size = numbers.shape_size(shape)
                mesh_file = str((path.parent / shape.get("filename", "")).resolve())
                shapes.append((link.get("name"), shape.tag, size, numbers.origin(col), mesh_file))
        return UrdfTree(path, links, order, roots[0], shapes)

    @cached_property
    def _motion_terms(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Per revolute joint the cross-product matrix K of its axis and K @ K (Rodrigues' formula's terms)."""
        terms = {}
        for j in self.joints:
            if j.kind not in ("fixed", "prismatic"):
                kx, ky, kz = j.axis
                K = np.array([[0, -kz, ky], [kz, 0, -kx], [-ky, kx, 0]])
                terms[j.name] = (K, K @ K)
        return terms

    @cached_property
    def _frame_steps(self) -> tuple[list[tuple[str, str, np.ndarray, str, int, np.ndarray]], list[int], np.ndarray]:
        """What ``frames`` needs, looked up once (the default IK evaluates the kinematics ~1700 times per trial, and
        the lookups cost a few µs per joint each time): per joint in order (parent, child, T_origin, kind, column —
        into q for a prismatic joint, into the rotations for a revolute one — axis); the q columns of the revolute
        joints; their Rodrigues terms K and K @ K stacked (J, 2, 3, 3)."""
        column, terms = self._column, self._motion_terms
        steps, revolute = [], []
        for j in self.joints:
            if j.name in terms:
                steps.append((j.parent, j.child, j.T_origin, j.kind, len(revolute), j.axis))
                revolute.append(column[j.name])
            else:
                steps.append((j.parent, j.child, j.T_origin, j.kind, column.get(j.name, -1), j.axis))
        stacked = np.array([terms[j.name] for j in self.joints if j.name in terms]).reshape(-1, 2, 3, 3)
        return steps, revolute, stacked

    def frames(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Link frames in the root frame for movable-joint values (B, M) in ``movable_joints`` order."""
        B = len(q)
        steps, revolute, KK = self._frame_steps
        identity = np.zeros((B, 4, 4))
        identity[:, _DIAG4, _DIAG4] = 1.0
        # Every revolute joint's motion at once: Rodrigues' formula (axis_angle_matrices with the axis terms computed
        # once) is elementwise, so one pass over (B, J, 3, 3) gives each element by the same operations as a pass
        # per joint, bit for bit, with a few numpy calls instead of about ten per joint.
        motions = np.zeros((B, len(revolute), 4, 4))
        if revolute:
            value = q[:, revolute]
            s = np.sin(value)[:, :, None, None]
            c = np.cos(value)[:, :, None, None]
            motions[:, :, 3, 3] = 1.0
            motions[:, :, :3, :3] = _EYE3 + s * KK[:, 0] + (1 - c) * KK[:, 1]
        frames = {self.root_link: identity}
        for parent, child, T_origin, kind, column, axis in steps:
            T = frames[parent] @ T_origin
            if kind == "prismatic":
                motion = identity.copy()
                motion[:, :3, 3] = q[:, column][:, None] * axis
                T = T @ motion
            elif kind != "fixed":
                T = T @ motions[:, column]
            frames[child] = T
        return frames
