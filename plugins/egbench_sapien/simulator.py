"""SAPIEN backend (PhysX CPU system, SAPIEN's Vulkan renderer for depth and segmentation), same gripper folders,
driven through egbench's scene kit; the world is built by ``world.py``, what is here is only what talks to SAPIEN.

The floating wrist is a kinematic body moved along the commanded path and welded to the hand's root — the
counterpart of MuJoCo's mocap weld: the hand carries velocity, so friction lifts the object.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from egbench.backend.kit import SceneKit
from egbench.backend.physics import TORSIONAL_FRICTION_M
from egbench.geometry import invert, make_transform
from egbench.hands.arm import Arm
from egbench.hands.gripper import Gripper
from egbench.objects.asset import ObjectAsset
from egbench_sapien.world import R_GL_SAPIEN, World, matrix, pose


class SapienConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    timestep: float = Field(0.002, gt=0, le=0.01)
    position_iterations: int = Field(50, ge=1, description="PhysX TGS position iterations (articulation and scene)")
    velocity_iterations: int = Field(4, ge=0)
    joint_damping: float = Field(0.05, ge=0)
    torsional_friction: float = Field(
        TORSIONAL_FRICTION_M,
        ge=0,
        description="hand-object torsional friction (m; egbench.backend.physics): the object's minimum torsional "
        "patch radius is this over the hand-object friction (PhysX: torque = μ·N·radius); 0: none (before issue 11)",
    )


class SapienSimulator:
    Config = SapienConfig
    requires = ("sapien",)  # imported when the first scene is built

    def __init__(self, config: SapienConfig | None = None):
        self.config = config or SapienConfig()

    def make_scene(self, gripper: Gripper, camera: dict[str, Any], arm: Arm | None = None) -> SapienScene:
        return SapienScene(gripper, camera, self.config, arm)


class SapienScene(SceneKit):
    backend = "sapien"

    def __init__(self, gripper: Gripper, camera: dict[str, Any], config: SapienConfig, arm: Arm | None = None):
        super().__init__(gripper, camera, config.timestep, arm)
        import sapien

        self._sapien, self.config = sapien, config
        sapien.physx.set_scene_config(
            enable_tgs=True,
            enable_friction_every_iteration=True,
            enable_enhanced_determinism=True,
            gravity=np.array([0, 0, -9.81], np.float32),
        )
        self._object_force: np.ndarray | None = None
        self._build_world()

    def _build_world(self) -> None:
        """A new PhysX scene: PhysX keeps solver and contact caches across steps, so a scene reused from an
        earlier trial would make a trial's outcome depend on the trials before it."""
        self.world = World(self._sapien, self.gripper, self.config, self.arm)
        self.scene = self.world.scene
        self._links = self.world.links
        self._link_names = {link: name for name, link in self._links.items()}
        self._qpos_index = np.array([self.world.active_joints.index(n) for n in self.gripper.movable_joints])
        self._camera = self.scene.add_camera(
            "observer", self.camera.width, self.camera.height, np.deg2rad(self.camera.fovy_deg), 0.05, 3.0
        )
        self._T_gl_sapien = make_transform(R_GL_SAPIEN, np.zeros(3))  # SAPIEN's camera frame: x forward, z up
        self._camera.entity.set_pose(
            pose(make_transform(self.camera.R_gl_world, self.camera.eye_world) @ invert(self._T_gl_sapien))
        )
        self.park()

    # --- engine calls ---------------------------------------------------------------------------------------
    def _engine_load_object(self, asset: ObjectAsset) -> None:
        self._build_world()
        self._object, self._object_body = self.world.add_object(asset)
        self._object_force = None

    def _engine_place_object(self, T_object_world: np.ndarray) -> None:
        self._object.set_pose(pose(T_object_world))
        self._object_body.linear_velocity = np.zeros(3)
        self._object_body.angular_velocity = np.zeros(3)

    def _engine_place_hand(self, T_root_world: np.ndarray, joint_values: np.ndarray, q_arm: np.ndarray | None) -> None:
        hand = self.world.hand
        if q_arm is not None:
            qpos = np.zeros(len(self.world.arm_joints))
            qpos[self.world.arm_qpos_index] = q_arm
            self.world.arm.set_qpos(qpos)
            self.world.arm.set_qvel(np.zeros(len(qpos)))
        hand.set_root_pose(pose(T_root_world))
        hand.set_root_linear_velocity(np.zeros(3))
        hand.set_root_angular_velocity(np.zeros(3))
        qpos = np.zeros(len(self.world.active_joints))
        qpos[self._qpos_index] = joint_values
        hand.set_qpos(qpos)
        hand.set_qvel(np.zeros(len(qpos)))

    def _engine_command(self, joint_targets: np.ndarray, q_arm: np.ndarray | None) -> None:
        if q_arm is not None:
            for joint, q in zip(self.world.arm_joints, q_arm, strict=True):
                joint.set_drive_target(float(q))
        for joint, q in zip(self.world.driven, joint_targets, strict=True):
            joint.set_drive_target(float(q))

    def _engine_move_wrist(self, T_wrist_world: np.ndarray, teleport: bool) -> None:
        if teleport:
            self.world.anchor.entity.set_pose(pose(T_wrist_world))
        else:  # a kinematic target holds for one physics step
            self.world.anchor.kinematic_target = pose(T_wrist_world)

    def _engine_follow_wrist(self, path_world: np.ndarray) -> None:
        for T_wrist, q_wxyz in zip(path_world, self.wrist.quaternions_of(path_world), strict=True):
            self.world.anchor.kinematic_target = pose(T_wrist, q_wxyz)
            self._engine_step(1)

    def _engine_object_force(self, force_world: np.ndarray) -> None:
        self._object_force = np.asarray(force_world, np.float32) if np.any(force_world) else None

    def _engine_object_dynamics(self, mass: float, friction: float) -> None:
        body = self._object_body
        body.set_inertia(np.asarray(body.get_inertia()) * np.float32(mass / body.get_mass()))
        body.set_mass(mass)
        self.world.set_object_friction(friction)

    def _engine_step(self, n: int) -> None:
        for _ in range(n):
            if self._object_force is not None:  # PhysX clears a body's forces after each step
                self._object_body.add_force_torque(self._object_force, np.zeros(3, np.float32))
            self.scene.step()

    def _engine_link_poses(self, links: list[str]) -> np.ndarray:
        return np.array([matrix(self._links[link].entity_pose) for link in links])

    def _engine_object_contacts(self):
        for contact in self.scene.get_contacts():
            bodies = contact.bodies
            if self._object_body not in bodies:
                continue
            link = self._link_names.get(bodies[1] if bodies[0] is self._object_body else bodies[0])
            for point in contact.points if link is not None else ():
                # PhysX reports impulses; over one step they are the force.
                yield link, float(point.separation), float(np.linalg.norm(point.impulse)) / self.config.timestep

    def _engine_render_points(self) -> np.ndarray:
        self.scene.update_render()
        self._camera.take_picture()
        position = self._camera.get_picture("Position")  # OpenGL camera frame: x right, y up, looking along -z
        mask = self._camera.get_picture("Segmentation")[..., 1] == self._object.per_scene_id
        T_gl_world = matrix(self._camera.entity.pose) @ self._T_gl_sapien  # the pose SAPIEN rendered from (float32)
        return position[mask][:, :3].astype(float) @ T_gl_world[:3, :3].T + T_gl_world[:3, 3]

    def object_pose(self) -> np.ndarray:
        return matrix(self._object.pose)

    def object_speed(self) -> float:
        return float(np.linalg.norm(self._object_body.linear_velocity))

    def _engine_info(self) -> dict[str, Any]:
        return {
            "version": self._sapien.__version__,
            "solver": f"PhysX TGS, {self.config.position_iterations} position iterations",
            "renderer": "SAPIEN Vulkan",
            "torsional_friction": self.config.torsional_friction,
        }

    def close(self) -> None:
        self.scene = self.world = None
