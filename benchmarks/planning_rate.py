"""Planning rate: contact sets planned per second (the analytic IK: alignment, refinement, judging), one process,
one BLAS thread, for the analytic IK's refinements and finger assignments side by side.

    python benchmarks/planning_rate.py [--grippers barrett_bh8_280 parallel_jaw four_finger] [--views 4] [--sets 16]
                                       [--modes scipy batched matching batched+matching]

Modes: ``batched`` (``batched: true``, the default since December 2026); ``scipy`` (``batched: false``, one scipy
solve per candidate, the default before); ``matching`` (``assignment: matching``, the finger assignment in O(N³)
instead of N!, with scipy's refinement); ``batched+matching``; ``default`` (the IK's defaults, whatever they are
in the checkout). The sets are the random generator's best ``--sets`` on ``--views``
quickstart observations in MuJoCo (every fourth trial of the quickstart's MuJoCo trials, with the gripper
swapped in), as a trial's IK gets them. Printed per gripper and mode: sets/s, how many
plans are reachable, the median of each plan's largest per-finger residual, and the load average.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

import numpy as np

from egbench.config.presets import ProtocolSettings
from egbench.config.suite import expand, load_suite
from egbench.registry import Registry
from egbench.results.workers import WorkerContext
from egbench.trial.observe import settle_and_observe

SUITE = Path(__file__).resolve().parents[1] / "suites" / "quickstart.yaml"
MODES = {
    "default": {},
    "scipy": {"batched": False},
    "batched": {"batched": True},
    "matching": {"batched": False, "assignment": "matching"},
    "batched+matching": {"batched": True, "assignment": "matching"},
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--grippers", nargs="+", default=["barrett_bh8_280", "parallel_jaw"])
    parser.add_argument("--views", type=int, default=4)
    parser.add_argument("--sets", type=int, default=16)
    parser.add_argument("--modes", nargs="+", default=["scipy", "batched"], choices=list(MODES))
    args = parser.parse_args(argv)
    registry = Registry.default()
    ctx = WorkerContext(registry)
    specs = [s for s in expand(load_suite(SUITE), registry) if s.simulator == "mujoco"]
    views = [s for s in specs if s.gripper == specs[0].gripper][::4][: args.views]
    for name in args.grippers:
        registry.check_name("grippers", name)
        mine = [dataclasses.replace(s, gripper=name) for s in views]
        observed = []
        for spec in mine:
            gripper, asset = ctx.gripper(spec), ctx.asset(spec)
            settings = ProtocolSettings.model_validate(spec.protocol)
            cloud, _ = settle_and_observe(ctx.scene(spec, gripper), asset, settings, spec.seed, {})
            sets = ctx.plugin("contact_generators", "random", {}).propose(cloud, gripper, np.random.default_rng(0))
            observed.append((gripper, cloud, sets[: args.sets]))
        for mode in args.modes:
            ik = ctx.plugin("ik_solvers", "analytic", MODES[mode])
            gripper, cloud, sets = observed[0]
            list(ik.solve_many(gripper, sets[:2], cloud))  # warm-up: workspace index, caches
            n, elapsed, reachable, residual = 0, 0.0, 0, []
            for gripper, cloud, sets in observed:
                t0 = time.perf_counter()
                plans = list(ik.solve_many(gripper, sets, cloud))
                elapsed += time.perf_counter() - t0
                n += len(plans)
                reachable += sum(p.reachable for p in plans)
                residual += [1000 * float(p.residual_per_finger.max()) for p in plans]
            print(
                f"{name:<16} {mode:<16} {n:>4} sets  {n / elapsed:7.1f} sets/s  "
                f"reachable {reachable:>3}  median largest residual {np.median(residual):5.2f} mm  "
                f"load {' '.join(f'{x:.2f}' for x in os.getloadavg())}"
            )
    ctx.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
