"""``rigid_example``: an IK solver that does no optimisation of its own.

The core's wrist planner (``egbench.grasp.planning.WristPlanner``) finds the fingertip-workspace rows whose
pairwise distances match the contacts, for every assignment of contacts to fingers, and aligns each rigidly to the
contacts (Kabsch, palm facing the contact plane). This solver keeps each aligned row as it is: the wrist pose of the
alignment and the row's own actuator values. The planner ranks the candidates and marks the best reachable when
its largest per-finger residual is within ``tolerance`` and the hand clears the object and the table.

It is the shortest working solver: ``actuate`` is where a real one refines (``analytic``) or asks a policy (``sac``).
"""

from __future__ import annotations

import numpy as np

from egbench import ContactSet, GraspPlan, Gripper, ObjectCloud
from egbench.grasp.planning import PlanSettings, WristPlanner
from egbench.hands.workspace import workspace_index


class RigidConfig(PlanSettings):
    """The planner's settings (``workspace_rows``, ``neighbours``, ``tolerance``, clearances); nothing else."""


class RigidIKSolver:
    Config = RigidConfig

    def __init__(self, config: RigidConfig | None = None):
        self.config = config or RigidConfig()
        self.planner = WristPlanner(self.config)

    def solve(self, gripper: Gripper, contacts: ContactSet, cloud: ObjectCloud) -> GraspPlan:
        rows = workspace_index(gripper, self.config.workspace_rows).actuators  # (L, A), the workspace's samples

        def actuate(target, outward, n_world, row: int, T_palm_world: np.ndarray):
            # target (N, 3): the contacts in this candidate's finger order; T_palm_world: the rigid alignment.
            return T_palm_world, rows[row]

        return self.planner.plan(gripper, contacts, cloud, actuate)
