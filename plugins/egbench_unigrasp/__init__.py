"""UniGrasp contact generator (the paper's baseline): the EfficientGrasp PSSN conditioned on a gripper feature made
from point clouds of the gripper's links at its operation modes instead of its fingertip workspace."""
