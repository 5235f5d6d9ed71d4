"""Random N-tuples on the observed cloud, kept when the gripper's fingertips can span them, ranked by GQS."""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from egbench.gripper import Gripper
from egbench.metrics import cloud_frame, gqs
from egbench.types import ContactSet, ObjectCloud
from egbench.workspace import workspace_index


class RandomConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    candidates: int = Field(32768, ge=1, description="random N-tuples drawn per observation")
    top_k: int = Field(20, ge=1, description="how many ranked sets are returned")
    min_separation: float = Field(0.01, ge=0, description="smallest distance between two contacts (m)")
    span_filter: bool = Field(True, description="drop tuples wider than the gripper's fingertip workspace")
    signature_tolerance: float | None = Field(
        0.01, gt=0, description="drop tuples whose pairwise distances match no workspace row this closely (m)"
    )


class RandomContactGenerator:
    Config = RandomConfig

    def __init__(self, config: RandomConfig | None = None):
        self.config = config or RandomConfig()

    def propose(self, cloud: ObjectCloud, gripper: Gripper, rng: np.random.Generator) -> list[ContactSet]:
        cfg = self.config
        n = gripper.n_fingers
        idx = rng.integers(len(cloud.points), size=(cfg.candidates, n))
        p = cloud.points[idx]
        pairwise = np.linalg.norm(p[:, :, None] - p[:, None, :], axis=-1)
        off_diagonal = ~np.eye(n, dtype=bool)
        keep = (pairwise[:, off_diagonal] >= cfg.min_separation).all(axis=1)
        if cfg.span_filter:
            keep &= pairwise.max(axis=(1, 2)) <= gripper_span(gripper)
        idx = idx[keep]
        if cfg.signature_tolerance is not None and len(idx):
            idx = idx[workspace_index(gripper).signature_distance(cloud.points[idx]) <= cfg.signature_tolerance]
        if len(idx) == 0:
            return []
        centre, scale = cloud_frame(cloud.points)
        scores = gqs(cloud.points[idx], cloud.normals[idx], centre, scale)
        best = np.argsort(-scores, kind="stable")[: cfg.top_k]
        return [
            ContactSet(points=cloud.points[idx[i]], normals=cloud.normals[idx[i]], score=float(scores[i])) for i in best
        ]


def gripper_span(gripper: Gripper) -> float:
    """Largest distance between two fingertips anywhere in the workspace."""
    tips = workspace_index(gripper).tips_palm
    d = np.linalg.norm(tips[:, :, None] - tips[:, None, :], axis=-1)
    return float(d.max())
