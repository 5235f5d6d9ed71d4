"""The trial world as an MjSpec: the gripper folder's URDF with drives, closed-loop constraints and contact
settings, floating on a mocap weld or attached to an arm's flange, plus table, camera and object."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from egbench.backend.camera import CameraRig
from egbench.backend.physics import TABLE_FRICTION, TORSIONAL_FRICTION_M, pair_friction
from egbench.geometry import quat_wxyz
from egbench.hands.arm import Arm
from egbench.hands.gripper import Gripper
from egbench.objects.asset import ObjectAsset

if TYPE_CHECKING:
    from egbench_mujoco.simulator import MujocoConfig

# Collision bits: gripper geoms touch the table, never each other; the object touches the table, and the gripper
# through explicit pairs, which carry the pair friction of egbench.backend.physics.
_WORLD_GROUP = 1
_GRIPPER_GROUP = 2
_OBJECT_GROUP = 4
HIDDEN_GROUP = 3  # geom group the camera does not render: the object's collision hull
MOUNTED = "gripper/"  # name prefix of a gripper attached to an arm


def _import_urdf(mj, path, gravcomp: bool = True):
    spec = mj.MjSpec.from_file(str(path))
    spec.compiler.fusestatic = False
    spec.compiler.discardvisual = True
    spec.compiler.balanceinertia = True
    for geom in spec.geoms:
        geom.contype, geom.conaffinity = _GRIPPER_GROUP, _WORLD_GROUP
    for body in spec.bodies:
        if body.name != "world" and gravcomp:
            body.gravcomp = 1.0  # wrist and arm are position-controlled; gravity would only sag the fingers
    return spec


def _add_servo(mj, spec, name: str, joint: str, kp: float, kv: float, force: float) -> None:
    act = spec.add_actuator(name=name, target=joint, trntype=mj.mjtTrn.mjTRN_JOINT)
    act.set_to_position(kp=kp, kv=kv)
    act.forcelimited = mj.mjtLimited.mjLIMITED_TRUE
    act.forcerange = [-force, force]


def gripper_spec(mj, g: Gripper, cfg: MujocoConfig):
    spec = _import_urdf(mj, g.description_path)
    for geom in spec.geoms:
        geom.friction = [g.spec.friction, 0.005, 0.0001]
        geom.condim = 4
    for joint in spec.joints:
        joint.damping = [cfg.joint_damping, 0.0, 0.0]
        joint.armature = 1e-3
    for joint_name, (kp, force) in zip(g.driven_joints, g.drive_limits(), strict=True):
        _add_servo(mj, spec, f"drive_{joint_name}", joint_name, kp, 0.1 * np.sqrt(kp), force)
    for i, loop in enumerate(g.spec.closed_loops):
        # A point-to-point constraint between sites; stiff (2·dt) so the loop stays closed to micrometres.
        spec.body(loop.link_a).add_site(name=f"loop{i}_a", pos=loop.point_a)
        spec.body(loop.link_b).add_site(name=f"loop{i}_b", pos=loop.point_b)
        connect = spec.add_equality(type=mj.mjtEq.mjEQ_CONNECT, objtype=mj.mjtObj.mjOBJ_SITE)
        connect.name1, connect.name2 = f"loop{i}_a", f"loop{i}_b"
        connect.solref = [2 * cfg.timestep, 1.0]
        connect.solimp = [0.99, 0.999, 0.001, 0.5, 2.0]
    return spec


def arm_spec(mj, arm: Arm, hand):
    """The arm's URDF with position-servoed joints, the gripper spec attached at its flange."""
    spec = _import_urdf(mj, arm.description_path)
    base = spec.body(arm.tree.root_link)
    base.pos, base.quat = arm.spec.base.xyz, quat_wxyz(arm.spec.base.matrix()[:3, :3])
    for joint in spec.joints:
        joint.damping = [2.0, 0.0, 0.0]
        joint.armature = 0.1
    for joint_name in arm.joints:
        _add_servo(mj, spec, f"arm_{joint_name}", joint_name, arm.spec.kp, 2 * np.sqrt(arm.spec.kp), arm.spec.max_force)
    mount = arm.spec.mount.matrix()
    frame = spec.body(arm.spec.flange).add_frame(pos=mount[:3, 3], quat=quat_wxyz(mount[:3, :3]))
    spec.attach(hand, frame=frame, prefix=MOUNTED)
    return spec


def _add_object(mj, spec, table, g: Gripper, asset: ObjectAsset, cfg: MujocoConfig) -> None:
    # The camera sees the mesh; contacts, mass and inertia come from the hull every backend shares.
    spec.add_mesh(name="object_mesh", uservert=asset.vertices.ravel(), userface=asset.faces.ravel())
    spec.add_mesh(name="object_hull", uservert=asset.hull_vertices.ravel())
    body = spec.worldbody.add_body(name="object", pos=[0.5, 0, 0.2])
    body.add_freejoint()
    visual = body.add_geom(name="object_visual", type=mj.mjtGeom.mjGEOM_MESH, meshname="object_mesh")
    visual.contype = visual.conaffinity = 0
    visual.density = 0.0
    geom = body.add_geom(name="object_geom", type=mj.mjtGeom.mjGEOM_MESH, meshname="object_hull")
    geom.group = HIDDEN_GROUP
    geom.mass = asset.mass
    # MuJoCo takes the larger of two geoms' frictions: table and object both carry the object–table value.
    object_table = pair_friction(TABLE_FRICTION, asset.friction)
    table.friction = [object_table, 0.005, 0.0001]
    geom.friction = [object_table, 0.005, 0.0001]
    geom.condim = 4
    geom.contype, geom.conaffinity = _OBJECT_GROUP, _WORLD_GROUP
    mu = pair_friction(g.spec.friction, asset.friction)
    for i, hand_geom in enumerate(x for x in spec.geoms if x.contype == _GRIPPER_GROUP):
        hand_geom.name = hand_geom.name or f"hand_geom_{i}"
        pair = spec.add_pair(geomname1="object_geom", geomname2=hand_geom.name)
        pair.condim = 4
        pair.friction = [mu, mu, TORSIONAL_FRICTION_M, 0.0001, 0.0001]
        if cfg.object_contact_solref is not None:
            pair.solref = [cfg.object_contact_solref, 1.0]


def build_model(mj, g: Gripper, camera: CameraRig, cfg: MujocoConfig, arm: Arm | None, asset: ObjectAsset | None):
    hand = gripper_spec(mj, g, cfg)
    if arm is None:
        spec = hand
        spec.body(g.root_link).add_freejoint()
        spec.worldbody.add_body(name="wrist_target", mocap=True, pos=[0, 0, 1.0])
        weld = spec.add_equality(type=mj.mjtEq.mjEQ_WELD, objtype=mj.mjtObj.mjOBJ_BODY)
        weld.name1, weld.name2 = "wrist_target", g.root_link
        weld.data[:11] = [0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1]
        weld.solref = [cfg.weld_solref, 1.0]
    else:
        spec = arm_spec(mj, arm, hand)
    spec.option.timestep = cfg.timestep
    spec.option.impratio = cfg.impratio
    spec.option.cone = mj.mjtCone.mjCONE_ELLIPTIC if cfg.cone == "elliptic" else mj.mjtCone.mjCONE_PYRAMIDAL
    spec.option.integrator = mj.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.noslip_iterations = cfg.noslip_iterations

    world = spec.worldbody
    table = world.add_geom(name="table", type=mj.mjtGeom.mjGEOM_PLANE, size=[1.5, 1.5, 0.01])
    table.friction = [TABLE_FRICTION, 0.005, 0.0001]
    table.solref = [2 * cfg.timestep, 1.0]  # a hard table: a hand pressed into it stops, as on the real one
    table.contype, table.conaffinity = _WORLD_GROUP, _WORLD_GROUP | _GRIPPER_GROUP
    world.add_light(pos=[0.5, 0, 2.0], dir=[0, 0, -1], castshadow=False)
    # No light casts a shadow, and depth and segmentation never show one: no shadow map (a 4096² one is most of
    # what creating a renderer costs, once per object).
    spec.visual.quality.shadowsize = 0
    # MuJoCo's cameras use the OpenGL convention: x right, y up, looking along -z.
    world.add_camera(name="observer", pos=camera.eye_world, quat=quat_wxyz(camera.R_gl_world), fovy=camera.fovy_deg)
    if asset is not None:
        _add_object(mj, spec, table, g, asset, cfg)
    spec.compiler.discardvisual = False  # the gripper's URDF visuals went at import; keep the object's mesh
    return spec.compile()
