"""The interfaces plugins implement, and the data classes passed between them and the harness. Typing protocols: a
plugin needs no egbench base class (a simulator backend may build on ``egbench.backend.kit.SceneKit``).

Plugin classes take a validated pydantic ``Config`` (their class attribute) in ``__init__``; the registry checks
the methods below when it loads a plugin.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from typing import Any, Protocol, runtime_checkable

import numpy as np

from egbench.hands.arm import Arm
from egbench.hands.gripper import Gripper
from egbench.objects.asset import ObjectAsset


@dataclasses.dataclass(frozen=True)
class ObjectCloud:
    """An observed, segmented object point cloud with outward unit normals."""

    points: np.ndarray  # (M, 3)
    normals: np.ndarray  # (M, 3), outward
    frame: str = "world"


@dataclasses.dataclass(frozen=True)
class ContactSet:
    """N contact points on the object, with outward normals, and the generator's score."""

    points: np.ndarray  # (N, 3)
    normals: np.ndarray  # (N, 3)
    score: float  # the generator's own ranking value; the harness computes GQS itself


@dataclasses.dataclass(frozen=True)
class PointScores:
    """Per-point values a generator computed on the cloud it scored (EfficientGrasp's stage-1 scores), for the
    trial's recording only: the harness judges nothing by them."""

    points: np.ndarray  # (M, 3) world frame: the points scored (the observed cloud, or what the generator made of it)
    scores: np.ndarray  # (M,) higher is better; any scale (the recording colours them from lowest to highest)
    label: str = "score"  # what the values are, for the recording's legend


class Proposals(list[ContactSet]):
    """What ``ContactGenerator.propose`` may return instead of a plain list: the same ranked ``ContactSet``s (it is a
    list), with the generator's per-point scores attached for the recording."""

    def __init__(self, sets: Iterable[ContactSet] = (), point_scores: PointScores | None = None):
        super().__init__(sets)
        self.point_scores = point_scores


def point_scores_of(sets: object) -> PointScores | None:
    """The per-point scores a generator attached to what ``propose`` returned (``Proposals``), else None."""
    return sets.point_scores if isinstance(sets, Proposals) else None


@dataclasses.dataclass(frozen=True)
class GraspPlan:
    """What the IK solver decided: wrist pose, actuator targets and the predicted fit per finger."""

    T_palm_world: np.ndarray  # (4, 4)
    actuators: np.ndarray  # (A,) actuator targets
    targets_world: np.ndarray  # (N, 3) the contact points, in finger order
    predicted_tips_world: np.ndarray  # (N, 3) fingertips the model predicts for this plan
    residual_per_finger: np.ndarray  # (N,) metres
    reachable: bool
    approach_world: np.ndarray  # (3,) unit vector the palm moves along to reach the object
    solve_time_s: float = 0.0


@dataclasses.dataclass(frozen=True)
class FingerContacts:
    """What the engine reports now between each finger and the object, before any rule is applied: the trial's
    judge decides "touching" from these (``egbench.trial.judge``), the same way for every backend."""

    separation_m: np.ndarray  # (N,) nearest contact point of the finger (< 0: penetrating); inf: none
    normal_force_n: np.ndarray  # (N,) total normal force between the finger and the object (N)

    @staticmethod
    def none(n_fingers: int) -> FingerContacts:
        return FingerContacts(np.full(n_fingers, np.inf), np.zeros(n_fingers))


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

    def expect_palm_path(self, T_palm_world: np.ndarray, seconds: float) -> None:
        """The palm poses (K, 4, 4) the next K ``command`` calls will send, each followed by ``step(seconds)``: a hint
        that lets the scene prepare their motion at once. The physics is the same with or without it. Optional: the
        protocol calls it only where the scene has it (``egbench.trial.execute.tell_palm_path``)."""

    def step(self, seconds: float) -> None: ...
    def object_pose(self) -> np.ndarray: ...
    def object_speed(self) -> float: ...
    def observe_points(self) -> tuple[np.ndarray, np.ndarray]:
        """Segmented object points seen by the depth camera (world frame) and the camera position."""

    def fingertips_world(self) -> np.ndarray: ...
    def finger_contacts(self) -> FingerContacts:
        """The engine's contact points between each finger's links and the object now, reduced per finger."""

    def link_poses_world(self) -> dict[str, np.ndarray]: ...
    def set_object_dynamics(self, mass: float | None = None, friction: float | None = None) -> None:
        """From now until the next ``load_object``: the object's mass (kg; inertia scaled with it) and its friction
        coefficient (the pair rule of ``egbench.backend.physics`` combines it with the hand's and the table's); None
        keeps a value. Protocols that test with other physics than they observe with set these after observing."""

    def set_object_load(self, force_world: np.ndarray, gravity: bool = True) -> None:
        """From now until the next call or ``load_object``: a constant force (N, world frame) on the object's centre
        of mass, and whether gravity acts on the object (the external-force tests)."""

    def diverged(self) -> bool:
        """Whether the engine itself reported a failed solve (MuJoCo's bad-acceleration warning); False for an engine
        with no such report. The judge adds its own checks on the state (``egbench.trial.judge.unstable``)."""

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
        """Ranked contact sets (best first), each with one point per finger; optionally a ``Proposals`` list that
        carries per-point scores for the recording."""


class IKSolver(Protocol):
    def solve(self, gripper: Gripper, contacts: ContactSet, cloud: ObjectCloud) -> GraspPlan: ...


class ObjectSet(Protocol):
    def list_objects(self) -> list[str]: ...
    def load(self, name: str) -> ObjectAsset: ...
