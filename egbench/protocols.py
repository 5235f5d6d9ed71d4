"""The interfaces plugins implement. Typing protocols: a plugin needs no egbench base class.

Plugin classes take a validated pydantic ``Config`` (their class attribute) in ``__init__``; the registry checks
the methods below when it loads a plugin.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from egbench.arm import Arm
from egbench.gripper import Gripper
from egbench.types import ContactSet, GraspPlan, ObjectAsset, ObjectCloud


@runtime_checkable
class Scene(Protocol):
    """One simulated world (table, camera, one gripper, one object), driven by the trial protocol."""

    def load_object(self, asset: ObjectAsset) -> None: ...
    def place_object(self, T_object_world: np.ndarray) -> None: ...
    def set_gripper(self, T_palm_world: np.ndarray, actuators: np.ndarray) -> None:
        """Teleport the wrist, put every joint where these actuator values hold it (closed loops closed) and make
        them the targets (used for the pre-grasp pose)."""

    def command(self, T_palm_world: np.ndarray, actuators: np.ndarray) -> None:
        """Targets the wrist and the actuators track from now on (couplings map them onto driven joints)."""

    def step(self, seconds: float) -> None: ...
    def object_pose(self) -> np.ndarray: ...
    def object_speed(self) -> float: ...
    def observe_points(self) -> tuple[np.ndarray, np.ndarray]:
        """Segmented object points seen by the depth camera (world frame) and the camera position."""

    def fingertips_world(self) -> np.ndarray: ...
    def fingers_touching_object(self) -> np.ndarray:
        """(N,) bool: which fingers touch the object now."""

    def link_poses_world(self) -> dict[str, np.ndarray]: ...
    def is_unstable(self) -> bool: ...
    @property
    def time(self) -> float: ...
    @property
    def steps(self) -> int: ...
    def info(self) -> dict[str, Any]:
        """Backend name and version and the physics settings that decide outcomes (dt, solver, friction)."""

    def close(self) -> None: ...


class Simulator(Protocol):
    def make_scene(self, gripper: Gripper, camera: dict[str, Any], arm: Arm | None = None) -> Scene:
        """A scene with the gripper floating (wrist pose driven directly) or mounted on ``arm``'s flange."""


class ContactGenerator(Protocol):
    def propose(self, cloud: ObjectCloud, gripper: Gripper, rng: np.random.Generator) -> list[ContactSet]:
        """Ranked contact sets (best first), each with one point per finger."""


class IKSolver(Protocol):
    def solve(self, gripper: Gripper, contacts: ContactSet, cloud: ObjectCloud) -> GraspPlan: ...


class ObjectSet(Protocol):
    def list_objects(self) -> list[str]: ...
    def load(self, name: str) -> ObjectAsset: ...
