"""The time series a trial leaves for its recording."""

from __future__ import annotations

from typing import Any

import numpy as np

from egbench.interfaces import Scene
from egbench.objects.asset import ObjectAsset
from egbench.trial.judge import touching
from egbench.trial.placement import lowest_point


class Trace:
    """Frames of the scene at ``record_dt`` for the recorder (empty when recording is off).

    Each frame holds the simulated time, the phase, every link's and the object's world pose, the object's lowest
    point above the table, the fingertips and each finger's contact facts (separation, normal force), read once.
    """

    def __init__(self, scene: Scene, asset: ObjectAsset, period: float | None):
        self.scene, self.asset, self.period = scene, asset, period
        self.frames: list[dict[str, Any]] = []
        self._next = 0.0

    def restart(self) -> None:
        """The scene's clock started again (a reset to the placement): the next frame is recorded at once."""
        self._next = 0.0

    def maybe_record(self, phase: str) -> None:
        if self.period is None or self.scene.time + 1e-9 < self._next:
            return
        self._next = self.scene.time + self.period
        T_obj = self.scene.object_pose()
        t, links = self.scene.time, self.scene.link_poses_world()
        contacts = self.scene.finger_contacts()  # the scene is queried in the order it always was
        self.frames.append(
            {
                "t": t,
                "phase": phase,
                "links": links,
                "object": T_obj,
                "object_height": lowest_point(self.asset, T_obj),
                "fingers_touching": int(touching(contacts).sum()),
                "separation": np.array(contacts.separation_m, dtype=float),
                "force": np.array(contacts.normal_force_n, dtype=float),
                "tips": self.scene.fingertips_world(),
            }
        )
