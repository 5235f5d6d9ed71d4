"""The scene kit: everything a backend's ``Scene`` does that is not a call into its engine, written once.

A backend subclasses ``SceneKit`` and implements the ``_engine_*`` methods (build the world, teleport and drive the
hand, step, read poses, contacts and depth); the kit turns them into the ``egbench.interfaces.Scene`` the trial
protocol drives: the floating-versus-arm branch of ``set_gripper``/``command``, the wrist's steady path and the
physics clock, the park pose, fingertips from link frames, contacts reduced per finger, the camera's pose and
back-projection, and the ``info()`` fields every backend reports.
"""

from __future__ import annotations

import abc
from collections.abc import Iterable
from typing import Any, ClassVar

import numpy as np

from egbench.backend.camera import CameraRig
from egbench.backend.physics import GRAVITY_M_S2, RULE
from egbench.backend.stepping import T_PARK_PALM_WORLD, PhysicsClock, WristPath
from egbench.geometry import invert
from egbench.hands.arm import Arm
from egbench.hands.gripper import Gripper
from egbench.interfaces import FingerContacts
from egbench.objects.asset import ObjectAsset


class SceneKit(abc.ABC):
    """Base of the built-in backends' scenes (and of any third-party one that wants it)."""

    backend: ClassVar[str]  # the name ``info()`` reports

    def __init__(self, gripper: Gripper, camera: dict[str, Any], timestep: float, arm: Arm | None = None):
        self.gripper, self.arm = gripper, arm
        self.camera = CameraRig.from_settings(camera)
        self.asset: ObjectAsset | None = None
        self.clock = PhysicsClock(timestep)
        self.T_root_palm = invert(gripper.T_palm_root)
        # The frame the engine's wrist constraint holds, in the root link's frame (PyBullet: the centre of mass).
        self.T_wrist_root = np.eye(4)
        self.wrist = WristPath(T_PARK_PALM_WORLD @ self.T_root_palm)
        self.q_arm = None if arm is None else arm.home.copy()
        self.finger_of_link = {link: i for i, links in enumerate(gripper.finger_links()) for link in links}
        self.tip_links = [f.link for f in gripper.spec.fingers]
        self.tip_offsets_link = np.array([f.tip for f in gripper.spec.fingers], float)

    # --- what a backend implements: calls into its engine ---------------------------------------------------
    @abc.abstractmethod
    def _engine_load_object(self, asset: ObjectAsset) -> None:
        """Add the object (its ``hull_vertices`` collide, its mesh is what the camera sees), replacing any other;
        rebuild the world where the engine keeps state across trials."""
        ...

    @abc.abstractmethod
    def _engine_place_object(self, T_object_world: np.ndarray) -> None:
        """Put the object there, at rest."""
        ...

    @abc.abstractmethod
    def _engine_place_hand(self, T_root_world: np.ndarray, joint_values: np.ndarray, q_arm: np.ndarray | None) -> None:
        """Teleport, at rest: the hand's root (floating) or the arm's joints (mounted), and every movable joint
        (``Gripper.movable_joints`` order)."""
        ...

    @abc.abstractmethod
    def _engine_command(self, joint_targets: np.ndarray, q_arm: np.ndarray | None) -> None:
        """Targets of the driven joints (``Gripper.driven_joints`` order) and, when mounted, of the arm's joints."""
        ...

    @abc.abstractmethod
    def _engine_move_wrist(self, T_wrist_world: np.ndarray, teleport: bool) -> None:
        """Floating only: where the wrist constraint holds the hand for the next physics step (``teleport``: at once,
        before a ``_engine_place_hand``)."""
        ...

    @abc.abstractmethod
    def _engine_step(self, n: int) -> None: ...

    @abc.abstractmethod
    def _engine_link_poses(self, links: list[str]) -> np.ndarray:
        """(K, 4, 4) URDF link frames in the world."""
        ...

    @abc.abstractmethod
    def _engine_object_contacts(self) -> Iterable[tuple[str, float, float]]:
        """The engine's contact points between the object and gripper links now: (link name, signed separation in
        m, normal force in N)."""
        ...

    @abc.abstractmethod
    def _engine_render_points(self) -> np.ndarray:
        """The object's visible surface, (M, 3) in the world (from a depth image: ``CameraRig.back_project`` and
        ``CameraRig.to_world``; an engine that stores the camera's pose at lower precision maps with that pose)."""
        ...

    @abc.abstractmethod
    def _engine_info(self) -> dict[str, Any]:
        """``version`` and the engine's own settings that decide outcomes (solver, iterations, renderer)."""
        ...

    @abc.abstractmethod
    def _engine_object_force(self, force_world: np.ndarray) -> None:
        """A force (N, world frame) on the object's centre of mass at every physics step from now until the next
        call (zeros: none) or the next ``_engine_load_object``."""
        ...

    @abc.abstractmethod
    def _engine_object_dynamics(self, mass: float, friction: float) -> None:
        """From now until the next ``_engine_load_object``: the object's mass (kg; its inertia scaled with it, its
        centre of mass kept) and its friction coefficient (``egbench.backend.physics``: the pair rule combines it with
        the gripper's and the table's, as at load)."""
        ...

    @abc.abstractmethod
    def object_pose(self) -> np.ndarray: ...

    @abc.abstractmethod
    def object_speed(self) -> float: ...

    def diverged(self) -> bool:
        return False

    def close(self) -> None:  # noqa: B027  (optional: most engines have nothing to release)
        """Release renderers and other resources."""

    # --- the Scene interface ------------------------------------------------------------------------------
    def load_object(self, asset: ObjectAsset) -> None:
        self._engine_load_object(asset)
        self.asset = asset
        self._object_mass, self._object_force, self._object_gravity = asset.mass, np.zeros(3), True
        self.clock.reset()
        self.park()

    def place_object(self, T_object_world: np.ndarray) -> None:
        self.park()
        self._engine_place_object(T_object_world)

    def set_object_dynamics(self, mass: float | None = None, friction: float | None = None) -> None:
        assert self.asset is not None, "load_object first"
        self._object_mass = self._object_mass if mass is None else float(mass)
        self._engine_object_dynamics(self._object_mass, self.asset.friction if friction is None else float(friction))
        if not self._object_gravity:
            self._send_object_force()  # the weight to cancel changed with the mass

    def set_object_load(self, force_world: np.ndarray, gravity: bool = True) -> None:
        self._object_force, self._object_gravity = np.asarray(force_world, float).copy(), bool(gravity)
        self._send_object_force()

    def _send_object_force(self) -> None:
        """The commanded force plus, with gravity off for the object, its weight upwards (one uniform field)."""
        force = self._object_force.copy()
        if not self._object_gravity:
            force[2] += self._object_mass * GRAVITY_M_S2
        self._engine_object_force(force)

    def park(self) -> None:
        """Out of the camera's way: the floating gripper high above the table, the arm at home; hand open."""
        if self.arm is None:
            self.set_gripper(T_PARK_PALM_WORLD, self.gripper.open_actuators)
        else:
            home = self.arm.home.copy()
            self._teleport(self.arm.root_world(home)[0], self.gripper.open_actuators, home)

    def _teleport(self, T_root_world: np.ndarray, actuators: np.ndarray, q_arm: np.ndarray | None) -> None:
        self.q_arm = q_arm
        self._engine_place_hand(T_root_world, self.gripper.joint_values(actuators)[0], q_arm)
        self._engine_command(self.gripper.joint_targets(actuators), q_arm)

    def set_gripper(self, T_palm_world: np.ndarray, actuators: np.ndarray) -> None:
        T_root = T_palm_world @ self.T_root_palm
        if self.arm is None:
            T_wrist = T_root @ self.T_wrist_root
            self.wrist.teleport(T_wrist)
            self._engine_move_wrist(T_wrist, teleport=True)
            self._teleport(T_root, actuators, None)
        else:
            self._teleport(T_root, actuators, self.arm.place(T_root))
        self.command(T_palm_world, actuators)

    def command(self, T_palm_world: np.ndarray, actuators: np.ndarray) -> None:
        if self.arm is None:
            self.wrist.command(self._floating_wrist(T_palm_world))
        else:
            self.q_arm = self.arm.follow(T_palm_world @ self.T_root_palm, self.q_arm)
        self._engine_command(self.gripper.joint_targets(actuators), self.q_arm)

    def _floating_wrist(self, T_palm_world: np.ndarray) -> np.ndarray:
        """Where the floating wrist constraint holds the hand for the palm at ``T_palm_world``."""
        return (T_palm_world @ self.T_root_palm) @ self.T_wrist_root

    def expect_palm_path(self, T_palm_world: np.ndarray, seconds: float) -> None:
        """The palm poses (K, 4, 4) the next K commands will send, each followed by ``seconds`` of stepping: a
        floating wrist computes its paths between them now, at once (``WristPath.expect``). A hint for speed only."""
        if self.arm is None:
            targets = np.array([self._floating_wrist(T_palm) for T_palm in T_palm_world])
            self.wrist.expect(targets, round(seconds / self.clock.timestep))

    def step(self, seconds: float) -> None:
        n = self.clock.advance(seconds)
        path = None if self.arm is not None else self.wrist.poses(n)
        if path is None:
            if n:
                self._engine_step(n)
            return
        self._engine_follow_wrist(path)

    def _engine_follow_wrist(self, path_world: np.ndarray) -> None:
        """One physics step per wrist pose of ``path_world`` (K, 4, 4), the wrist moved before each. An engine that
        converts each pose (to a quaternion, say) overrides it to convert the whole path at once."""
        for T_wrist in path_world:
            self._engine_move_wrist(T_wrist, teleport=False)
            self._engine_step(1)

    def fingertips_world(self) -> np.ndarray:
        T = self._engine_link_poses(self.tip_links)
        return np.einsum("nij,nj->ni", T[:, :3, :3], self.tip_offsets_link) + T[:, :3, 3]

    def link_poses_world(self) -> dict[str, np.ndarray]:
        return dict(zip(self.gripper.links, self._engine_link_poses(self.gripper.links), strict=True))

    def finger_contacts(self) -> FingerContacts:
        contacts = FingerContacts.none(self.gripper.n_fingers)
        for link, separation, force in self._engine_object_contacts():
            finger = self.finger_of_link.get(link)
            if finger is not None:
                contacts.separation_m[finger] = min(contacts.separation_m[finger], separation)
                contacts.normal_force_n[finger] += force
        return contacts

    def observe_points(self) -> tuple[np.ndarray, np.ndarray]:
        return self._engine_render_points(), self.camera.eye_world.copy()

    @property
    def time(self) -> float:
        return self.clock.time

    @property
    def steps(self) -> int:
        return self.clock.steps

    def info(self) -> dict[str, Any]:
        return {
            "backend": self.backend,
            "timestep": self.clock.timestep,
            "gripper_friction": self.gripper.spec.friction,
            "object_friction": self.asset.friction if self.asset else None,
            "friction_rule": RULE,
            **self._engine_info(),
        }
