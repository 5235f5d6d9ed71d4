"""A gripper folder (``gripper.yaml`` plus a URDF) opened and checked, with its backend-neutral kinematics in numpy:
actuators through the couplings to joints, forward kinematics to fingertips in the palm frame."""

from __future__ import annotations

from functools import cached_property
from pathlib import Path

import numpy as np

from egbench.config.yamlio import load_folder_spec
from egbench.errors import ConfigError
from egbench.geometry import invert, make_transform, rpy_matrix
from egbench.hands import collision, couplings, grasp_policy
from egbench.hands.hashing import folder_hash
from egbench.hands.loops import LOOP_TOLERANCE, LoopSolver, loop_gaps_at
from egbench.hands.sampling import sobol_actuators
from egbench.hands.spec import GripperSpec
from egbench.hands.urdf import UrdfTree


class Gripper:
    """A validated gripper folder: spec, description path and kinematics."""

    def __init__(self, folder: Path, spec: GripperSpec):
        self.folder = folder
        self.spec = spec
        self.description_path = (folder / spec.description).resolve()
        if not self.description_path.is_file():
            raise ConfigError(f"{folder / 'gripper.yaml'} description: file not found: {spec.description}")
        self._parse_urdf()
        self._check_names()

    @staticmethod
    def load(folder: Path | str) -> Gripper:
        return Gripper(*load_folder_spec(Path(folder), "gripper.yaml", GripperSpec, "a gripper"))

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def n_fingers(self) -> int:
        return len(self.spec.fingers)

    @property
    def n_actuators(self) -> int:
        return len(self.spec.actuators)

    @cached_property
    def content_hash(self) -> str:
        return folder_hash(self.folder, self.description_path)

    # --- description -------------------------------------------------------------------------------------
    def _parse_urdf(self) -> None:
        tree = UrdfTree.parse(self.description_path)
        self.tree = tree
        self.links, self.joints, self.root_link = tree.links, tree.joints, tree.root_link
        self.parent_joint, self.movable_joints = tree.parent_joint, tree.movable_joints
        self.collision_shapes = tree.collision_shapes
        if not self.collision_shapes:
            raise ConfigError(
                f"{self.description_path}: no <collision> shapes: the hand would pass through the object and the "
                "table (and no table-clearance check could be made)"
            )
        for link, kind, _, _, mesh in self.collision_shapes:
            if kind not in collision.KINDS:
                raise ConfigError(
                    f"{self.description_path} link {link!r}: collision shape <{kind}> is not supported "
                    f"({', '.join(collision.KINDS)})"
                )
            if kind == "mesh" and not Path(mesh).is_file():
                raise ConfigError(f"{self.description_path} link {link!r}: collision mesh not found: {mesh}")

    def _check_names(self) -> None:
        where = f"{self.folder / 'gripper.yaml'}"
        links, movable = set(self.links), set(self.movable_joints)
        for i, f in enumerate(self.spec.fingers):
            if f.link not in links:
                raise ConfigError(f"{where} fingers.{i}.link: no link {f.link!r} in {self.description_path.name}")
        if self.spec.palm.link not in links:
            raise ConfigError(f"{where} palm.link: no link {self.spec.palm.link!r} in {self.description_path.name}")
        for i, a in enumerate(self.spec.actuators):
            if a.joint not in movable:
                raise ConfigError(f"{where} actuators.{i}.joint: no movable joint {a.joint!r}")
        for i, c in enumerate(self.spec.couplings):
            if c.joint not in movable:
                raise ConfigError(f"{where} couplings.{i}.joint: no movable joint {c.joint!r}")
        for i, loop in enumerate(self.spec.closed_loops):
            for side in ("link_a", "link_b"):
                if getattr(loop, side) not in links:
                    raise ConfigError(f"{where} closed_loops.{i}.{side}: no link {getattr(loop, side)!r}")

    # --- actuators → joints ------------------------------------------------------------------------------
    @cached_property
    def actuator_ranges(self) -> np.ndarray:
        return np.array([a.range for a in self.spec.actuators], float)

    @cached_property
    def workspace_ranges(self) -> np.ndarray:
        """(A, 2) what the grasp workspace samples: each actuator's ``workspace_range``, else its range."""
        return np.array([a.workspace_range or a.range for a in self.spec.actuators], float)

    @cached_property
    def open_actuators(self) -> np.ndarray:
        return np.array([a.open for a in self.spec.actuators], float)

    @cached_property
    def driven_joints(self) -> list[str]:
        """Joints with a drive: actuated joints then coupled joints (each gets a position servo)."""
        return couplings.driven_joints(self.spec)

    @cached_property
    def coupling_matrix(self) -> tuple[np.ndarray, np.ndarray]:
        """(C, d) with joint targets q_driven = C @ a + d for actuator values a."""
        return couplings.coupling_matrix(self.spec)

    def joint_targets(self, actuators: np.ndarray) -> np.ndarray:
        """Driven-joint targets for actuator values (..., A) → (..., len(driven_joints))."""
        return couplings.joint_targets(self.coupling_matrix, actuators)

    def drive_limits(self) -> list[tuple[float, float]]:
        """(kp, max_force) per driven joint, a coupled joint inheriting its actuator's drive."""
        return couplings.drive_limits(self.spec)

    def pregrasp_actuators(self, actuators: np.ndarray) -> np.ndarray:
        """The hand for the approach: preshape actuators at their planned values, the others opened past the plan
        by their ``approach_margin``, at most to open."""
        return grasp_policy.pregrasp_actuators(self.spec, self.open_actuators, actuators)

    def closing_targets(self, actuators: np.ndarray) -> np.ndarray:
        """Targets a little past the plan, away from the open configuration, so the fingers squeeze."""
        return grasp_policy.closing_targets(self.spec, self.open_actuators, self.actuator_ranges, actuators)

    @cached_property
    def grip_offsets(self) -> np.ndarray:
        """(A,) how far past the touch each actuator's target goes to squeeze with its ``grip_force``."""
        return grasp_policy.grip_offsets(self.spec)

    def closing_directions(self, actuators: np.ndarray) -> np.ndarray:
        """(A,) +1/-1 for the actuators that close towards the plan ``actuators``, 0 for the others."""
        return grasp_policy.closing_directions(self.spec, self.open_actuators, actuators)

    @cached_property
    def actuator_fingers(self) -> np.ndarray:
        """(A, N) bool: which fingertips each actuator moves (the kinematic model, from mid-range)."""
        lo, hi = self.actuator_ranges.T
        mid = (lo + hi) / 2
        step = 1e-3 * (hi - lo)
        probes = np.vstack([mid, mid + np.diag(step)])
        if self.spec.closed_loops:  # a linkage may not close at mid-range: probe from the open hand instead
            probes = np.vstack(
                [
                    self.open_actuators,
                    self.open_actuators + np.diag(np.where(self.open_actuators + step > hi, -step, step)),
                ]
            )
        tips = self.fingertips_palm(probes)
        moved = np.linalg.norm(tips[1:] - tips[0], axis=-1)
        return moved > 1e-7

    # --- kinematics ---------------------------------------------------------------------------------------
    @cached_property
    def T_palm_root(self) -> np.ndarray:
        """Palm frame in the root-link frame (the palm link must be rigid with the root)."""
        T = self.link_transforms(self.open_actuators[None])[self.spec.palm.link][0]
        return T @ make_transform(rpy_matrix(self.spec.palm.rpy), np.array(self.spec.palm.xyz))

    @cached_property
    def _collision_points(self) -> list[np.ndarray]:
        return [collision.shape_points(kind, size, mesh, link) for link, kind, size, _, mesh in self.collision_shapes]

    def collision_points_palm(self, actuators: np.ndarray) -> np.ndarray:
        """Points of every collision shape of the hand (box corners, points on spheres and cylinder rims, mesh hull
        vertices), in the palm frame: (B, A) → (B, K, 3). What must clear the table."""
        actuators = np.atleast_2d(actuators)
        frames = self.link_transforms(actuators)
        return collision.collision_points_palm(
            self.collision_shapes, self._collision_points, frames, invert(self.T_palm_root), len(actuators)
        )

    @cached_property
    def approach_palm(self) -> np.ndarray:
        """Unit approach axis in the palm frame."""
        return grasp_policy.approach_axis(self.spec)

    @cached_property
    def passive_joints(self) -> list[str]:
        """Movable joints without a drive: held at zero in open chains, solved by loop closure in closed ones."""
        return couplings.passive_joints(self.movable_joints, self.driven_joints)

    @cached_property
    def _loops(self) -> LoopSolver:
        # Built on first use and kept: it holds the closed-loop seeds, which take a while to solve.
        return LoopSolver(
            self.tree,
            self.spec.closed_loops,
            self.driven_joints,
            self.passive_joints,
            self.actuator_ranges,
            self.coupling_matrix,
        )

    def joint_values(self, actuators: np.ndarray) -> np.ndarray:
        """Every movable joint (``movable_joints`` order) for actuator values (B, A) → (B, M), closed loops
        closed by Gauss-Newton over the passive joints."""
        return self._loops.joint_values(actuators)

    def loop_gap(self, actuators: np.ndarray) -> np.ndarray:
        """Largest distance between the two points of any closed loop, per configuration: (B, A) → (B,)."""
        return self._loops.loop_gap(actuators)

    def loop_gaps_at(self, link_poses_world: dict[str, np.ndarray]) -> np.ndarray:
        """Distance between the two points of each closed loop for link poses a scene reports (any frame): (L,)."""
        return loop_gaps_at(self.spec.closed_loops, link_poses_world)

    @property
    def rows_independent(self) -> bool:
        """Whether a configuration's kinematics (link frames, tips, collision points) come out the same, bit for bit,
        whatever batch it is computed in: an open chain's do; a closed loop's joint values are solved for the whole
        batch at once (one convergence test), so there a row can depend on its batch. Planning that splits or keeps
        rows (chunked refinement, kept row geometry, lazily checked candidates) relies on it."""
        return not self.spec.closed_loops

    def link_transforms(self, actuators: np.ndarray) -> dict[str, np.ndarray]:
        """Link frames in the root frame for a batch of actuator values (B, A) → {link: (B, 4, 4)}."""
        return self.tree.frames(self.joint_values(actuators))

    def fingertip_frames_palm(self, actuators: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fingertip positions and unit pad normals (the way each pad pushes) in the palm frame, from one
        forward-kinematics pass: (B, A) → ((B, N, 3), (B, N, 3))."""
        frames = self.link_transforms(actuators)
        R, t, fingers = self._tip_terms
        RT = R.T
        B = len(next(iter(frames.values())))
        # written into the outputs finger by finger: the same values, without np.stack's per-call overhead
        tips, normals = np.empty((B, len(fingers), 3)), np.empty((B, len(fingers), 3))
        for i, (link, tip, pad) in enumerate(fingers):
            T = frames[link]
            rotation = T[:, :3, :3]
            tips[:, i] = (rotation @ tip + T[:, :3, 3]) @ RT + t
            normals[:, i] = (rotation @ pad) @ RT
        return tips, normals

    @cached_property
    def _tip_terms(self) -> tuple[np.ndarray, np.ndarray, list[tuple[str, np.ndarray, np.ndarray]]]:
        """What ``fingertip_frames_palm`` needs besides the link frames, computed once (the IK calls it per
        residual evaluation): the root-to-palm rotation and translation, and per finger its link, tip and unit pad
        normal."""
        T_root_palm = invert(self.T_palm_root)
        fingers = []
        for f in self.spec.fingers:
            n = np.array(f.pad_normal, float)
            fingers.append((f.link, np.array(f.tip), n / np.linalg.norm(n)))
        return T_root_palm[:3, :3], T_root_palm[:3, 3], fingers

    def fingertips_palm(self, actuators: np.ndarray) -> np.ndarray:
        """Fingertip positions in the palm frame: (B, A) → (B, N, 3)."""
        return self.fingertip_frames_palm(actuators)[0]

    def fingertip_normals_palm(self, actuators: np.ndarray) -> np.ndarray:
        """Unit pad normals in the palm frame: (B, A) → (B, N, 3)."""
        return self.fingertip_frames_palm(actuators)[1]

    def finger_links(self) -> list[list[str]]:
        """Links of each finger: the chain from its tip link up to the first link another finger shares."""
        chains = []
        for f in self.spec.fingers:
            chain, link = [], f.link
            while link != self.root_link:
                chain.append(link)
                link = self.parent_joint[link].parent
            chains.append(chain)
        shared = {
            link for i, c in enumerate(chains) for link in c if any(link in o for o in chains[:i] + chains[i + 1 :])
        }
        return [[link for link in c if link not in shared] for c in chains]

    def workspace(
        self, rows: int = 4096, seed: int = 0, ranges: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Fingertip workspace (paper §IV-A): (L, N, 3) fingertips in the palm frame and (L, A) actuators.

        Actuator space (``ranges`` (A, 2), default the actuator ranges: all the hand reaches; the grasp workspace
        passes ``workspace_ranges``) is sampled by a scrambled Sobol sequence (low discrepancy, deterministic per
        seed). Closed loops are closed by the kinematic solver; actuator values whose loop cannot close (outside a
        linkage's workspace) are dropped, so fewer than ``rows`` rows may come back.
        """
        actuators = sobol_actuators(self.actuator_ranges if ranges is None else ranges, rows, seed)
        if self.spec.closed_loops:
            actuators = actuators[self.loop_gap(actuators) < LOOP_TOLERANCE]
        return self.fingertips_palm(actuators), actuators
