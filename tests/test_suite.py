import pytest
from conftest import REPO, write_suite

from egbench.config.suite import expand, load_suite
from egbench.errors import ConfigError


def test_expansion_is_the_cartesian_product(tmp_path, registry):
    path = write_suite(tmp_path / "s.yaml", grippers=["parallel_jaw", "barrett_bh8_280"])
    specs = expand(load_suite(path), registry)
    assert len(specs) == 2 * 2 * 2  # grippers × objects × trials
    assert len({s.trial_id for s in specs}) == len(specs)


def test_expansion_and_seeds_are_deterministic(tmp_path, registry):
    path = write_suite(tmp_path / "s.yaml", grippers=["parallel_jaw", "barrett_bh8_280"])
    a = expand(load_suite(path), registry)
    b = expand(load_suite(path), registry)
    assert [(s.trial_id, s.seed) for s in a] == [(s.trial_id, s.seed) for s in b]


def test_seed_pairs_trials_across_grippers_and_changes_with_the_suite_seed(tmp_path, registry):
    path = write_suite(tmp_path / "s.yaml", grippers=["parallel_jaw", "barrett_bh8_280"])
    specs = expand(load_suite(path), registry)
    by_coords = {}
    for s in specs:
        by_coords.setdefault((s.object_name, s.trial_index), set()).add(s.seed)
    assert all(len(seeds) == 1 for seeds in by_coords.values())  # same object, same pose for every gripper
    assert len({next(iter(v)) for v in by_coords.values()}) == len(by_coords)
    other = expand(load_suite(write_suite(tmp_path / "t.yaml", seed=8)), registry)
    assert {s.seed for s in other}.isdisjoint({s.seed for s in specs})


def test_unknown_plugin_is_one_line_with_known_names(tmp_path, registry):
    path = write_suite(tmp_path / "s.yaml", generators=["randon"])
    with pytest.raises(ConfigError) as exc:
        expand(load_suite(path), registry)
    message = str(exc.value)
    assert "\n" not in message
    line = path.read_text().splitlines().index("- randon") + 1
    assert f"{path}:{line} generators.0.name: unknown contact generator 'randon'" in message
    assert "known: dataset, efficientgrasp, random" in message and "Did you mean 'random'?" in message


def test_malformed_yaml_names_the_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: x\nsimulators: [mujoco\ngrippers: [parallel_jaw]\n")
    with pytest.raises(ConfigError, match=r"bad.yaml:3:\d+: malformed YAML"):
        load_suite(path)


def test_schema_errors_name_line_and_field(tmp_path):
    path = write_suite(tmp_path / "s.yaml", trials_per_object=0, colour="blue")
    with pytest.raises(ConfigError) as exc:
        load_suite(path)
    lines = str(exc.value).splitlines()
    assert any("trials_per_object" in line and "s.yaml:" in line for line in lines)
    assert any("colour: Extra inputs are not permitted" in line for line in lines)


def test_plugin_options_are_checked_against_the_plugins_config(tmp_path, registry):
    path = write_suite(tmp_path / "s.yaml", generators=[{"name": "random", "options": {"candidatez": 5}}])
    with pytest.raises(ConfigError, match=r"s.yaml:\d+ generators.0.options.candidatez: Extra inputs"):
        expand(load_suite(path), registry)


def test_protocol_overrides_are_closed(tmp_path, registry):
    path = write_suite(tmp_path / "s.yaml", overrides={"hold_seconds": 5})
    with pytest.raises(ConfigError, match=r"overrides.hold_seconds: Extra inputs"):
        expand(load_suite(path), registry)


def test_object_set_filters_and_random_pick(tmp_path, registry):
    sets = [{"name": "pybullet_data", "include": ["random_urdfs/*"], "count": 3, "pick": "random"}]
    specs = expand(load_suite(write_suite(tmp_path / "s.yaml", object_sets=sets, trials_per_object=1)), registry)
    names = [s.object_name for s in specs]
    assert len(names) == 3 and all(n.startswith("random_urdfs/") for n in names)
    again = expand(load_suite(write_suite(tmp_path / "t.yaml", object_sets=sets, trials_per_object=1)), registry)
    assert names == [s.object_name for s in again]


def test_quickstart_suite_is_valid(registry):
    from conftest import REPO

    specs = expand(load_suite(REPO / "suites" / "quickstart.yaml"), registry)
    objects = {(s.object_set, s.object_name) for s in specs}
    assert len(objects) >= 5 and {s.gripper for s in specs} == {"barrett_bh8_280", "parallel_jaw"}
    assert all(s.trial_index < 2 for s in specs) and max(s.trial_index for s in specs) == 1
    assert {s.simulator for s in specs} == {"mujoco", "pybullet", "sapien"}
    # Same trial on every backend: the same seed, so the same object pose and camera.
    seeds = {}
    for s in specs:
        seeds.setdefault((s.gripper, s.object_set, s.object_name, s.trial_index), set()).add(s.seed)
    assert all(len(v) == 1 for v in seeds.values())


def test_one_plugin_twice_with_different_options(tmp_path, registry):
    generators = [
        {"name": "random", "options": {"candidates": 100}},
        {"name": "random", "options": {"candidates": 200}},
    ]
    specs = expand(load_suite(write_suite(tmp_path / "s.yaml", generators=generators)), registry)
    assert len(specs) == 8 and len({s.trial_id for s in specs}) == 8
    assert {s.plugin_options["generator"]["candidates"] for s in specs} == {100, 200}


def test_all_option_errors_are_reported_together(tmp_path, registry):
    path = write_suite(
        tmp_path / "s.yaml",
        generators=[{"name": "random", "options": {"top": 1}}],
        ik_solvers=[{"name": "analytic", "options": {"tolerance": -1}}],
    )
    with pytest.raises(ConfigError) as exc:
        expand(load_suite(path), registry)
    message = str(exc.value)
    assert "generators.0.options.top" in message and "ik_solvers.0.options.tolerance" in message


def test_a_gripper_path_is_relative_to_the_suite_file(tmp_path, registry):
    import shutil

    from conftest import REPO

    (tmp_path / "suites").mkdir()
    shutil.copytree(REPO / "grippers" / "parallel_jaw", tmp_path / "my_jaw")
    path = write_suite(tmp_path / "suites" / "s.yaml", grippers=[{"name": "my_jaw", "path": "../my_jaw"}])
    spec = expand(load_suite(path), registry)[0]
    assert spec.plugin_options["gripper"]["path"] == str(tmp_path / "my_jaw")


def test_duplicate_keys_are_an_error_not_a_silent_override(tmp_path):
    path = tmp_path / "dup.yaml"
    path.write_text("name: x\ntrials_per_object: 5\nseed: 1\ntrials_per_object: 1\n")
    with pytest.raises(ConfigError, match=r"dup.yaml:4: duplicate key 'trials_per_object' \(first on line 2\)"):
        load_suite(path)


def test_object_set_options_are_checked(tmp_path, registry):
    sets = [{"name": "primitives", "count": 2, "options": {"min_size": 0.09, "max_size": 0.05, "shapes": []}}]
    with pytest.raises(ConfigError) as exc:
        expand(load_suite(write_suite(tmp_path / "s.yaml", object_sets=sets)), registry)
    assert "object_sets.0.options.shapes" in str(exc.value)


@pytest.mark.parametrize("path", sorted((REPO / "suites").glob("*.yaml")), ids=lambda path: path.name)
def test_every_shipped_suite_is_valid(path, registry, request):
    if "shared/assets" in path.read_text():
        # a suite on the third-party objects: checked where they are (skipped without, failed under CI's
        # EGBENCH_REQUIRE_SHARED=1), so a clone outside the workplace still passes
        request.getfixturevalue("shared_assets")
    assert expand(load_suite(path), registry), path


def test_a_yaml_alias_bomb_is_refused_before_it_expands(tmp_path):
    lines = ["name: bomb", 'a0: &a0 ["x", "x", "x", "x", "x", "x", "x", "x", "x"]']
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]" for i in range(1, 10)]  # 9**10 values expanded
    path = tmp_path / "bomb.yaml"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ConfigError, match=r"bomb.yaml:\d+: the document expands to more than 100000 values"):
        load_suite(path)


def test_a_suite_of_more_trials_than_one_store_should_hold_is_refused_before_expanding(tmp_path, registry):
    with pytest.raises(ConfigError, match=r"s.yaml:\d+ trials_per_object: Input should be less than or equal to"):
        load_suite(write_suite(tmp_path / "s.yaml", trials_per_object=100_000_000))
    many = [{"name": "mujoco", "options": {"timestep": 0.001 + i * 1e-4}} for i in range(11)]
    path = write_suite(
        tmp_path / "t.yaml",
        simulators=many,
        trials_per_object=10_000,
        object_sets=[{"name": "primitives", "count": 10}],
    )
    with pytest.raises(ConfigError, match=r"t.yaml:\d+ trials_per_object: the suite expands to 1100000 trials"):
        expand(load_suite(path), registry)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"hold_s": float("inf")}, r"overrides.hold_s: Input should be a finite number"),
        ({"hold_s": 1e7}, r"overrides.hold_s: Input should be less than or equal to 600"),
        ({"lift_height": float("nan")}, r"overrides.lift_height: Input should be a finite number"),
        ({"camera": {"eye": [1.0, float("-inf"), 0.6]}}, r"overrides.camera.eye.1: Input should be a finite number"),
    ],
)
def test_non_finite_or_absurd_protocol_overrides_name_line_and_field(tmp_path, registry, overrides, message):
    path = write_suite(tmp_path / "s.yaml", overrides=overrides)
    with pytest.raises(ConfigError, match=r"s.yaml:\d+ " + message) as exc:
        expand(load_suite(path), registry)
    assert len(str(exc.value).splitlines()) == 1


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"simulators": ["mujoco", {"name": "mujoco"}]}, r"s.yaml:\d+ simulators.1: the same entry as simulators.0"),
        ({"generators": ["random", {"name": "random", "options": {}}]}, r"generators.1: the same entry as generat"),
        ({"grippers": ["parallel_jaw", "parallel_jaw"]}, r"s.yaml:\d+ grippers.1: the same entry as grippers.0"),
        (
            {"object_sets": [{"name": "primitives", "count": 2}, {"name": "primitives", "count": 3}]},
            r"s.yaml:\d+ object_sets.1: primitives/\S+ is also selected by object_sets.0",
        ),
    ],
)
def test_validate_and_run_both_refuse_a_duplicated_entry(tmp_path, registry, fields, message):
    from egbench.results.runner import run_suite

    loaded = load_suite(write_suite(tmp_path / "s.yaml", **fields))
    with pytest.raises(ConfigError, match=message):
        expand(loaded, registry)  # what `egbench validate` checks
    with pytest.raises(ConfigError, match=message):
        run_suite(loaded, tmp_path / "out", registry, record=False)
    assert not (tmp_path / "out").exists()


def test_overriding_the_protocol_name_is_refused_with_its_line(tmp_path, registry):
    path = write_suite(tmp_path / "s.yaml", overrides={"hold_s": 1.0, "name": "efficientgrasp-v2"})
    with pytest.raises(ConfigError, match=r"s.yaml:\d+ overrides.name: the protocol is chosen by `protocol:`"):
        expand(load_suite(path), registry)


def _tiny_ycb(root):
    import trimesh

    (root / "001_box").mkdir(parents=True)
    trimesh.creation.box((0.05, 0.05, 0.05)).export(root / "001_box" / "001_box.obj")


def test_a_ycb_root_is_relative_to_the_suite_file(tmp_path, registry, monkeypatch):
    _tiny_ycb(tmp_path / "assets" / "ycb")
    (tmp_path / "suites").mkdir()
    sets = [{"name": "ycb", "options": {"root": "../assets/ycb"}}]
    path = write_suite(tmp_path / "suites" / "s.yaml", object_sets=sets)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # the working folder no longer matters
    specs = expand(load_suite(path), registry)
    assert {s.object_name for s in specs} == {"001_box"}
    assert specs[0].plugin_options["object_set"]["root"] == str((tmp_path / "assets" / "ycb").resolve())
    # absolute roots and EGBENCH_YCB_ROOT keep working
    absolute = [{"name": "ycb", "options": {"root": str(tmp_path / "assets" / "ycb")}}]
    assert expand(load_suite(write_suite(tmp_path / "a.yaml", object_sets=absolute)), registry)
    monkeypatch.setenv("EGBENCH_YCB_ROOT", str(tmp_path / "assets" / "ycb"))
    assert expand(load_suite(write_suite(tmp_path / "e.yaml", object_sets=["ycb"])), registry)


def test_a_missing_ycb_root_names_file_and_line(tmp_path, registry, monkeypatch):
    monkeypatch.delenv("EGBENCH_YCB_ROOT", raising=False)
    path = write_suite(tmp_path / "s.yaml", object_sets=[{"name": "ycb", "options": {"root": "nowhere"}}])
    with pytest.raises(ConfigError, match=rf"s.yaml:\d+ object_sets: object set ycb: options.root {tmp_path}/nowhere"):
        expand(load_suite(path), registry)
    with pytest.raises(ConfigError, match=r"e.yaml:\d+ object_sets: object set ycb: set options.root or EGBENCH_YCB"):
        expand(load_suite(write_suite(tmp_path / "e.yaml", object_sets=["ycb"])), registry)


def test_a_character_yaml_forbids_is_one_line_with_its_line(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_bytes(b"name: t\nseed: 1\x00\n")
    with pytest.raises(ConfigError) as caught:
        load_suite(path)
    assert str(caught.value) == f"{path}:2: malformed YAML: character #x0000 is not allowed in YAML"


def test_an_unsafe_yaml_tag_runs_nothing_and_is_one_line(tmp_path):
    marker = tmp_path / "ran"
    path = tmp_path / "s.yaml"
    path.write_text(f'name: !!python/object/apply:os.system ["touch {marker}"]\nseed: 1\n')
    with pytest.raises(ConfigError, match=r"s.yaml:1:7: malformed YAML: could not determine a constructor"):
        load_suite(path)
    assert not marker.exists()
