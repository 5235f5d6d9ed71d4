"""The registry over entry points, exercised with a test-only distribution written to a temporary path."""

import importlib.metadata as md
import subprocess
import sys
import textwrap

import pytest

from egbench.errors import PluginLoadError, UnknownPluginError
from egbench.registry import Registry


@pytest.fixture
def test_distribution(tmp_path, monkeypatch):
    """A distribution 'egbench-testdist' with a generator, a broken generator and an invalid IK solver."""
    (tmp_path / "egbench_testdist.py").write_text(
        textwrap.dedent(
            """
            class Generator:
                def propose(self, cloud, gripper, rng):
                    return []

            class NotASolver:
                pass

            class NeedsTorchAndMore(Generator):
                requires = ("torch", "egbench_no_such_module pip install no-such-module")
            """
        )
    )
    info = tmp_path / "egbench_testdist-0.3.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: egbench-testdist\nVersion: 0.3.1\n")
    (info / "entry_points.txt").write_text(
        "[egbench.contact_generators]\n"
        "testgen = egbench_testdist:Generator\n"
        "broken = egbench_testdist_missing:Generator\n"
        "needy = egbench_testdist:NeedsTorchAndMore\n"
        "[egbench.ik_solvers]\n"
        "notasolver = egbench_testdist:NotASolver\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    (dist,) = md.distributions(path=[str(tmp_path)])
    return list(dist.entry_points)


def test_lists_names_with_provenance_without_importing(test_distribution):
    registry = Registry(test_distribution)
    assert registry.names("contact_generators") == ["broken", "needy", "testgen"]
    info = registry.info("contact_generators", "testgen")
    assert (info.distribution, info.version, info.group) == ("egbench-testdist", "0.3.1", "egbench.contact_generators")
    assert "egbench_testdist" not in sys.modules


def test_get_loads_and_caches(test_distribution):
    registry = Registry(test_distribution)
    cls = registry.get("contact_generators", "testgen")
    assert cls.__name__ == "Generator" and registry.get("contact_generators", "testgen") is cls


def test_unknown_name_lists_known_ones_and_suggests(test_distribution):
    registry = Registry(test_distribution)
    with pytest.raises(UnknownPluginError) as exc:
        registry.get("contact_generators", "testgne")
    message = str(exc.value)
    assert "known: broken, needy, testgen" in message and "Did you mean 'testgen'?" in message
    assert "\n" not in message


def test_import_failure_names_plugin_and_distribution_and_spares_the_rest(test_distribution):
    registry = Registry(test_distribution)
    with pytest.raises(PluginLoadError, match=r"'broken' \(egbench-testdist 0.3.1.*ModuleNotFoundError"):
        registry.get("contact_generators", "broken")
    assert registry.load_status("contact_generators", "broken").startswith("failed")
    assert registry.load_status("contact_generators", "testgen") == "ok"


def test_plugin_without_its_methods_is_rejected_on_load(test_distribution):
    registry = Registry(test_distribution)
    with pytest.raises(PluginLoadError, match="lacks solve"):
        registry.get("ik_solvers", "notasolver")


def test_disabled_plugins_are_hidden(test_distribution):
    registry = Registry(test_distribution, disabled=["testgen"])
    assert registry.names("contact_generators") == ["broken", "needy"]
    with pytest.raises(UnknownPluginError, match="disabled"):
        registry.get("contact_generators", "testgen")


def test_same_name_from_two_distributions_is_a_conflict(test_distribution):
    builtin = [ep for ep in md.entry_points(group="egbench.contact_generators") if ep.name == "random"]
    clash = md.EntryPoint("random", "egbench_testdist:Generator", "egbench.contact_generators")
    clash = clash._for(test_distribution[0].dist)
    registry = Registry([*builtin, clash])
    assert registry.conflicts and "random" in registry.conflicts[0]
    with pytest.raises(PluginLoadError, match="declared by both egbench and egbench-testdist"):
        registry.get("contact_generators", "random")


def test_builtins_are_registered_like_third_party_plugins(registry):
    assert "mujoco" in registry.names("simulators")
    assert {"barrett_bh8_280", "parallel_jaw"} <= set(registry.names("grippers"))
    assert registry.info("simulators", "mujoco").distribution == "egbench"
    for kind in ("simulators", "contact_generators", "ik_solvers", "object_sets"):
        for name in registry.names(kind):
            assert registry.load_status(kind, name) == "ok", (kind, name)


def _fresh_python(code: str) -> str:
    """What ``code`` prints in a new interpreter (nothing imported yet)."""
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()


def test_importing_egbench_imports_no_heavy_dependency():
    """Every module of the core package, imported together, pulls in no simulator, torch, ray or rerun."""
    code = (
        "import importlib, pkgutil, sys, egbench\n"
        "names = [m.name for m in pkgutil.walk_packages(egbench.__path__, 'egbench.')]\n"
        "names = [n for n in names if n != 'egbench.cli.__main__']\n"
        "for name in names: importlib.import_module(name)\n"
        "assert len(names) > 40, names\n"
        "heavy = [m for m in ('mujoco', 'pybullet', 'sapien', 'torch', 'ray', 'rerun') if m in sys.modules]\n"
        "print(','.join(heavy))"
    )
    assert _fresh_python(code) == ""


def test_plugin_facing_names_are_importable_from_egbench_lazily():
    code = (
        "import sys, egbench\n"
        "assert 'numpy' not in sys.modules and 'egbench.interfaces' not in sys.modules\n"
        "from egbench import ContactSet, Gripper, ObjectAsset, Scene, TrialSpec\n"
        "from egbench.interfaces import ContactSet as C, Scene as S\n"
        "from egbench.hands.gripper import Gripper as G\n"
        "assert ContactSet is C and Scene is S and Gripper is G\n"
        "assert sorted(egbench.__all__) == sorted(dir(egbench))\n"
        "assert all(getattr(egbench, name) is not None for name in egbench.__all__)\n"
        "try:\n"
        "    egbench.NoSuchThing\n"
        "except AttributeError as exc:\n"
        "    print(exc)\n"
    )
    assert _fresh_python(code) == "module 'egbench' has no attribute 'NoSuchThing'"


def test_every_core_package_ships():
    """A subpackage missing from pyproject's package list works in an editable install and is absent from a wheel."""
    import tomllib
    from pathlib import Path

    repo = Path(__file__).resolve().parents[1]
    listed = set(tomllib.loads((repo / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(repo).parts) for p in (repo / "egbench").rglob("__init__.py")}
    assert found <= listed, sorted(found - listed)


def test_engines_and_heavy_parts_are_extras_that_all_and_the_install_script_cover():
    import tomllib
    from pathlib import Path

    from egbench.registry import EXTRA_MODULES, Registry, Requirement

    repo = Path(__file__).resolve().parents[1]
    project = tomllib.loads((repo / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    core = " ".join(project["dependencies"])
    assert set(EXTRA_MODULES) <= set(extras) - {"all", "dev"}
    # every heavy module a built-in plugin declares is one an extra provides, so its status names that extra
    registry = Registry.default()
    declared = {
        Requirement.parse(text).extra
        for kind in ("simulators", "ik_solvers", "contact_generators", "object_sets")
        for name in registry.names(kind)
        if registry.info(kind, name).distribution == "egbench"
        for text in getattr(registry.get(kind, name), "requires", ())
    }
    assert declared == {"mujoco", "pybullet", "sapien", "learning"}
    assert extras["all"] == [f"egbench[{','.join(sorted(EXTRA_MODULES, key=list(extras).index))}]"]
    for heavy in ("mujoco", "pybullet", "sapien", "torch", "ray"):
        assert heavy not in core
    assert "-e '.[dev,all]'" in (repo / "scripts" / "install.sh").read_text()


def test_plugins_name_the_extra_they_lack():
    # mujoco and torch as if not installed: their plugins say which extra brings them; the others still load
    code = (
        "import sys\n"
        "sys.modules['mujoco'] = None; sys.modules['torch'] = None\n"
        "from egbench.registry import Registry\n"
        "r = Registry.default()\n"
        "for kind, name in [('simulators', 'mujoco'), ('ik_solvers', 'sac'), ('simulators', 'pybullet'),"
        " ('contact_generators', 'random')]:\n"
        "    print(r.load_status(kind, name))\n"
    )
    assert _fresh_python(code).splitlines() == [
        "needs the mujoco extra (mujoco missing): pip install 'egbench[mujoco]'",
        "needs the learning extra (torch missing): pip install 'egbench[learning]'",
        "ok",
        "ok",
    ]


def test_a_plugin_failing_on_a_missing_engine_names_its_extra():
    from egbench.registry import extra_for_import_error

    try:
        import mujoco_that_is_not_there  # noqa: F401
    except ModuleNotFoundError as exc:
        assert extra_for_import_error(exc) is None
    exc = ModuleNotFoundError("No module named 'sapien.core'", name="sapien.core")
    assert extra_for_import_error(exc) == "sapien"
    wrapped = RuntimeError("plugin failed")
    wrapped.__cause__ = ModuleNotFoundError("No module named 'torchrl'", name="torchrl")
    assert extra_for_import_error(wrapped) == "learning"


def test_a_name_that_breaks_the_naming_rule_is_listed_as_invalid_not_ok(test_distribution):

    bad = md.EntryPoint("Bad-Name", "egbench_testdist:Generator", "egbench.contact_generators")
    registry = Registry([*test_distribution, bad])
    # listed, so it can be shown
    assert registry.names("contact_generators") == ["Bad-Name", "broken", "needy", "testgen"]
    assert registry.load_status("contact_generators", "Bad-Name").startswith("invalid name: suites accept only")
    assert registry.load_status("contact_generators", "testgen") == "ok"
    with pytest.raises(UnknownPluginError) as exc:  # not offered as a known name either
        registry.get("contact_generators", "bad_name")
    assert "Bad-Name" not in str(exc.value)


def test_egbench_ships_py_typed():
    import tomllib
    from pathlib import Path

    repo = Path(__file__).resolve().parents[1]
    assert (repo / "egbench" / "py.typed").is_file()
    data = tomllib.loads((repo / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    assert "py.typed" in data["egbench"]


_HIDE_TORCH = """
import importlib.abc, sys
class _NoTorch(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "torch" or name.startswith("torch."):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
sys.meta_path.insert(0, _NoTorch())
sys.argv = ["egbench", *sys.argv[1:]]
from egbench.cli import main
main()
"""


def test_a_plugin_whose_heavy_dependency_is_missing_is_listed_and_refused_as_such(tmp_path):
    """Without torch, `egbench plugins` shows sac and efficientgrasp as missing it (not "ok"), and a suite that uses
    one is refused by validate in one line naming the file, the field and the install command."""
    import subprocess
    import sys

    from conftest import REPO, write_suite

    def egbench(*args):
        command = [sys.executable, "-c", _HIDE_TORCH, *map(str, args)]
        return subprocess.run(command, capture_output=True, text=True, cwd=REPO, timeout=300)

    out = egbench("plugins")
    assert out.returncode == 0, out.stderr
    rows = {line.split("│")[1].strip(): line for line in out.stdout.splitlines() if line.count("│") >= 5}
    for name in ("sac", "efficientgrasp"):
        assert "torch missing" in rows[name] and "pip install 'egbench[learning]'" in rows[name], rows[name]
    assert rows["analytic"].split("│")[5].strip() == "ok"
    suite = write_suite(tmp_path / "s.yaml", ik_solvers=["sac"])
    out = egbench("validate", suite)
    lines = out.stderr.strip().splitlines()
    assert out.returncode != 0 and len(lines) == 1 and "Traceback" not in out.stderr, out.stderr
    assert f"{suite}:" in lines[0] and "ik_solvers.0: ik solver 'sac' needs torch" in lines[0], lines[0]


def test_a_third_party_plugin_declares_its_heavy_modules_as_the_built_ins_do(test_distribution):
    # one path for every plugin: torch is installed here, the other module is not and keeps the author's hint
    registry = Registry(test_distribution)
    assert registry.load_status("contact_generators", "needy") == (
        "missing: egbench_no_such_module (pip install no-such-module)"
    )
    with pytest.raises(PluginLoadError, match=r"^suite.yaml:3: contact generator 'needy' needs egbench_no_such_module"):
        registry.check_requirements("contact_generators", "needy", "suite.yaml:3:")
