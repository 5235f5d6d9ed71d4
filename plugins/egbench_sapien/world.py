"""The trial world as a SAPIEN scene: table, the gripper folder's URDF with its drives and closed loops, the
floating wrist's kinematic anchor or the arm, and the object's shared hull.

SAPIEN's URDF loader keeps ``<mimic>`` only for some link layouts and has no closed chains, so couplings are driven
from their actuator every control tick, closed loops are drives whose three translations are locked (a ball joint
between the two link points), passive joints get a drive with no stiffness and no joint friction.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial import ConvexHull

from egbench.backend.physics import TABLE_FRICTION, pair_friction
from egbench.errors import SimulatorUnavailableError
from egbench.geometry import quat_wxyz, transform_from_wxyz
from egbench.hands.arm import Arm
from egbench.hands.gripper import Gripper
from egbench.objects.asset import ObjectAsset

RENDER_FIX = (
    "SAPIEN renders with Vulkan; on a machine without a GPU install Mesa >= 23's lavapipe "
    "(Debian 12: mesa-vulkan-drivers from bookworm-backports; scripts/install.sh does it)"
)
# The OpenGL camera frame (x right, y up, looking along -z) in SAPIEN's camera frame (x forward, z up).
R_GL_SAPIEN = np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
# Collision groups as in the MuJoCo backend: gripper shapes touch object and table, never each other.
_WORLD_BIT, _GRIPPER_BIT = 1, 2
_COOKING_SCALE = 10.0
# m/s: PhysX pushes penetrating bodies apart at any speed by default; a hand squeezing a round object shot it out
_MAX_DEPENETRATION = 0.5
# The wrist weld's rotational drive: 1/s² and 1/s (acceleration mode), about 50 Hz, damped near critically.
_WELD_STIFFNESS, _WELD_DAMPING = 1e5, 600.0


def pose(T: np.ndarray, q_wxyz: np.ndarray | None = None):
    """A SAPIEN pose of a transform (``q_wxyz``: its rotation's ``quat_wxyz`` where the caller has it)."""
    import sapien

    q = quat_wxyz(T[:3, :3]) if q_wxyz is None else q_wxyz
    return sapien.Pose(T[:3, 3].astype(np.float32), q.astype(np.float32))


def matrix(p) -> np.ndarray:
    return transform_from_wxyz(p.q, p.p)


class World:
    def __init__(self, sapien, gripper: Gripper, config: Any, arm: Arm | None):
        self._sapien, self.gripper, self.config = sapien, gripper, config
        try:
            render_system = sapien.render.RenderSystem()
        except RuntimeError as exc:
            raise SimulatorUnavailableError(f"sapien: no render device ({exc}); {RENDER_FIX}") from exc
        self.scene = scene = sapien.Scene([sapien.physx.PhysxCpuSystem(), render_system])
        scene.set_timestep(config.timestep)
        self._table_material = self._material(TABLE_FRICTION)
        self._gripper_material = self._material(gripper.spec.friction)
        self._object_material = self._material(0.8)
        scene.add_ground(0.0, render=False, material=self._table_material)
        scene.set_ambient_light([0.5, 0.5, 0.5])
        self.hand = self._load_articulation(gripper.description_path, fix_root=False)
        self.hand.set_solver_velocity_iterations(config.velocity_iterations)
        self.links = {link.name: link for link in self.hand.get_links()}
        joints = {j.name: j for j in self.hand.get_active_joints()}
        self.active_joints = list(joints)  # SAPIEN orders active joints breadth-first: map by name
        for joint in joints.values():
            joint.set_friction(0.0)
            joint.set_drive_properties(0.0, config.joint_damping)  # passive joints: free, lightly damped
        self.driven = [joints[n] for n in gripper.driven_joints]
        for joint, (kp, force) in zip(self.driven, gripper.drive_limits(), strict=True):
            joint.set_drive_properties(kp, 0.1 * np.sqrt(kp), force)
        for loop in gripper.spec.closed_loops:
            a, b = (sapien.Pose(np.asarray(p, np.float32)) for p in (loop.point_a, loop.point_b))
            drive = scene.create_drive(self.links[loop.link_a], a, self.links[loop.link_b], b)
            drive.set_limit_x(0, 0)
            drive.set_limit_y(0, 0)
            drive.set_limit_z(0, 0)
        self.arm = self.anchor = None
        if arm is None:
            anchor = sapien.Entity()
            self.anchor = sapien.physx.PhysxRigidDynamicComponent()
            self.anchor.kinematic = True
            anchor.add_component(self.anchor)
            anchor.set_pose(sapien.Pose([0, 0, 1.0]))
            scene.add_entity(anchor)
            self._weld(self.anchor, np.eye(4))
        else:
            self._mount_on(arm)

    def _material(self, friction: float):
        return self._sapien.physx.PhysxMaterial(friction, friction, 0.0)

    def _load_articulation(self, path, fix_root: bool):
        loader = self.scene.create_urdf_loader()
        loader.fix_root_link = fix_root
        articulation = loader.load(str(path))
        if articulation is None:
            raise SimulatorUnavailableError(f"sapien: could not load {path}")
        articulation.set_solver_position_iterations(self.config.position_iterations)
        # As MuJoCo's gravcomp (wrist and arm are position-controlled); gripper and arm shapes touch the table
        # and the object, never each other.
        for link in articulation.get_links():
            link.disable_gravity = True
            link.max_depenetration_velocity = _MAX_DEPENETRATION
            for shape in link.collision_shapes:
                shape.set_physical_material(self._gripper_material)
                shape.set_collision_groups([_GRIPPER_BIT, _WORLD_BIT, 0, 0])
        return articulation

    def _weld(self, parent, T_root_parent: np.ndarray) -> None:
        """Join the hand's root rigidly to ``parent`` (at ``T_root_parent`` in its frame): a drive with its three
        translations and its twist locked and its swing held by a stiff drive."""
        weld = self.scene.create_drive(
            parent, pose(T_root_parent), self.links[self.gripper.root_link], self._sapien.Pose()
        )
        for limit in (weld.set_limit_x, weld.set_limit_y, weld.set_limit_z, weld.set_limit_twist):
            limit(0, 0)
        # A cone limit does not lock the two swing axes (SAPIEN sets the limit's angles, never the D6 joint's swing
        # motions, which stay free): the palm turned 2.6-9.5° while the fingers closed. A stiff slerp drive towards
        # the weld's pose holds the orientation; in acceleration mode it answers alike whatever the hand weighs.
        weld.set_drive_property_slerp(_WELD_STIFFNESS, _WELD_DAMPING, mode="acceleration")

    def _mount_on(self, arm: Arm) -> None:
        self.arm = self._load_articulation(arm.description_path, fix_root=True)
        self.arm.set_root_pose(pose(arm.spec.base.matrix()))
        joints = {j.name: j for j in self.arm.get_active_joints()}
        self.arm_joints = [joints[name] for name in arm.joints]
        self.arm_qpos_index = np.array([list(joints).index(name) for name in arm.joints])
        for joint in self.arm_joints:
            joint.set_friction(0.0)
            joint.set_drive_properties(arm.spec.kp, 2 * np.sqrt(arm.spec.kp), arm.spec.max_force)
        self._weld({link.name: link for link in self.arm.get_links()}[arm.spec.flange], arm.spec.mount.matrix())

    def _set_frictions(self, object_friction: float) -> None:
        """PhysX averages two materials' coefficients; choose the three so that the object's two contacts get
        egbench's pair frictions (the gripper–table contact gets what is left over)."""
        object_table = pair_friction(TABLE_FRICTION, object_friction)
        gripper_object = pair_friction(self.gripper.spec.friction, object_friction)
        for material, mu in (
            (self._table_material, object_table),
            (self._object_material, object_table),
            (self._gripper_material, max(0.0, 2 * gripper_object - object_table)),
        ):
            material.static_friction = material.dynamic_friction = mu

    def set_object_friction(self, object_friction: float) -> None:
        """The materials for an object of this friction coefficient (``_set_frictions``) and its torsional patch."""
        self._set_frictions(object_friction)
        if self.config.torsional_friction > 0:
            mu = pair_friction(self.gripper.spec.friction, object_friction)
            self._object_shape.set_min_patch_radius(self.config.torsional_friction / mu)

    def add_object(self, asset: ObjectAsset):
        """The object's entity and rigid body: the shared hull, cooked at 10× and scaled back (PhysX's cooking
        tolerances are absolute, and at an object's size it would merge faces the other backends keep)."""
        sapien = self._sapien
        entity = sapien.Entity()
        body = sapien.physx.PhysxRigidDynamicComponent()
        shape = sapien.physx.PhysxCollisionShapeConvexMesh(
            (asset.hull_vertices * _COOKING_SCALE).astype(np.float32),
            np.full(3, 1 / _COOKING_SCALE, np.float32),
            self._object_material,
        )
        self._object_shape = shape
        self.set_object_friction(asset.friction)
        shape.set_collision_groups([_WORLD_BIT, _WORLD_BIT | _GRIPPER_BIT, 0, 0])
        shape.set_density(asset.mass / ConvexHull(asset.hull_vertices).volume)  # mass and inertia consistent
        body.attach(shape)
        body.max_depenetration_velocity = _MAX_DEPENETRATION
        entity.add_component(body)
        visual = sapien.render.RenderBodyComponent()
        mesh = sapien.render.RenderShapeTriangleMesh(
            asset.vertices.astype(np.float32),
            asset.faces.astype(np.uint32),
            np.zeros((0, 3), np.float32),
            np.zeros((0, 2), np.float32),
            sapien.render.RenderMaterial(base_color=[0.8, 0.5, 0.3, 1.0]),
        )
        visual.attach(mesh)
        entity.add_component(visual)
        entity.set_pose(sapien.Pose([0.5, 0, 0.2]))
        self.scene.add_entity(entity)
        return entity, body
