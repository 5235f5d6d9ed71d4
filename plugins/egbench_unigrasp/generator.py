"""The ``unigrasp`` contact generator: the EfficientGrasp PSSN (same backbone, heads and inference) conditioned on
UniGrasp's gripper feature (``egbench_unigrasp.feature``), from its own shipped checkpoint.

A closed-loop gripper (RUTH) cannot be represented: ``propose`` raises ``UnsupportedGripperError``, which the trial
protocol records as the failure ``unsupported_gripper`` (reports show "failed (0)"). Never a substitute feature.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydantic import Field

from egbench.hands.gripper import Gripper
from egbench.interfaces import ContactSet, ObjectCloud
from egbench_efficientgrasp.generator import EfficientGraspConfig, EfficientGraspContactGenerator
from egbench_unigrasp.feature import check_supported

CHECKPOINT_DIR = Path(__file__).parent / "checkpoints"
SHIPPED = "small.pt"


def shipped_model_path() -> Path:
    return CHECKPOINT_DIR / SHIPPED


class UniGraspConfig(EfficientGraspConfig):
    checkpoint: str | None = Field(None, description="model.pt to use (default: the shipped small UniGrasp model)")


class UniGraspContactGenerator(EfficientGraspContactGenerator):
    Config = UniGraspConfig

    def __init__(self, config: UniGraspConfig | None = None):
        super().__init__(config or UniGraspConfig())

    @property
    def model_path(self) -> Path:
        return Path(self.config.checkpoint) if self.config.checkpoint else shipped_model_path()

    def propose(self, cloud: ObjectCloud, gripper: Gripper, rng: np.random.Generator) -> list[ContactSet]:
        check_supported(gripper)  # before anything else: the outcome does not depend on the cloud
        return super().propose(cloud, gripper, rng)
