import shutil

import numpy as np
import pytest
import yaml
from conftest import REPO

from egbench.errors import ConfigError
from egbench.hands.gripper import Gripper

BUILTIN = ["barrett_bh8_280", "parallel_jaw"]


@pytest.mark.parametrize("name", BUILTIN)
def test_builtin_grippers_load_from_the_registry(registry, name):
    from egbench.hands.folders import resolve_gripper

    g = resolve_gripper(registry, name)
    assert g.name == name
    tips, actuators = g.workspace(256)
    assert tips.shape == (256, g.n_fingers, 3) and actuators.shape == (256, g.n_actuators)
    lo, hi = g.actuator_ranges.T
    assert np.all((actuators >= lo) & (actuators <= hi))


def test_barrett_counts_and_couplings():
    g = Gripper.load(REPO / "grippers" / "barrett_bh8_280")
    assert (g.n_fingers, g.n_actuators, len(g.movable_joints)) == (3, 4, 8)
    q = dict(zip(g.driven_joints, g.joint_targets(np.array([0.5, 1.0, 2.0, 0.3])), strict=True))
    assert q["f2_spread"] == pytest.approx(0.5) and q["f1_distal"] == pytest.approx(0.344262)
    assert q["f2_distal"] == pytest.approx(0.688524)


def test_parallel_jaw_opening_matches_its_actuator():
    g = Gripper.load(REPO / "grippers" / "parallel_jaw")
    tips = g.fingertips_palm(np.array([[0.0], [0.02]]))
    gap = np.linalg.norm(tips[:, 0] - tips[:, 1], axis=1)
    np.testing.assert_allclose(gap, [0.09, 0.05], atol=1e-9)


def test_workspace_is_deterministic():
    g = Gripper.load(REPO / "grippers" / "barrett_bh8_280")
    a, _ = g.workspace(128, seed=3)
    b, _ = g.workspace(128, seed=3)
    c, _ = g.workspace(128, seed=4)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def _copy(tmp_path, name="parallel_jaw"):
    folder = tmp_path / name
    shutil.copytree(REPO / "grippers" / name, folder)
    return folder


def _edit(folder, change):
    spec = yaml.safe_load((folder / "gripper.yaml").read_text())
    change(spec)
    (folder / "gripper.yaml").write_text(yaml.safe_dump(spec, sort_keys=False))


def test_schema_error_names_file_line_and_field(tmp_path):
    folder = _copy(tmp_path)
    _edit(folder, lambda s: s["actuators"][0].update(range=[0.05, 0.0]))
    with pytest.raises(ConfigError, match=r"gripper.yaml:\d+ actuators.0: Value error, range must be"):
        Gripper.load(folder)


def test_unknown_joint_or_link_is_named(tmp_path):
    folder = _copy(tmp_path)
    _edit(folder, lambda s: s["couplings"][0].update(joint="no_such_joint"))
    with pytest.raises(ConfigError, match=r"couplings.0.joint: no movable joint 'no_such_joint'"):
        Gripper.load(folder)
    folder = _copy(tmp_path / "b")
    _edit(folder, lambda s: s["fingers"][1].update(link="ghost"))
    with pytest.raises(ConfigError, match=r"fingers.1.link: no link 'ghost'"):
        Gripper.load(folder)


def test_coupling_to_unknown_actuator_and_missing_description(tmp_path):
    folder = _copy(tmp_path)
    _edit(folder, lambda s: s["couplings"][0].update(actuator="squeeze"))
    with pytest.raises(ConfigError, match="is not an actuator"):
        Gripper.load(folder)
    folder = _copy(tmp_path / "b")
    (folder / "parallel_jaw.urdf").unlink()
    with pytest.raises(ConfigError, match="description: file not found"):
        Gripper.load(folder)


def test_content_hash_follows_the_folder(tmp_path):
    folder = _copy(tmp_path)
    before = Gripper.load(folder).content_hash
    _edit(folder, lambda s: s.update(friction=0.7))
    assert Gripper.load(folder).content_hash != before


def test_ruth_kinematic_loop_closes_everywhere_in_actuator_space():
    ruth = Gripper.load(REPO / "grippers" / "ruth")
    assert (ruth.n_fingers, ruth.n_actuators, len(ruth.spec.closed_loops)) == (3, 3, 1)
    assert ruth.passive_joints == ["d1", "d2"]
    lo, hi = ruth.actuator_ranges.T
    a = lo + np.random.default_rng(0).random((500, 3)) * (hi - lo)
    assert ruth.loop_gap(a).max() < 1e-9
    tips, _ = ruth.workspace(512)
    assert len(tips) == 512  # every sampled configuration closes
    # Moving one palm motor moves fingers 1 and 3 (both on dist1) but also finger 2, through the loop.
    a0 = ruth.open_actuators[None]
    a1 = a0 + np.array([[0.3, 0.0, 0.0]])
    moved = np.linalg.norm(ruth.fingertips_palm(a1) - ruth.fingertips_palm(a0), axis=2)[0]
    assert np.all(moved > 1e-3)


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (
            lambda s: s["fingers"][0].update(tip=[0.0, float("nan"), 0.045]),
            r"fingers.0.tip.1: Input should be a finite",
        ),
        (lambda s: s["fingers"][1].update(tip=[0.0, 0.005, 45.0]), r"fingers.1.tip.2: Input should be less than"),
        (lambda s: s["fingers"][1].update(pad_normal=[0.0, 0.0, 0.0]), r"fingers.1.pad_normal: Value error, a direc"),
        (lambda s: s["actuators"][0].update(range=[0.0, float("inf")]), r"actuators.0.range.1: Input should be a fin"),
        (lambda s: s["palm"].update(approach=[0, 0, 0]), r"palm.approach: Value error, a direction must not be zero"),
        (lambda s: s.update(friction=float("nan")), r"friction: Input should be a finite number"),
    ],
)
def test_non_finite_or_absurd_numbers_in_gripper_yaml_name_line_and_field(tmp_path, change, field):
    folder = _copy(tmp_path)
    _edit(folder, change)
    with pytest.raises(ConfigError, match=r"gripper.yaml:\d+ " + field) as exc:
        Gripper.load(folder)
    assert len(str(exc.value).splitlines()) == 1


@pytest.mark.parametrize(
    ("old", "new", "line", "field"),
    [
        ('<origin xyz="0 0.05 0.03"/>', '<origin xyz="0 nan 0.03"/>', 12, r"<origin> xyz: must be finite"),
        ('<box size="0.04 0.13 0.03"/></geometry></collision>', '<box size="0.04 inf 0.03"/></geometry></collision>',
         8, r"<box> size: must be finite"),
        ('<box size="0.04 0.13 0.03"/></geometry></collision>', '<box size="0.04 0 0.03"/></geometry></collision>',
         8, r"<box> size: must be greater than 0"),
        ('upper="0.045" effort="20"', 'upper="-inf" effort="20"', 12, r"<limit> upper: must be finite"),
        ('<axis xyz="0 -1 0"/>', '<axis xyz="0 0 0"/>', 12, r"<axis> xyz: joint 'left_slide': must not be zero"),
        ('<mass value="0.4"/>', '<mass value="NaN"/>', 6, r"<mass> value: must be finite"),
        ('<origin xyz="0 0.05 0.03"/>', '<origin xyz="0 five 0.03"/>', 12, r"<origin> xyz: not numbers"),
    ],
)  # fmt: skip
def test_non_finite_urdf_numbers_name_file_line_and_attribute(tmp_path, old, new, line, field):
    folder = _copy(tmp_path)
    urdf = folder / "parallel_jaw.urdf"
    text = urdf.read_text()
    assert old in text
    urdf.write_text(text.replace(old, new, 1))
    with pytest.raises(ConfigError, match=rf"parallel_jaw.urdf:{line} {field}") as exc:
        Gripper.load(folder)
    assert len(str(exc.value).splitlines()) == 1


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('type="prismatic"', 'type="floating"', r"joint 'left_slide': type 'floating' is not supported"),
        ('type="prismatic"', 'type="planar"', r"joint 'left_slide': type 'planar' is not supported"),
        (
            '<limit lower="0" upper="0.045" effort="20" velocity="0.2"/>',
            "",
            r"joint 'left_slide': a prismatic joint needs <limit lower=... upper=...>",
        ),
    ],
)
def test_joints_egbench_would_move_wrongly_are_refused_with_their_line(tmp_path, old, new, message):
    folder = _copy(tmp_path)
    urdf = folder / "parallel_jaw.urdf"
    urdf.write_text(urdf.read_text().replace(old, new, 1))
    with pytest.raises(ConfigError, match=r"parallel_jaw.urdf:10 " + message):
        Gripper.load(folder)


def test_limit_with_lower_above_upper_is_refused_with_its_line(tmp_path):
    folder = _copy(tmp_path)
    urdf = folder / "parallel_jaw.urdf"
    urdf.write_text(urdf.read_text().replace('lower="0" upper="0.045"', 'lower="0.045" upper="0"', 1))
    with pytest.raises(ConfigError, match=r"parallel_jaw.urdf:12 <limit> joint 'left_slide': lower 0.045 is above"):
        Gripper.load(folder)


def test_continuous_joints_are_unlimited_never_frozen():
    """RUTH's five-bar closes over two continuous joints: egbench's kinematics leave them unlimited ((-inf, inf),
    never (0, 0)), the closed loop turns them, and each engine compiles them unlimited too."""
    g = Gripper.load(REPO / "grippers" / "ruth")
    joints = {j.name: j for j in g.tree.joints}
    for name in ("d1", "d2"):
        assert joints[name].kind == "continuous" and joints[name].limits == (-np.inf, np.inf)
    assert joints["m1"].limits == pytest.approx((-1.0, 1.5707963))
    q = g.joint_values(g.open_actuators[None])[0]
    turned = [q[g.movable_joints.index(name)] for name in ("d1", "d2")]
    assert all(abs(value) > 0.05 for value in turned)  # the loop solution turns them: they are not held at zero


RUTH_URDF = REPO / "grippers" / "ruth" / "ruth.urdf"


@pytest.mark.mujoco
def test_continuous_joints_are_unlimited_in_mujoco():
    import mujoco

    model = mujoco.MjModel.from_xml_path(str(RUTH_URDF))
    limited = {model.joint(i).name: bool(model.jnt_limited[i]) for i in range(model.njnt)}
    assert not limited["d1"] and not limited["d2"] and limited["m1"]


@pytest.mark.pybullet
def test_continuous_joints_are_unlimited_in_pybullet():
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

    client = BulletClient(pybullet.DIRECT)
    body = client.loadURDF(str(RUTH_URDF))
    infos = {client.getJointInfo(body, j)[1].decode(): client.getJointInfo(body, j) for j in range(12)}
    client.disconnect()
    assert infos["d1"][8] > infos["d1"][9] and infos["d2"][8] > infos["d2"][9]  # PyBullet's mark of "unlimited"
    assert (infos["m1"][8], infos["m1"][9]) == pytest.approx((-1.0, 1.5707963))


@pytest.mark.sapien
def test_continuous_joints_are_unlimited_in_sapien():
    import sapien

    scene = sapien.Scene()
    articulation = scene.create_urdf_loader().load(str(RUTH_URDF))
    limits = {j.name: tuple(j.get_limits()[0]) for j in articulation.get_active_joints()}
    assert limits["d1"] == (-np.inf, np.inf) and limits["d2"] == (-np.inf, np.inf)
    assert limits["m1"] == pytest.approx((-1.0, 1.5707963))


def test_an_arm_turns_a_continuous_joint_past_any_limit(tmp_path):
    """An arm joint without limits is solved over its whole turn (it was clipped to (0, 0) before)."""
    from egbench.hands.arm import Arm

    shutil.copytree(REPO / "arms" / "ur5", tmp_path / "ur5")
    urdf = next((tmp_path / "ur5").glob("*.urdf"))
    text = urdf.read_text()
    assert 'name="wrist_3" type="revolute"' in text
    urdf.write_text(text.replace('name="wrist_3" type="revolute"', 'name="wrist_3" type="continuous"'))
    arm = Arm.load(tmp_path / "ur5")
    assert tuple(arm.limits[-1]) == (-np.inf, np.inf)
    q = arm.home.copy()
    q[-1] = 9.0  # past the UR5's ±2π: only an unlimited joint gets there
    target = arm.root_world(q[None])[0]
    solved, position_error, rotation_error = arm.ik(target, seeds=[q])
    assert abs(solved[-1]) > 2 * np.pi
    assert position_error < 1e-4 and rotation_error < 1e-4


def test_every_collision_shape_kind_is_checked_against_the_table(tmp_path):
    """Spheres, cylinders and meshes count for the table-clearance check as boxes do (before, only boxes did: a
    gripper of other shapes silently had none)."""
    import trimesh

    from egbench.grasp.reach import hand_clearance_penalty

    folder = _copy(tmp_path)
    urdf = folder / "parallel_jaw.urdf"
    text = urdf.read_text()
    palm_box = '<collision><origin xyz="0 0 0.015"/><geometry><box size="0.04 0.13 0.03"/>'
    finger_box = '<collision><origin xyz="0 0 0.03"/><geometry><box size="0.025 0.01 0.06"/>'
    assert palm_box in text and text.count(finger_box) == 2
    trimesh.creation.box(extents=(0.025, 0.01, 0.06)).export(folder / "finger.stl")
    text = text.replace(palm_box, '<collision><origin xyz="0 0 0.015"/><geometry><sphere radius="0.02"/>')
    text = text.replace(
        finger_box, '<collision><origin xyz="0 0 0.03"/><geometry><cylinder radius="0.005" length="0.06"/>', 1
    )
    text = text.replace(finger_box, '<collision><origin xyz="0 0 0.03"/><geometry><mesh filename="finger.stl"/>', 1)
    urdf.write_text(text)
    g, reference = Gripper.load(folder), Gripper.load(REPO / "grippers" / "parallel_jaw")
    points = g.collision_points_palm(g.open_actuators)[0]
    sphere, cylinder, mesh = points[:26], points[26:58], points[58:]
    # The palm frame sits 0.03 above the palm link's origin; the sphere's centre 0.015 above it.
    np.testing.assert_allclose(np.linalg.norm(sphere - [0, 0, -0.015], axis=1), 0.02, atol=1e-12)
    assert np.ptp(cylinder[:, 2]) == pytest.approx(0.06) and np.ptp(cylinder[:, 0]) == pytest.approx(0.01)
    box_corners = reference.collision_points_palm(reference.open_actuators)[0][16:]  # the right finger's box
    np.testing.assert_allclose(np.sort(mesh, axis=0), np.sort(box_corners, axis=0), atol=1e-8)  # STL: float32
    down = np.diag([1.0, -1.0, -1.0, 1.0])  # approach along -z: fingers first towards the table
    for height, penalty in ((0.5, 0.0), (0.05, 1.0)):  # the fingers reach 0.06 beyond the palm frame
        T = down.copy()
        T[2, 3] = height
        assert hand_clearance_penalty(g, T, np.zeros((0, 3)), g.open_actuators, 0.005, 0.005) == penalty


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda t: t.replace("<collision>", "<!--").replace("</collision>", "-->"), r"no <collision> shapes"),
        (lambda t: t.replace('<box size="0.025 0.01 0.06"/></geometry></collision>',
                             '<mesh filename="gone.stl"/></geometry></collision>', 1),
         r"link 'left_finger': collision mesh not found: .*gone.stl"),
    ],
)  # fmt: skip
def test_a_hand_without_usable_collision_shapes_is_refused(tmp_path, change, message):
    folder = _copy(tmp_path)
    urdf = folder / "parallel_jaw.urdf"
    urdf.write_text(change(urdf.read_text()))
    with pytest.raises(ConfigError, match=message):
        Gripper.load(folder)


@pytest.mark.parametrize(
    ("old", "new", "line", "field"),
    [  # what the property tests found egbench accepted and an engine then refused, or the kinematics overflowed
        ('<mass value="0.4"/>', '<mass value="0"/>', 6, r"<mass> value: link 'palm': must be at least 1e-06 kg"),
        ('ixx="5e-4"', 'ixx="-5e-4"', 6, r"<inertia>: link 'palm': the inertia matrix must be positive definite"),
        ('<axis xyz="0 -1 0"/>', '<axis xyz="0 1e-300 0"/>', 12, r"<axis> xyz: joint 'left_slide': its length must"),
        ('<origin xyz="0 0.05 0.03"/>', '<origin xyz="0 1e16 0.03"/>', 12, r"<origin> xyz: must lie within ±100"),
        ('<origin xyz="0 0 0.015"/><mass', '<origin xyz=""/><mass', 6, r"<origin> xyz: 3 numbers expected"),
    ],
)  # fmt: skip
def test_numbers_an_engine_would_refuse_are_refused_with_file_line_and_field(tmp_path, old, new, line, field):
    folder = _copy(tmp_path)
    urdf = folder / "parallel_jaw.urdf"
    text = urdf.read_text()
    assert old in text
    urdf.write_text(text.replace(old, new, 1))
    with pytest.raises(ConfigError, match=rf"parallel_jaw.urdf:{line} {field}"):
        Gripper.load(folder)


@pytest.mark.parametrize("value", [[0.0, 1e-300, 0.0], [0.0, 1.3e154, 0.0]])
def test_a_direction_numerically_zero_or_overflowing_is_refused(tmp_path, value):
    folder = _copy(tmp_path)
    _edit(folder, lambda spec: spec["fingers"][1].update(pad_normal=value))
    with pytest.raises(ConfigError, match=r"gripper.yaml:\d+ fingers.1.pad_normal: .*length must lie within"):
        Gripper.load(folder)


def test_planning_and_workspace_range_declared_in_gripper_yaml(tmp_path):
    """four_finger declares its palm point and the flexion its grasp workspace samples: the planner takes the palm
    point where its settings leave it unset, the workspace samples only the declared part of each range, and the
    hand's own workspace (what it reaches, ``Gripper.workspace``) keeps the whole range."""
    from egbench.grasp.planning import PlanSettings
    from egbench.hands.workspace import workspace_index

    four = Gripper.load(REPO / "grippers" / "four_finger")
    assert PlanSettings().palm_point_for(four) == "tip_plane"
    assert PlanSettings(palm_point="palm").palm_point_for(four) == "palm"  # a suite's own setting wins
    assert PlanSettings().palm_point_for(Gripper.load(REPO / "grippers" / "barrett_bh8_280")) == "palm"
    flexion = four.actuator_ranges[2:, 1]
    assert np.all(workspace_index(four).actuators[:, 2:] <= four.workspace_ranges[2:, 1]) and np.all(flexion > 1.5)
    assert four.workspace(512)[1][:, 2:].max() > 1.5


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (lambda s: s.update(planning={"palm_point": "tips"}), r"planning.palm_point: Input should be 'palm' or"),
        (lambda s: s.update(planning={"palm": "tip_plane"}), r"planning.palm: Extra inputs are not permitted"),
        (
            lambda s: s["actuators"][2].update(workspace_range=[-0.196, 1.7]),
            r"actuators.2.workspace_range: Value error, must be \[low, high\] with low < high inside range",
        ),
        (
            lambda s: s["actuators"][3].update(workspace_range=[0.3, 0.1]),
            r"actuators.3.workspace_range: Value error, must be",
        ),
    ],
)
def test_bad_planning_or_workspace_range_is_one_line_naming_file_and_field(tmp_path, change, field):
    folder = _copy(tmp_path, "four_finger")
    _edit(folder, change)
    with pytest.raises(ConfigError, match=r"four_finger/gripper.yaml:\d+ " + field) as exc:
        Gripper.load(folder)
    assert len(str(exc.value).splitlines()) == 1


@pytest.mark.parametrize("name", ["barrett_bh8_280", "parallel_jaw", "four_finger", "ruth"])
def test_batched_frames_equal_a_joint_by_joint_chain_bit_for_bit(name):
    """``UrdfTree.frames`` computes every revolute joint's rotation in one pass: each link frame must still be the
    chain T_parent @ T_origin @ motion(q), joint by joint, to the last bit (the IK's plans depend on it)."""
    from egbench.geometry import axis_angle_matrices

    g = Gripper.load(REPO / "grippers" / name)
    lo, hi = g.actuator_ranges.T
    actuators = lo + (hi - lo) * np.random.default_rng(3).random((7, len(lo)))
    q = g.joint_values(actuators)
    tree = g.tree
    column = {j: i for i, j in enumerate(tree.movable_joints)}
    expected = {tree.root_link: np.broadcast_to(np.eye(4), (len(q), 4, 4))}
    for j in tree.joints:
        T = expected[j.parent] @ j.T_origin
        if j.kind != "fixed":
            motion = np.broadcast_to(np.eye(4), (len(q), 4, 4)).copy()
            if j.kind == "prismatic":
                motion[:, :3, 3] = q[:, column[j.name]][:, None] * j.axis
            else:
                motion[:, :3, :3] = axis_angle_matrices(j.axis, q[:, column[j.name]])
            T = T @ motion
        expected[j.child] = T
    frames = tree.frames(q)
    assert frames.keys() == expected.keys()
    for link, T in expected.items():
        assert np.array_equal(frames[link], T), link
