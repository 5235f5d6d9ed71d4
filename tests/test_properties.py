"""Property-based attacks on every input a user writes: suite YAML, gripper.yaml, URDF numbers and object meshes.

Each generated input is either accepted — and then what egbench computes from it is finite and not silently zero
(trials to run, finite protocol numbers, finite fingertip workspaces, objects with a positive mass and volume) — or
refused with an ``EgbenchError`` of one line per problem, each naming the file (for YAML, the line and the field).
Never a traceback of another kind. The loaders are the ones ``egbench validate`` and ``egbench run`` call.
"""

from __future__ import annotations

import copy
import math
import re
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import REPO
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from egbench.errors import EgbenchError

FAST = settings(
    max_examples=40,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

# Values a user (or a typo) puts where a number, a name or a list belongs.
NASTY = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1, 10**9, 10**30, -(10**30), 1e-300, 1e308, 0.5]),
    st.integers(min_value=-(10**12), max_value=10**12),
    st.text(max_size=12),
    st.sampled_from(["", "nan", ".inf", "1e7", "~", "yes", "mujoco", "parallel_jaw"]),
    st.none(),
    st.booleans(),
    st.lists(st.integers(-3, 3), max_size=3),
    st.dictionaries(st.sampled_from(["name", "x", "count"]), st.integers(-2, 2), max_size=2),
)


def _refused_in_one_line(exc: BaseException, path: Path) -> str:
    """An EgbenchError of one line per problem (a schema reports all its errors at once), each naming the file."""
    message = str(exc)
    assert isinstance(exc, EgbenchError), f"{type(exc).__name__} is not a one-line refusal: {message}"
    for line in message.strip().splitlines():
        assert str(path) in line or path.name in line, message
    return message


# --- suite YAML ------------------------------------------------------------------------------------------------------
SUITE_FIELDS = [
    ("seed",),
    ("name",),
    ("trials_per_object",),
    ("workers",),
    ("simulators",),
    ("grippers",),
    ("generators", 0),
    ("object_sets", 0, "count"),
    ("object_sets", 0, "name"),
    ("overrides", "hold_s"),
    ("overrides", "lift_height"),
    ("overrides", "success_height"),
    ("overrides", "min_fingers"),
    ("overrides", "trial_timeout_s"),
    ("overrides", "ik_attempts"),
    ("overrides", "camera"),
    ("overrides", "no_such_setting"),
    ("no_such_field",),
]
BASE_SUITE = {
    "name": "prop",
    "seed": 7,
    "simulators": ["mujoco"],
    "grippers": ["parallel_jaw"],
    "generators": ["random"],
    "ik_solvers": ["analytic"],
    "object_sets": [{"name": "primitives", "count": 2}],
    "trials_per_object": 2,
    "overrides": {"hold_s": 1.0},
}


def _set(data: dict, where: tuple, value) -> dict:
    data = copy.deepcopy(data)
    target = data
    for key in where[:-1]:
        target = target[key]
    target[where[-1]] = value
    return data


def _finite_numbers(value) -> bool:
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, dict):
        return all(_finite_numbers(v) for v in value.values())
    if isinstance(value, list):
        return all(_finite_numbers(v) for v in value)
    return True


@FAST
@given(where=st.sampled_from(SUITE_FIELDS), value=NASTY)
def test_a_suite_with_any_value_anywhere_is_accepted_or_refused_in_one_line_naming_the_field(where, value, registry):
    from egbench.config.suite import expand, load_suite

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "s.yaml"
        path.write_text(yaml.safe_dump(_set(BASE_SUITE, where, value), sort_keys=False))
        try:
            specs = expand(load_suite(path), registry)
        except Exception as exc:  # the property: which exceptions, and what they say
            message = _refused_in_one_line(exc, path)
            assert re.search(rf"{re.escape(path.name)}:\d+", message), message  # the line
            field = next(k for k in reversed(where) if isinstance(k, str))
            assert field in message or where[0] in message, message
            return
    assert specs, "an accepted suite expands to trials"
    assert all(_finite_numbers(s.protocol) for s in specs)


@FAST
@given(text=st.text(alphabet=st.sampled_from(list("abc: -[]{}&*!|>'\"#\n\t0.9e%@`,?")), max_size=120))
def test_any_text_as_a_suite_is_refused_in_one_line_naming_the_file(text, registry):
    from egbench.config.suite import expand, load_suite

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "s.yaml"
        path.write_text(text)
        with pytest.raises(Exception) as caught:  # no text of these characters is a whole suite
            expand(load_suite(path), registry)
        _refused_in_one_line(caught.value, path)


@FAST
@given(data=st.binary(max_size=64))
def test_any_bytes_as_a_suite_are_refused_in_one_line(data, registry):
    from egbench.config.suite import load_suite

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "s.yaml"
        path.write_bytes(data)
        with pytest.raises(Exception) as caught:
            load_suite(path)
        _refused_in_one_line(caught.value, path)


# --- gripper.yaml and URDF numbers ----------------------------------------------------------------------------------
JAW = REPO / "grippers" / "parallel_jaw"
JAW_SPEC = yaml.safe_load((JAW / "gripper.yaml").read_text())
GRIPPER_FIELDS = [
    ("palm", "xyz"),
    ("palm", "xyz", 1),
    ("palm", "approach"),
    ("palm", "approach", 2),
    ("fingers", 0, "tip"),
    ("fingers", 0, "tip", 0),
    ("fingers", 1, "pad_normal"),
    ("fingers", 1, "pad_normal", 1),
    ("fingers", 0, "link"),
    ("actuators", 0, "range"),
    ("actuators", 0, "range", 1),
    ("actuators", 0, "open"),
    ("actuators", 0, "squeeze"),
    ("actuators", 0, "max_force"),
    ("actuators", 0, "kp"),
    ("actuators", 0, "joint"),
    ("couplings", 0, "a"),
    ("couplings", 0, "b"),
    ("friction",),
    ("name",),
]


def _accepted_gripper_is_sound(folder: Path) -> None:
    """What an accepted gripper gives: a workspace of finite fingertips that moves, finite ranges."""
    from egbench.hands.gripper import Gripper

    g = Gripper.load(folder)
    tips, actuators = g.workspace(16)
    assert np.all(np.isfinite(tips)) and np.all(np.isfinite(actuators))
    assert np.all(np.isfinite(g.actuator_ranges)) and np.all(np.diff(g.actuator_ranges, axis=1) > 0)
    assert np.all(np.isfinite(g.collision_points_palm(g.open_actuators)))


@FAST
@given(where=st.sampled_from(GRIPPER_FIELDS), value=NASTY)
def test_a_gripper_yaml_with_any_value_is_accepted_and_sound_or_refused_in_one_line(where, value):
    from egbench.hands.gripper import Gripper

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "jaw"
        shutil.copytree(JAW, folder)
        (folder / "gripper.yaml").write_text(yaml.safe_dump(_set(JAW_SPEC, where, value), sort_keys=False))
        try:
            Gripper.load(folder)
        except Exception as exc:
            message = _refused_in_one_line(exc, folder / "gripper.yaml")
            field = next(k for k in reversed(where) if isinstance(k, str))
            assert field in message, message
            return
        _accepted_gripper_is_sound(folder)


JAW_URDF = (JAW / "parallel_jaw.urdf").read_text()
# Every number of the URDF, as (start, end) of its text: each example replaces one of them.
URDF_NUMBERS = [m.span() for m in re.finditer(r"(?<=[\" ])-?\d+(\.\d+)?(e-?\d+)?(?=[\" ])", JAW_URDF)]
NUMBER = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["0", "-0.05", "1e308", "1e-300", "-1e9", "nan", "inf", "", "x", "1 2"]),
)


@FAST
@given(index=st.integers(0, len(URDF_NUMBERS) - 1), number=NUMBER)
def test_a_urdf_with_any_number_anywhere_is_accepted_and_sound_or_refused_with_its_line(index, number):
    from egbench.hands.gripper import Gripper

    start, end = URDF_NUMBERS[index]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "jaw"
        shutil.copytree(JAW, folder)
        urdf = folder / "parallel_jaw.urdf"
        urdf.write_text(JAW_URDF[:start] + number + JAW_URDF[end:])
        try:
            Gripper.load(folder)
        except Exception as exc:
            message = _refused_in_one_line(exc, urdf)
            assert re.search(r"parallel_jaw\.urdf(:\d+)?:? ", message), message
            return
        _accepted_gripper_is_sound(folder)
        import mujoco

        from egbench_mujoco.model import _import_urdf

        _import_urdf(mujoco, urdf).compile()  # what egbench accepts, its MuJoCo backend compiles as a trial does


# --- meshes ---------------------------------------------------------------------------------------------------------
def _obj(vertices: np.ndarray, faces: np.ndarray) -> str:
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    return "\n".join(lines) + "\n"


COORDINATE = st.one_of(
    st.floats(-0.1, 0.1),
    st.sampled_from([0.0, 1e-9, -1e-9, 1e6, float("nan"), float("inf")]),
)


@settings(FAST, max_examples=25)
@given(
    vertices=st.lists(st.tuples(COORDINATE, COORDINATE, COORDINATE), min_size=0, max_size=10),
    scale=st.sampled_from([1.0, 1e-6, 1e3]),
    data=st.data(),
)
def test_an_object_mesh_is_loaded_with_a_positive_mass_and_volume_or_refused_naming_its_file(vertices, scale, data):
    """A YCB-style folder with a generated OBJ: any points, flat, tiny, huge or not finite, with any faces."""
    from egbench.objects.ycb import YcbConfig, YcbObjectSet

    v = np.array(vertices, float).reshape(-1, 3) * scale
    faces = np.array(
        data.draw(st.lists(st.tuples(*[st.integers(0, max(len(v) - 1, 0))] * 3), max_size=12)) if len(v) else [],
        int,
    ).reshape(-1, 3)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "ycb"
        (root / "001_thing").mkdir(parents=True)
        path = root / "001_thing" / "001_thing.obj"
        path.write_text(_obj(v, faces))
        objects = YcbObjectSet(YcbConfig(root=str(root)), seed=0)
        try:
            asset = objects.load("001_thing")
            moments, _ = asset.hull_inertia
        except Exception as exc:
            _refused_in_one_line(exc, path)
            return
    assert math.isfinite(asset.mass) and asset.mass > 0
    assert np.all(np.isfinite(asset.vertices)) and np.all(np.isfinite(asset.hull_vertices))
    assert np.all(np.isfinite(moments)) and np.all(moments > 0)
