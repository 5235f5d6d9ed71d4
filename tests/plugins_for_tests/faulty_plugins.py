"""Plugins that break their interface on purpose, one way per ``fault`` option: the real ``random`` generator and
``analytic`` solver underneath, their output spoiled as a buggy third-party plugin would spoil it."""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import time
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict

from egbench.interfaces import ContactSet
from egbench_analytic.solver import AnalyticIKSolver
from egbench_random.generator import RandomContactGenerator

GeneratorFault = Literal[
    "none", "returns_none", "ndarray", "nan_points", "nan_normals", "one_too_few", "one_too_many", "long_normals",
    "nan_score", "lists", "sleep",
]  # fmt: skip
SolverFault = Literal["none", "nan_pose", "actuator_out_of_range", "wrong_shape", "not_a_plan", "sleep"]


class FaultyGeneratorConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    fault: GeneratorFault = "none"
    sleep_s: float = 30.0
    dump_dir: str | None = None  # write every cloud propose is given here (named by a hash of its points)


class FaultyGenerator:
    Config = FaultyGeneratorConfig

    def __init__(self, config: FaultyGeneratorConfig | None = None):
        self.config = config or FaultyGeneratorConfig()
        self.inner = RandomContactGenerator(RandomContactGenerator.Config(candidates=4096))

    def propose(self, cloud, gripper, rng):
        if self.config.dump_dir:
            digest = hashlib.sha256(cloud.points.tobytes() + cloud.normals.tobytes()).hexdigest()[:16]
            np.savez(Path(self.config.dump_dir) / f"{digest}.npz", points=cloud.points, normals=cloud.normals)
        sets = self.inner.propose(cloud, gripper, rng)
        fault = self.config.fault
        first = sets[0]
        if fault == "returns_none":
            return None
        if fault == "ndarray":
            return np.array([[s.points, s.normals] for s in sets])
        if fault == "nan_points":
            return [dataclasses.replace(first, points=np.full_like(first.points, np.nan)), *sets[1:]]
        if fault == "nan_normals":
            return [dataclasses.replace(first, normals=np.full_like(first.normals, np.nan)), *sets[1:]]
        if fault == "one_too_few":
            return [ContactSet(first.points[:-1], first.normals[:-1], first.score), *sets[1:]]
        if fault == "one_too_many":
            extra = cloud.points[:1], cloud.normals[:1]
            return [ContactSet(np.vstack([first.points, extra[0]]), np.vstack([first.normals, extra[1]]), 1.0)]
        if fault == "long_normals":
            return [dataclasses.replace(first, normals=first.normals * 2), *sets[1:]]
        if fault == "nan_score":
            return [dataclasses.replace(first, score=float("nan")), *sets[1:]]
        if fault == "lists":  # allowed: lists where arrays are documented
            return [ContactSet(s.points.tolist(), s.normals.tolist(), np.float32(s.score)) for s in sets]
        if fault == "sleep":
            # a plugin that swallows every Exception still cannot keep the trial waiting
            with contextlib.suppress(Exception):
                time.sleep(self.config.sleep_s)
        return sets


class FaultySolverConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    fault: SolverFault = "none"
    sleep_s: float = 30.0


class FaultySolver:
    Config = FaultySolverConfig

    def __init__(self, config: FaultySolverConfig | None = None):
        self.config = config or FaultySolverConfig()
        self.inner = AnalyticIKSolver()

    def solve(self, gripper, contacts, cloud):
        plan = self.inner.solve(gripper, contacts, cloud)
        fault = self.config.fault
        if fault == "nan_pose":
            T = plan.T_palm_world.copy()
            T[0, 3] = np.nan
            return dataclasses.replace(plan, T_palm_world=T)
        if fault == "actuator_out_of_range":
            return dataclasses.replace(plan, actuators=gripper.actuator_ranges[:, 1] + 1.0)
        if fault == "wrong_shape":
            return dataclasses.replace(plan, targets_world=plan.targets_world[:-1])
        if fault == "not_a_plan":
            return {"T_palm_world": plan.T_palm_world}
        if fault == "sleep":
            time.sleep(self.config.sleep_s)
        return plan
