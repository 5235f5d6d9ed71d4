"""CPU seconds per `random` generator proposal (32768 drawn tuples ranked by GQS) on a fixed synthetic cloud, per
gripper, optionally side by side with another checkout of egbench, and whether both proposed the same sets.

    python benchmarks/propose_cpu.py [--grippers barrett_bh8_280 parallel_jaw] [--repeats 5] [--baseline DIR]

Each checkout runs in a fresh interpreter; the gripper's workspace is built (or read from the cache) before the
clock starts. Printed per checkout and gripper: the mean `time.process_time` of a proposal (CPU time, which a loaded
machine distorts least) and a digest of every proposed set's points, normals and score (equal digests: the same
proposals bit for bit).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from checkouts import run_in_checkout

ROOT = Path(__file__).resolve().parents[1]

RUN = r"""
import hashlib, json, sys, time
import numpy as np
from egbench.hands.folders import gripper_by_name_or_folder
from egbench.interfaces import ObjectCloud
from egbench_random.generator import RandomContactGenerator
repeats, names = int(sys.argv[1]), sys.argv[2:]
rng = np.random.default_rng(0)
normals = rng.normal(size=(2048, 3))
normals /= np.linalg.norm(normals, axis=1, keepdims=True)
points = normals * np.array([0.04, 0.03, 0.05]) + np.array([0.0, 0.0, 0.05])  # an ellipsoid's points
cloud = ObjectCloud(points=points, normals=normals)
generator = RandomContactGenerator()
out = {}
for name in names:
    gripper = gripper_by_name_or_folder(name)
    generator.propose(cloud, gripper, np.random.default_rng(0))  # workspace and caches built
    digest, cpu = hashlib.sha256(), 0.0
    for seed in range(repeats):
        c0 = time.process_time()
        sets = generator.propose(cloud, gripper, np.random.default_rng(seed + 1))
        cpu += time.process_time() - c0
        for s in sets:
            digest.update(s.points.tobytes() + s.normals.tobytes() + np.float64(s.score).tobytes())
    out[name] = {"cpu": cpu / repeats, "digest": digest.hexdigest()[:16], "sets": len(sets)}
print(json.dumps(out))
"""


def run(checkout: Path, repeats: int, grippers: list[str]) -> dict:
    return run_in_checkout(checkout, RUN, str(repeats), *grippers)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--grippers", nargs="+", default=["barrett_bh8_280", "parallel_jaw"])
    parser.add_argument("--repeats", type=int, default=5, help="proposals timed per gripper (seeds 1, 2, ...)")
    parser.add_argument("--baseline", type=Path, help="another egbench checkout to run side by side (before)")
    args = parser.parse_args(argv)
    checkouts = {"after": ROOT} if args.baseline is None else {"before": args.baseline.resolve(), "after": ROOT}
    results = {name: run(path, args.repeats, args.grippers) for name, path in checkouts.items()}
    print(f"{'checkout':<8} {'gripper':<20} {'CPU s/propose':>13} {'sets':>5}  digest            load average")
    for name, by_gripper in results.items():
        for gripper, r in by_gripper.items():
            load = " ".join(f"{x:.2f}" for x in os.getloadavg())
            print(f"{name:<8} {gripper:<20} {r['cpu']:>13.3f} {r['sets']:>5}  {r['digest']}  {load}")
    if args.baseline is not None:
        for gripper in args.grippers:
            before, after = results["before"][gripper], results["after"][gripper]
            same = "identical" if before["digest"] == after["digest"] else "DIFFER"
            print(f"{gripper}: after/before CPU = {after['cpu'] / before['cpu']:.2f}; proposals {same}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
