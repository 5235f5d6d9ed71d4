"""Random N-tuples on the observed cloud, kept when the gripper's fingertips can span them, ranked by GQS."""

from __future__ import annotations

import numpy as np
from pydantic import ConfigDict, Field

from egbench.config.versioned import Versioned
from egbench.grasp.candidates import candidate_tuples, signature_accept
from egbench.grasp.completion import COMPLETION_CHOICES, Completion, complete_cloud
from egbench.grasp.metrics import cloud_frame, top_gqs
from egbench.hands.gripper import Gripper
from egbench.interfaces import ContactSet, ObjectCloud


class RandomConfig(Versioned):
    """Fields in ``ADDED`` are dumped only when set, so suites without them keep their trial ids."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    ADDED = ("complete",)
    candidates: int = Field(32768, ge=1, description="random N-tuples drawn per observation")
    top_k: int = Field(20, ge=1, description="how many ranked sets are returned")
    min_separation: float = Field(0.01, ge=0, description="smallest distance between two contacts (m)")
    span_filter: bool = Field(True, description="drop tuples wider than the gripper's fingertip workspace")
    signature_tolerance: float | None = Field(
        0.01, gt=0, description="drop tuples whose pairwise distances match no workspace row this closely (m)"
    )
    complete: Completion = Field(
        "none", description=f"{COMPLETION_CHOICES}. Default 'none': the paper's baseline, contacts on what is seen"
    )


class RandomContactGenerator:
    Config = RandomConfig

    def __init__(self, config: RandomConfig | None = None):
        self.config = config or RandomConfig()

    def input_cloud(self, cloud: ObjectCloud) -> ObjectCloud:
        """The cloud the sets are drawn from: the observed one, or with its mirror image (``complete: mirror``)."""
        return complete_cloud(cloud, self.config.complete)

    def propose(self, cloud: ObjectCloud, gripper: Gripper, rng: np.random.Generator) -> list[ContactSet]:
        cfg = self.config
        cloud = self.input_cloud(cloud)
        idx = candidate_tuples(cloud.points, gripper, rng, cfg.candidates, cfg.min_separation, cfg.span_filter)
        if len(idx) == 0:
            return []
        centre, scale = cloud_frame(cloud.points)
        # the top_k by GQS of the sets that match the workspace signature, scoring in full and checking the
        # signature of only the sets that can reach them (the same ranking as filtering and scoring all)
        accept = signature_accept(cloud.points, idx, gripper, cfg.signature_tolerance)
        best, scores = top_gqs(cloud.points[idx], cloud.normals[idx], centre, scale, cfg.top_k, accept)
        return [
            ContactSet(points=cloud.points[idx[i]], normals=cloud.normals[idx[i]], score=float(score))
            for i, score in zip(best, scores, strict=True)
        ]
