"""``noisy_mujoco_example``: MuJoCo with a noisy depth camera.

A simulator plugin built on an existing backend: the scene is egbench's MuJoCo scene (physics, rendering, contacts
unchanged) whose depth camera adds Gaussian noise of ``depth_noise_m`` along each viewing ray, as a real depth
sensor does. The noise is drawn from a seed made of the clean points themselves, so the same view gives the same
noisy cloud in any order of trials (egbench's order-independence rule), and ``info()`` names this backend and its
noise so every stored trial says what it ran on.
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np
from pydantic import Field

from egbench import Gripper
from egbench.hands.arm import Arm
from egbench_mujoco.simulator import MujocoConfig, MujocoScene


class NoisyMujocoConfig(MujocoConfig):
    depth_noise_m: float = Field(0.001, ge=0, le=0.05, description="standard deviation of depth noise along a ray (m)")


class NoisyMujocoScene(MujocoScene):
    backend = "noisy_mujoco_example"  # what info()["backend"] reports: the entry-point name

    def __init__(self, gripper: Gripper, camera: dict[str, Any], config: NoisyMujocoConfig, arm: Arm | None = None):
        super().__init__(gripper, camera, config, arm)
        self.depth_noise_m = config.depth_noise_m

    def observe_points(self) -> tuple[np.ndarray, np.ndarray]:
        points, eye = super().observe_points()
        if len(points) == 0 or self.depth_noise_m == 0:
            return points, eye
        seed = int.from_bytes(hashlib.sha256(np.ascontiguousarray(points).tobytes()).digest()[:8], "little")
        rays = points - eye
        rays /= np.linalg.norm(rays, axis=1, keepdims=True)
        noise = np.random.default_rng(seed).normal(0.0, self.depth_noise_m, size=(len(points), 1))
        return points + noise * rays, eye

    def _engine_info(self) -> dict[str, Any]:
        return {**super()._engine_info(), "depth_noise_m": self.depth_noise_m}


class NoisyMujocoSimulator:
    Config = NoisyMujocoConfig

    def __init__(self, config: NoisyMujocoConfig | None = None):
        self.config = config or NoisyMujocoConfig()

    def make_scene(self, gripper: Gripper, camera: dict[str, Any], arm: Arm | None = None) -> NoisyMujocoScene:
        return NoisyMujocoScene(gripper, camera, self.config, arm)
