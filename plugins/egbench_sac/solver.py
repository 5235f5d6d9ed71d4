"""``sac`` IK solver: the core's wrist planner (``egbench.grasp.planning``) for the wrist, a trained SAC policy for
the actuators.

The policy never sees the kinematic model; the model only reports the per-finger residual of its answer (as for
``analytic``), and a plan past ``tolerance`` is marked unreachable.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydantic import Field

from egbench.geometry import apply, invert
from egbench.grasp.planning import PlanSettings, WristPlanner
from egbench.hands.gripper import Gripper
from egbench.interfaces import ContactSet, GraspPlan, ObjectCloud


class SacConfig(PlanSettings):
    policy: str | None = Field(None, description="policy file (default: the one shipped for the gripper)")
    policy_steps: int = Field(3, ge=1, description="closed-loop policy steps from the open hand")
    threads: int = Field(1, ge=1, description="torch threads for the policy")


class SacIKSolver:
    Config = SacConfig
    requires = ("torch", "torchrl")  # imported when a policy is first loaded

    def __init__(self, config: SacConfig | None = None):
        self.config = config or SacConfig()
        self.planner = WristPlanner(self.config)
        self._policies: dict[str, object] = {}

    def policy_for(self, gripper: Gripper):
        from egbench_sac.policy import Policy, shipped_policy_path

        path = Path(self.config.policy) if self.config.policy else shipped_policy_path(gripper.name)
        key = f"{path}:{gripper.content_hash}"
        if key not in self._policies:
            import torch

            torch.set_num_threads(self.config.threads)
            policy = Policy.load(path, gripper)
            if policy.metadata.get("arm"):
                from egbench.errors import ConfigError

                raise ConfigError(
                    f"{path} commands the last joint of {policy.metadata['arm']} too: the sac solver plans the wrist "
                    "itself and takes a floating-hand policy (egbench train ik without --arm)"
                )
            self._policies[key] = policy
        return self._policies[key]

    def solve_actuators(self, gripper: Gripper, targets_palm: np.ndarray) -> np.ndarray:
        """Actuator values for palm-frame targets (N, 3) → (A,)."""
        policy = self.policy_for(gripper)
        return policy.actuators_for(gripper, np.asarray(targets_palm)[None], self.config.policy_steps)[0]

    def solve(self, gripper: Gripper, contacts: ContactSet, cloud: ObjectCloud) -> GraspPlan:
        self.policy_for(gripper)  # a missing or stale policy fails before any work

        def actuate(target, outward, n_world, row, T0):
            return T0, self.solve_actuators(gripper, apply(invert(T0), target))

        return self.planner.plan(gripper, contacts, cloud, actuate)
