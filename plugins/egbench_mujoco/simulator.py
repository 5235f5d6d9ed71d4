"""MuJoCo backend: the world compiled from the gripper folder's URDF (``model.py``), driven through egbench's scene
kit; what is here is only what talks to MuJoCo."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from egbench.backend.kit import SceneKit
from egbench.backend.logs import engine_message
from egbench.backend.physics import TABLE_FRICTION, pair_friction
from egbench.errors import SimulatorUnavailableError
from egbench.geometry import quat_wxyz
from egbench.hands.arm import Arm
from egbench.hands.gripper import Gripper
from egbench.objects.asset import ObjectAsset
from egbench_mujoco.camera import DepthSegmentationCamera
from egbench_mujoco.gl import choose_gl_backend, render_fix
from egbench_mujoco.model import HIDDEN_GROUP, MOUNTED, build_model


class MujocoConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    timestep: float = Field(0.002, gt=0, le=0.01)
    impratio: float = Field(10.0, ge=1, description="friction-to-normal impedance ratio (less slip)")
    cone: str = Field("elliptic", pattern="^(elliptic|pyramidal)$")
    noslip_iterations: int = Field(3, ge=0, description="extra solver passes that stop slow slip in the hold")
    weld_solref: float = Field(0.004, gt=0, description="time constant of the wrist weld (s)")
    joint_damping: float = Field(0.05, ge=0)
    object_contact_solref: float | None = Field(
        0.004,
        gt=0,
        description="time constant of the hand-object contacts (s), as the table's 2·timestep: stiff, so a finger "
        "pressing with 20-30 N sinks < 1 mm, as in PyBullet and PhysX; null: MuJoCo's default 0.02 (before issue "
        "11: fingers sank 4-10 mm and grasps slipped that the other engines held)",
    )


def _max_geom(model) -> int:
    """Room in the renderer's scene for every geom the model has, with margin: MuJoCo's default of 10000 costs a
    large allocation each time a renderer is made (once per object) for scenes of a few dozen geoms."""
    return max(1000, 4 * model.ngeom)


def _mujoco_warning(message: str) -> None:
    engine_message("mujoco", message)


def _route_warnings(mujoco) -> None:
    """MuJoCo's warnings to the run's engines.log (with a handler installed it writes no MUJOCO_LOG.TXT into the
    working folder)."""
    mujoco.set_mju_user_warning(_mujoco_warning)


class MujocoSimulator:
    Config = MujocoConfig
    requires = ("mujoco",)  # imported when the first scene is built

    def __init__(self, config: MujocoConfig | None = None):
        self.config = config or MujocoConfig()

    def make_scene(self, gripper: Gripper, camera: dict[str, Any], arm: Arm | None = None) -> MujocoScene:
        return MujocoScene(gripper, camera, self.config, arm)


class MujocoScene(SceneKit):
    backend = "mujoco"

    def __init__(self, gripper: Gripper, camera: dict[str, Any], config: MujocoConfig, arm: Arm | None = None):
        super().__init__(gripper, camera, config.timestep, arm)
        choose_gl_backend()
        import mujoco

        _route_warnings(mujoco)
        self._mj = mujoco
        self.config = config
        self._camera_images = None  # a DepthSegmentationCamera, made at the first observation
        self._changed = False  # object dynamics changed since the model was built (egbench's external-force tests)
        self._build(None)
        self.park()

    def _build(self, asset: ObjectAsset | None) -> None:
        if self._camera_images is not None:
            self._camera_images.release()  # bound to the old model; the GL context is kept for the new one
        g, p = self.gripper, "" if self.arm is None else MOUNTED
        self.model = m = build_model(self._mj, g, self.camera, self.config, self.arm, asset)
        self.data = self._mj.MjData(m)
        if self.arm is None:
            self._root_qpos = m.jnt_qposadr[m.body_jntadr[m.body(g.root_link).id]]
            self._root_dof = m.jnt_dofadr[m.body_jntadr[m.body(g.root_link).id]]
            self._mocap = m.body_mocapid[m.body("wrist_target").id]
            # views into this MjData, written once per physics step while the wrist moves
            self._mocap_pos = self.data.mocap_pos[self._mocap]
            self._mocap_quat = self.data.mocap_quat[self._mocap]
        else:
            self._arm_qpos = np.array([m.jnt_qposadr[m.joint(j).id] for j in self.arm.joints])
            self._arm_dof = np.array([m.jnt_dofadr[m.joint(j).id] for j in self.arm.joints])
            self._arm_act = np.array([m.actuator(f"arm_{j}").id for j in self.arm.joints])
        self._drive_act = np.array([m.actuator(f"{p}drive_{j}").id for j in g.driven_joints])
        self._joint_qpos = np.array([m.jnt_qposadr[m.joint(p + j).id] for j in g.movable_joints])
        self._joint_dof = np.array([m.jnt_dofadr[m.joint(p + j).id] for j in g.movable_joints])
        self._body_of_link = {link: m.body(p + link).id for link in g.links}
        self._link_of_body = {body: link for link, body in self._body_of_link.items()}
        if asset is not None:
            self._obj_body = m.body("object").id
            self._obj_qpos = m.jnt_qposadr[m.body_jntadr[self._obj_body]]
            self._obj_dof = m.jnt_dofadr[m.body_jntadr[self._obj_body]]
            self._obj_geom = m.geom("object_geom").id
            self._obj_visual = m.geom("object_visual").id
            self._obj_pairs = np.flatnonzero(m.pair_geom1 == self._obj_geom)
            self._table_geom = m.geom("table").id
            self._obj_compiled = (float(m.body_mass[self._obj_body]), m.body_inertia[self._obj_body].copy())
        self._changed = False

    # --- engine calls ---------------------------------------------------------------------------------------
    def _engine_load_object(self, asset: ObjectAsset) -> None:
        if asset is not self.asset or self._changed:  # a model whose object dynamics changed is compiled afresh
            self._build(asset)
        else:
            self._mj.mj_resetData(self.model, self.data)

    def _engine_place_object(self, T_object_world: np.ndarray) -> None:
        q = self.data.qpos
        q[self._obj_qpos : self._obj_qpos + 3] = T_object_world[:3, 3]
        q[self._obj_qpos + 3 : self._obj_qpos + 7] = quat_wxyz(T_object_world[:3, :3])
        self.data.qvel[self._obj_dof : self._obj_dof + 6] = 0
        self._mj.mj_forward(self.model, self.data)

    def _engine_place_hand(self, T_root_world: np.ndarray, joint_values: np.ndarray, q_arm: np.ndarray | None) -> None:
        d = self.data
        d.qacc_warmstart[:] = 0  # a teleport: the solver's warm start from before it would make results history-bound
        if q_arm is None:
            d.qpos[self._root_qpos : self._root_qpos + 3] = T_root_world[:3, 3]
            d.qpos[self._root_qpos + 3 : self._root_qpos + 7] = quat_wxyz(T_root_world[:3, :3])
            d.qvel[self._root_dof : self._root_dof + 6] = 0
        else:
            d.qpos[self._arm_qpos] = q_arm
            d.qvel[self._arm_dof] = 0
        d.qpos[self._joint_qpos] = joint_values
        d.qvel[self._joint_dof] = 0
        self._mj.mj_forward(self.model, d)

    def _engine_command(self, joint_targets: np.ndarray, q_arm: np.ndarray | None) -> None:
        if q_arm is not None:
            self.data.ctrl[self._arm_act] = q_arm
        self.data.ctrl[self._drive_act] = joint_targets

    def _engine_move_wrist(self, T_wrist_world: np.ndarray, teleport: bool) -> None:
        self._mocap_pos[:] = T_wrist_world[:3, 3]
        self._mj.mju_mat2Quat(self._mocap_quat, T_wrist_world[:3, :3].ravel())

    def _engine_object_force(self, force_world: np.ndarray) -> None:
        self.data.xfrc_applied[self._obj_body] = [*force_world, 0.0, 0.0, 0.0]  # held until changed

    def _engine_object_dynamics(self, mass: float, friction: float) -> None:
        m = self.model
        self._changed = True
        mass0, inertia0 = self._obj_compiled
        m.body_mass[self._obj_body] = mass
        m.body_inertia[self._obj_body] = inertia0 * (mass / mass0)
        object_table = pair_friction(TABLE_FRICTION, friction)
        m.geom_friction[self._obj_geom, 0] = m.geom_friction[self._table_geom, 0] = object_table
        m.pair_friction[self._obj_pairs, :2] = pair_friction(self.gripper.spec.friction, friction)
        # the constraint solver's mass-dependent constants (body_invweight0, …) for the new mass; a scratch MjData
        # keeps this trial's state
        self._mj.mj_setConst(m, self._mj.MjData(m))

    def _engine_step(self, n: int) -> None:
        self._mj.mj_step(self.model, self.data, nstep=n)

    def _engine_link_poses(self, links: list[str]) -> np.ndarray:
        return self._body_poses([self._body_of_link[link] for link in links])

    def _body_poses(self, bodies: list[int]) -> np.ndarray:
        T = np.tile(np.eye(4), (len(bodies), 1, 1))
        T[:, :3, :3] = self.data.xmat[bodies].reshape(-1, 3, 3)
        T[:, :3, 3] = self.data.xpos[bodies]
        return T

    def _engine_object_contacts(self):
        d, m = self.data, self.model
        wrench = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            if self._obj_geom not in (c.geom1, c.geom2):
                continue
            link = self._link_of_body.get(m.geom_bodyid[c.geom2 if c.geom1 == self._obj_geom else c.geom1])
            if link is not None:
                self._mj.mj_contactForce(m, d, i, wrench)
                yield link, float(c.dist), abs(float(wrench[0]))

    def _ensure_camera(self) -> DepthSegmentationCamera:
        """The observing camera's renderer, bound to the current model."""
        try:
            if self._camera_images is None:
                self._render_option = self._mj.MjvOption()
                self._render_option.geomgroup[HIDDEN_GROUP] = 0
                self._camera_images = DepthSegmentationCamera(self._mj, self.camera.width, self.camera.height)
            if not self._camera_images.bound:
                self._camera_images.bind(self.model, "observer", _max_geom(self.model))
        except Exception as exc:
            raise SimulatorUnavailableError(f"mujoco: cannot render off-screen ({exc}); {render_fix()}") from exc
        return self._camera_images

    def _engine_render_points(self) -> np.ndarray:
        depth, seg = self._ensure_camera().render(self.data, self._render_option)
        mask = (seg[..., 0] == self._obj_visual) & (seg[..., 1] == int(self._mj.mjtObj.mjOBJ_GEOM))
        return self.camera.to_world(self.camera.back_project(depth, mask))

    def object_pose(self) -> np.ndarray:
        return self._body_poses([self._obj_body])[0]

    def object_speed(self) -> float:
        return float(np.linalg.norm(self.data.qvel[self._obj_dof : self._obj_dof + 3]))

    def diverged(self) -> bool:
        return bool(self.data.warning[self._mj.mjtWarning.mjWARN_BADQACC].number > 0)

    def joint_positions(self) -> np.ndarray:
        """Every movable gripper joint now, in ``Gripper.movable_joints`` order (rad or m)."""
        return self.data.qpos[self._joint_qpos].copy()

    def arm_joint_positions(self) -> np.ndarray:
        """The arm's joint values now, in ``arm.joints`` order (empty when floating)."""
        return np.zeros(0) if self.arm is None else self.data.qpos[self._arm_qpos].copy()

    def _engine_info(self) -> dict[str, Any]:
        return {
            "version": self._mj.__version__,
            "solver": "newton",
            "integrator": "implicitfast",
            "cone": self.config.cone,
            "impratio": self.config.impratio,
            "noslip_iterations": self.config.noslip_iterations,
            "object_contact_solref": self.config.object_contact_solref,
            "gl": os.environ.get("MUJOCO_GL"),
        }

    def close(self) -> None:
        if self._camera_images is not None:
            self._camera_images.close()
            self._camera_images = None
