"""What every backend's ``Scene`` does the same way between two control ticks: count physics steps against an
absolute clock, and move a floating wrist steadily to its commanded pose."""

from __future__ import annotations

import collections
import dataclasses

import numpy as np

from egbench.geometry import interpolate_pose_pairs, interpolate_poses, make_transform, quats_wxyz

# Where a floating gripper waits while the object settles and the camera looks: high above the table, palm down.
T_PARK_PALM_WORLD = make_transform(np.diag([1.0, -1.0, -1.0]), np.array([0.0, 0.0, 1.2]))


class PhysicsClock:
    """Steps to an absolute clock, so phases last what the protocol says whatever timestep divides them."""

    def __init__(self, timestep: float):
        self.timestep = timestep
        self.steps = 0
        self._target = 0.0

    def advance(self, seconds: float) -> int:
        """Physics steps to take now for ``seconds`` more of simulated time."""
        self._target = max(self._target, self.time) + seconds
        n = max(0, round((self._target - self.time) / self.timestep))
        self.steps += n
        return n

    @property
    def time(self) -> float:
        return self.steps * self.timestep

    def reset(self) -> None:
        self.steps, self._target = 0, 0.0


class WristPath:
    """A commanded wrist pose is reached steadily over the physics steps until the next command: a target moved
    once per control tick would make the hand jump in one step and stand still in the others, and a held object
    slips out of a hand that moves in jerks."""

    def __init__(self, T_world: np.ndarray):
        self.current = self.target = T_world
        # what ``expect`` computed, one entry per step call to come, and the ramp's paths (K, n, 4, 4) they index
        self._expected: collections.deque[_Expected] = collections.deque()
        self._ramp: np.ndarray | None = None
        self._ramp_quats: np.ndarray | None = None  # their quaternions (K, n, 4), once an engine asks for one
        self._stepped: tuple[int, np.ndarray] | None = None  # the ramp index and path ``poses`` returned last

    def teleport(self, T_world: np.ndarray) -> None:
        self.current = self.target = T_world
        self._expected.clear()
        self._stepped = None

    def command(self, T_world: np.ndarray) -> None:
        self.target = T_world

    def expect(self, targets_world: np.ndarray, n: int) -> None:
        """The targets (K, 4, 4) the next K commands will be, each followed by ``n`` physics steps: their paths are
        computed now, in one batch (and their quaternions with the first an engine asks for: ``quaternions_of``). A
        path is used only for the start, target and ``n`` it was computed for, to the bit; any other is computed
        when it is stepped, so a wrong guess costs time, never a different motion."""
        targets_world = np.asarray(targets_world, float)
        self._expected.clear()
        self._ramp = self._ramp_quats = None
        if n < 1 or not len(targets_world):
            return
        starts = np.concatenate([self.current[None], targets_world[:-1]])
        self._ramp = interpolate_pose_pairs(starts, targets_world, np.arange(1, n + 1) / n)
        self._expected.extend(_Expected(starts[k], targets_world[k], k) for k in range(len(targets_world)))

    def quaternions_of(self, path_world: np.ndarray) -> np.ndarray:
        """``quats_wxyz`` of a path's rotations (K, 4); for a path ``expect`` computed, converted with its whole
        ramp's at once."""
        stepped, ramp = self._stepped, self._ramp
        if stepped is None or ramp is None or stepped[1] is not path_world:
            return quats_wxyz(path_world[:, :3, :3])
        if self._ramp_quats is None:
            K, n = ramp.shape[:2]
            self._ramp_quats = quats_wxyz(ramp[:, :, :3, :3].reshape(-1, 3, 3)).reshape(K, n, 4)
        return self._ramp_quats[stepped[0]]

    def poses(self, n: int) -> np.ndarray | None:
        """The wrist pose for each of the next ``n`` physics steps, or None where it does not move."""
        expected = self._expected.popleft() if self._expected else None
        self._stepped = None
        if n == 0 or np.array_equal(self.current, self.target):
            return None
        if expected is not None and self._ramp is not None and expected.fits(self.current, self.target, n, self._ramp):
            path = self._ramp[expected.index]
            self._stepped = expected.index, path
        else:
            path = interpolate_poses(self.current, self.target, np.arange(1, n + 1) / n)
        self.current = self.target
        return path


@dataclasses.dataclass(frozen=True)
class _Expected:
    start: np.ndarray
    target: np.ndarray
    index: int  # of its path in the ramp

    def fits(self, start: np.ndarray, target: np.ndarray, n: int, ramp: np.ndarray) -> bool:
        """Whether its path is the one from ``start`` to ``target`` in ``n`` steps: the same poses, to the bit."""
        return (
            ramp.shape[1] == n and self.start.tobytes() == start.tobytes() and self.target.tobytes() == target.tobytes()
        )
