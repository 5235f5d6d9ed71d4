"""Where the backends disagree, and why: one plan executed by every backend.

A suite's paired trials (`egbench compare`) differ between backends for two reasons at once: each backend settles
the dropped object a little differently and renders a slightly different cloud, so the generator and the IK choose
a different grasp; and the same grasp, executed, behaves differently. This script separates the two. For each
quickstart trial it

1. drops and settles the object in every backend from the trial's seed and reports how far the rest poses are
   apart (mm, degrees, against MuJoCo's);
2. plans once, in MuJoCo (observe → propose → IK, the protocol's own functions);
3. executes that one plan in every backend, moved with the object into each backend's settled frame, and judges it.

Run: python benchmarks/backend_agreement.py [--trials N] [--gripper NAME] [--protocol PRESET] [--suite SUITE]
(``--suite``: another suite's trials instead of the quickstart's, e.g. one on the YCB objects; it must list MuJoCo,
which plans, and the backends to compare.) Prints the rest-pose differences, the success of the shared plans per
backend, the share of plans on which two backends agree, and the failure reasons.
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import itertools
import os
import sys
from pathlib import Path

import numpy as np

if not os.environ.get("MUJOCO_GL") and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

from egbench.config.presets import ProtocolSettings, resolve_protocol
from egbench.config.seeding import derive_seed
from egbench.config.suite import expand, load_suite
from egbench.geometry import apply, invert
from egbench.registry import Registry
from egbench.results.workers import WorkerContext
from egbench.trial.execute import execute
from egbench.trial.judge import judge
from egbench.trial.observe import settle, settle_and_observe
from egbench.trial.placement import random_object_pose
from egbench.trial.plan import plan_grasp
from egbench.trial.trace import Trace

REPO = Path(__file__).resolve().parents[1]


def settled(scene, asset, spec, settings) -> None:
    """The trial's settling without its observation (settle_and_observe's first half)."""
    scene.load_object(asset.with_protocol_mass(settings.object_mass))
    scene.place_object(random_object_pose(asset, settings, np.random.default_rng(spec.seed)))
    settle(scene, settings)


def trial_key(spec) -> tuple:
    return spec.gripper, spec.arm, spec.object_set, spec.object_name, spec.trial_index


def moved(plan, T_b_from_a):
    """The plan carried along with the object from one backend's settled pose to another's."""
    return dataclasses.replace(
        plan,
        T_palm_world=T_b_from_a @ plan.T_palm_world,
        targets_world=apply(T_b_from_a, plan.targets_world),
        predicted_tips_world=apply(T_b_from_a, plan.predicted_tips_world),
        approach_world=T_b_from_a[:3, :3] @ plan.approach_world,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=20, help="the suite's trials per gripper")
    parser.add_argument("--gripper", action="append", help="the suite's gripper (repeatable; default: all)")
    parser.add_argument("--match", default="", help="only trials whose id contains this")
    parser.add_argument("--protocol", help="run the trials under this preset instead of the quickstart's")
    parser.add_argument("--suite", type=Path, default=REPO / "suites" / "quickstart.yaml", help="whose trials to run")
    args = parser.parse_args()

    registry = Registry.default()
    specs = expand(load_suite(args.suite), registry)
    if "mujoco" not in {s.simulator for s in specs}:
        sys.exit(f"{args.suite}: lists no mujoco trials (MuJoCo plans every trial here)")
    simulators = sorted({s.simulator for s in specs}, key=lambda name: (name != "mujoco", name))
    grippers = args.gripper or sorted({s.gripper for s in specs})
    same_trial = {(*trial_key(s), s.simulator): s for s in specs}
    worker = WorkerContext(registry)
    offsets, outcomes = [], collections.defaultdict(dict)
    failures = {sim: collections.Counter() for sim in simulators}
    for gripper_name in grippers:
        trials = sorted((s for s in specs if s.simulator == "mujoco" and s.gripper == gripper_name), key=str)
        for spec in [s for s in trials if args.match in s.trial_id][: args.trials]:
            settings = (
                resolve_protocol(args.protocol) if args.protocol else ProtocolSettings.model_validate(spec.protocol)
            )
            gripper = worker.gripper(spec)
            asset = worker.asset(spec)
            scenes = {sim: worker.scene(same_trial[(*trial_key(spec), sim)], gripper) for sim in simulators}
            poses = {}
            for sim, scene in scenes.items():
                settled(scene, asset, spec, settings)
                poses[sim] = scene.object_pose()
            for sim in simulators[1:]:
                dR = poses[sim][:3, :3] @ poses["mujoco"][:3, :3].T
                angle = np.degrees(np.arccos(np.clip((np.trace(dR) - 1) / 2, -1, 1)))
                offsets.append((sim, np.linalg.norm(poses[sim][:3, 3] - poses["mujoco"][:3, 3]) * 1000, angle))
            cloud, _ = settle_and_observe(scenes["mujoco"], asset, settings, spec.seed)
            generator = worker.plugin("contact_generators", spec.generator, spec.plugin_options["generator"])
            ik = worker.plugin("ik_solvers", spec.ik_solver, spec.plugin_options["ik_solver"])
            plugin_rng = np.random.default_rng(derive_seed(spec.seed, spec.gripper, spec.generator, spec.ik_solver))
            sets = generator.propose(cloud, gripper, plugin_rng)
            if not sets:
                continue
            _, plan, _ = plan_grasp(sets, gripper, ik, cloud, settings)
            if not plan.reachable:
                continue
            T_mujoco = poses["mujoco"]
            reasons = {}
            for sim, scene in scenes.items():
                settled(scene, asset, spec, settings)
                T_b_from_a = scene.object_pose() @ invert(T_mujoco)
                outcome = execute(scene, gripper, asset, moved(plan, T_b_from_a), settings, Trace(scene, asset, None))
                failure = judge(outcome, gripper, settings)
                outcomes[spec.trial_id][sim] = failure is None
                failures[sim][failure or "success"] += 1
                reasons[sim] = failure or "ok"
            print(f"{spec.trial_id}: " + " ".join(f"{s}={reasons[s]}" for s in simulators), flush=True)
    worker.close()

    print("\nrest pose after settling, against MuJoCo's (same seed, same drop):")
    for sim in simulators[1:]:
        d = np.array([(mm, deg) for s, mm, deg in offsets if s == sim])
        print(
            f"  {sim:9s} position median {np.median(d[:, 0]):6.2f} mm, 90th pct {np.percentile(d[:, 0], 90):6.2f} mm;"
            f" rotation median {np.median(d[:, 1]):5.2f}°, 90th pct {np.percentile(d[:, 1], 90):5.2f}°"
        )
    n = len(outcomes)
    print(f"\none MuJoCo plan per trial, executed by every backend ({n} reachable plans):")
    for sim in simulators:
        wins = sum(o[sim] for o in outcomes.values())
        reasons = ", ".join(f"{k} {v}" for k, v in sorted(failures[sim].items()) if k != "success")
        print(f"  {sim:9s} success {wins}/{n} ({100 * wins / max(n, 1):.0f}%)   {reasons}")
    for a, b in itertools.combinations(simulators, 2):
        same = sum(o[a] == o[b] for o in outcomes.values())
        print(f"  same outcome {a} / {b}: {same}/{n} ({100 * same / max(n, 1):.0f}%)")


if __name__ == "__main__":
    sys.exit(main())
