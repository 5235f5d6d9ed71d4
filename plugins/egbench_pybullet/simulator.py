"""PyBullet backend (DIRECT mode, TinyRenderer depth and segmentation) built from the same gripper folder, driven
through egbench's scene kit; the world is built by ``world.py``, what is here is only what talks to PyBullet."""

from __future__ import annotations

import contextlib
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from egbench.backend.kit import SceneKit
from egbench.backend.physics import TORSIONAL_FRICTION_M
from egbench.backend.quiet import native_output_silenced
from egbench.geometry import invert, make_transform
from egbench.hands.arm import Arm
from egbench.hands.gripper import Gripper
from egbench.objects.asset import ObjectAsset
from egbench_pybullet.world import World, matrix, xyzw

_NEAR, _FAR = 0.05, 3.0  # m: the depth camera's clipping planes


class PybulletConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    timestep: float = Field(0.002, gt=0, le=0.01)
    solver_iterations: int = Field(100, ge=1)
    erp: float = Field(0.8, gt=0, le=1, description="global error reduction; drives the wrist constraint")
    wrist_force: float = Field(500.0, gt=0, description="largest force of the wrist constraint (N)")
    torsional_friction: float = Field(
        TORSIONAL_FRICTION_M,
        ge=0,
        description="hand-object torsional friction (m; egbench.backend.physics): the object's spinning friction "
        "is this over the gripper's friction (Bullet combines s_a·μ_b + s_b·μ_a); 0: none (before issue 11)",
    )
    hand_gravity: bool = Field(
        False,
        description="gravity on the hand's links; off (default), each link is held up by its weight every step, as "
        "MuJoCo's gravcomp and SAPIEN's disabled gravity: with spring-bounded motors the fingers would sag",
    )
    drive: Literal["spring", "stiff"] = Field(
        "spring",
        description="'spring': each driven joint's motor may push with at most kp·|target − q| (up to max_force), "
        "updated every step: the servo force of MuJoCo's and SAPIEN's PD drives, so a blocked finger presses with "
        "kp times its offset; 'stiff': PyBullet's position motor at max_force whatever the offset (before issue 11)",
    )


class PybulletSimulator:
    Config = PybulletConfig
    requires = ("pybullet",)  # imported when the first scene is built

    def __init__(self, config: PybulletConfig | None = None):
        self.config = config or PybulletConfig()

    def make_scene(self, gripper: Gripper, camera: dict[str, Any], arm: Arm | None = None) -> PybulletScene:
        return PybulletScene(gripper, camera, self.config, arm)


def _bullet_client(pybullet):
    """A ``BulletClient`` (its own physics server) that looks each pybullet function up once: ``BulletClient`` binds
    the client id anew, through ``inspect``, on every attribute access (~2 µs; a trial makes hundreds of thousands);
    the functions kept are the same bound calls."""
    from pybullet_utils.bullet_client import BulletClient

    class Client(BulletClient):
        def __getattr__(self, name: str) -> Any:
            attribute = self.__dict__[name] = super().__getattr__(name)
            return attribute

        def disconnect(self) -> None:
            # the kept functions hold this client's id, which pybullet gives the next client: forget them first
            kept = [name for name in self.__dict__ if name not in ("_client", "_shapes", "_pid")]
            for name in kept:
                del self.__dict__[name]
            super().__getattr__("disconnect")()

    return Client(connection_mode=pybullet.DIRECT)


class PybulletScene(SceneKit):
    backend = "pybullet"

    def __init__(self, gripper: Gripper, camera: dict[str, Any], config: PybulletConfig, arm: Arm | None = None):
        super().__init__(gripper, camera, config.timestep, arm)
        with native_output_silenced():
            import pybullet

            self.client = c = _bullet_client(pybullet)
        self._pb, self.config, self._object = pybullet, config, None
        self._object_force: list[float] | None = None  # an external force on the object, applied every step
        self.world = w = World(pybullet, c, gripper, config, arm)
        self._hand, self.T_wrist_root = w.hand, w.T_com_root
        self._kp = np.array([kp for kp, _ in gripper.drive_limits()])
        self._max_force = np.array(w.forces)
        self._targets: np.ndarray | None = None
        self._links = list(range(c.getNumJoints(self._hand)))
        self._weights = [9.81 * c.getDynamicsInfo(self._hand, link)[0] for link in [-1, *self._links]]
        cam = self.camera
        self._view = c.computeViewMatrix(cam.eye_world.tolist(), cam.target_world.tolist(), [0, 0, 1])
        self._proj = c.computeProjectionMatrixFOV(cam.fovy_deg, cam.width / cam.height, _NEAR, _FAR)
        self.park()

    # --- engine calls ---------------------------------------------------------------------------------------
    def _engine_load_object(self, asset: ObjectAsset) -> None:
        pb, c = self._pb, self.client
        if self._object is not None:
            c.removeBody(self._object)
        shape = c.createCollisionShape(pb.GEOM_MESH, vertices=asset.hull_vertices.tolist())  # the shared hull
        visual = c.createVisualShape(
            pb.GEOM_MESH, vertices=asset.vertices.tolist(), indices=asset.faces.ravel().tolist()
        )
        moments, axes = asset.hull_inertia  # PyBullet would take a box around the shape's bounds
        self._object = c.createMultiBody(
            asset.mass, shape, visual, [0.5, 0, 0.2], baseInertialFrameOrientation=xyzw(axes)
        )
        # Bullet's default hull margin keeps the object ~1 mm off everything it touches.
        c.changeDynamics(
            self._object,
            -1,
            lateralFriction=asset.friction,
            spinningFriction=self.config.torsional_friction / self.gripper.spec.friction,
            localInertiaDiagonal=moments.tolist(),
            collisionMargin=0.0,
        )
        self._T_com_object = make_transform(axes, np.zeros(3))  # PyBullet reports the inertial frame's pose
        self._object_moments, self._object_force = moments, None

    def _engine_place_object(self, T_object_world: np.ndarray) -> None:
        T_com = T_object_world @ self._T_com_object
        self.client.resetBasePositionAndOrientation(self._object, T_com[:3, 3].tolist(), xyzw(T_com[:3, :3]))
        self.client.resetBaseVelocity(self._object, [0, 0, 0], [0, 0, 0])

    def _engine_place_hand(self, T_root_world: np.ndarray, joint_values: np.ndarray, q_arm: np.ndarray | None) -> None:
        c = self.client
        if q_arm is not None:
            for j, q in zip(self.world.arm_joints, q_arm, strict=True):
                c.resetJointState(self.world.arm_body, j, float(q), 0.0)
        T_com = T_root_world @ self.T_wrist_root
        c.resetBasePositionAndOrientation(self._hand, T_com[:3, 3].tolist(), xyzw(T_com[:3, :3]))
        c.resetBaseVelocity(self._hand, [0, 0, 0], [0, 0, 0])
        for j, q in zip(self.world.movable, joint_values, strict=True):
            c.resetJointState(self._hand, j, float(q), 0.0)
        c.performCollisionDetection()  # contacts of the new pose: Bullet kept the old pose's through a teleport

    def _engine_command(self, joint_targets: np.ndarray, q_arm: np.ndarray | None) -> None:
        c, control = self.client, self._pb.POSITION_CONTROL
        if q_arm is not None:
            forces = [self.arm.spec.max_force] * len(self.world.arm_joints)
            c.setJointMotorControlArray(
                self.world.arm_body, self.world.arm_joints, control, targetPositions=q_arm.tolist(), forces=forces
            )
        self._targets = np.asarray(joint_targets, float)
        self._drive()

    def _drive(self) -> None:
        """The hand's motors towards their targets; with the spring drive their force bound follows the offset."""
        forces = self.world.forces
        if self.config.drive == "spring":
            q = np.array([state[0] for state in self.client.getJointStates(self._hand, self.world.driven)])
            forces = np.minimum(self._kp * np.abs(self._targets - q), self._max_force).tolist()
        self.client.setJointMotorControlArray(
            self._hand,
            self.world.driven,
            self._pb.POSITION_CONTROL,
            targetPositions=self._targets.tolist(),
            forces=forces,
        )

    def _engine_move_wrist(self, T_wrist_world: np.ndarray, teleport: bool) -> None:
        self._hold_wrist(T_wrist_world, xyzw(T_wrist_world[:3, :3]))

    def _engine_follow_wrist(self, path_world: np.ndarray) -> None:
        for T_wrist, (w, x, y, z) in zip(path_world, self.wrist.quaternions_of(path_world), strict=True):
            self._hold_wrist(T_wrist, [x, y, z, w])
            self._engine_step(1)

    def _hold_wrist(self, T_wrist_world: np.ndarray, orientation_xyzw: list[float]) -> None:
        self.client.changeConstraint(
            self.world.wrist,
            jointChildPivot=T_wrist_world[:3, 3].tolist(),
            jointChildFrameOrientation=orientation_xyzw,
            maxForce=self.config.wrist_force,
        )

    def _engine_object_force(self, force_world: np.ndarray) -> None:
        self._object_force = [float(f) for f in force_world] if np.any(force_world) else None

    def _engine_object_dynamics(self, mass: float, friction: float) -> None:
        assert self.asset is not None
        moments = self._object_moments * (mass / self.asset.mass)
        # PyBullet multiplies the two bodies' coefficients: egbench's rule, for the hand and the table alike
        self.client.changeDynamics(
            self._object, -1, mass=mass, localInertiaDiagonal=moments.tolist(), lateralFriction=friction
        )

    def _engine_step(self, n: int) -> None:
        for _ in range(n):
            if self.config.drive == "spring" and self._targets is not None:
                self._drive()
            if not self.config.hand_gravity:
                self._hold_up_hand()
            if self._object_force is not None:  # external forces last one step
                centre = self.client.getBasePositionAndOrientation(self._object)[0]
                self.client.applyExternalForce(self._object, -1, self._object_force, centre, self._pb.WORLD_FRAME)
            self.client.stepSimulation()

    def _hold_up_hand(self) -> None:
        """Each hand link's weight, upwards at its centre of mass, for the next step (PyBullet has no per-body
        gravity; external forces last one step)."""
        c, frame = self.client, self._pb.WORLD_FRAME
        centres = [c.getBasePositionAndOrientation(self._hand)[0]]
        centres += [state[0] for state in c.getLinkStates(self._hand, self._links)]
        for link, weight, centre in zip([-1, *self._links], self._weights, centres, strict=True):
            c.applyExternalForce(self._hand, link, [0.0, 0.0, weight], centre, frame)

    def _engine_link_poses(self, links: list[str]) -> np.ndarray:
        return np.array([self._link_frame(self.world.link_index[link]) for link in links])

    def _link_frame(self, link: int) -> np.ndarray:
        if link == -1:
            position, xyzw = self.client.getBasePositionAndOrientation(self._hand)
            return matrix(position, xyzw) @ invert(self.T_wrist_root)
        state = self.client.getLinkState(self._hand, link, computeForwardKinematics=True)
        return matrix(state[4], state[5])  # the URDF link frame, not the centre of mass

    def _engine_object_contacts(self):
        for point in self.client.getContactPoints(bodyA=self._hand, bodyB=self._object):
            yield self.world.link_of_index[point[3]], point[8], point[9]  # link, contact distance, normal force

    def _engine_render_points(self) -> np.ndarray:
        w, h = self.camera.width, self.camera.height
        _, _, _, depth_buffer, seg = self.client.getCameraImage(
            w, h, self._view, self._proj, renderer=self._pb.ER_TINY_RENDERER
        )
        depth_buffer = np.reshape(depth_buffer, (h, w))
        z = _FAR * _NEAR / (_FAR - (_FAR - _NEAR) * depth_buffer)  # OpenGL depth buffer → distance along the axis
        return self.camera.to_world(self.camera.back_project(z, np.reshape(seg, (h, w)) == self._object))

    def object_pose(self) -> np.ndarray:
        position, xyzw = self.client.getBasePositionAndOrientation(self._object)
        return matrix(position, xyzw) @ invert(self._T_com_object)

    def object_speed(self) -> float:
        return float(np.linalg.norm(self.client.getBaseVelocity(self._object)[0]))

    def _engine_info(self) -> dict[str, Any]:
        return {
            "version": str(self._pb.getAPIVersion()),
            "solver": f"sequential impulse, {self.config.solver_iterations} iterations",
            "erp": self.config.erp,
            "drive": self.config.drive,
            "hand_gravity": self.config.hand_gravity,
            "torsional_friction": self.config.torsional_friction,
            "renderer": "TinyRenderer",
        }

    def close(self) -> None:
        with contextlib.suppress(Exception):  # already disconnected
            self.client.disconnect()
