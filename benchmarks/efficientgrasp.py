"""EfficientGrasp at inference: time and peak memory per ``propose`` on CPU, and the GQS of the first proposed set
beside the ``random`` generator's (which ranks 32768 random tuples by GQS itself) and a uniformly random tuple;
optionally side by side with another checkout of egbench, and whether both proposed the same sets.

    python benchmarks/efficientgrasp.py --data DIR [--checkpoint model.pt] [--split test] [--cloud observed|label]
        [--grippers NAME ...] [--repeats 1] [--config KEY=VALUE ...] [--baseline CHECKOUT]

Every view of the split (positives or not), GQS in the object's true frame as trials report it (the shard's
``object_centre``/``object_scale``). One torch thread, each checkout in a fresh interpreter. Per gripper: the mean
and median wall-clock ms of a ``propose`` (after one untimed ``propose`` of the same view, which builds the gripper
feature), its mean CPU ms (``time.process_time``, which a loaded machine distorts least), and a digest of every
proposal (each set's points, normals and score, and the stage-1 point scores: equal digests, the same proposals bit
for bit); the share of the returned sets that are the network's own (its last stage's beam, not random candidates
it let through: with ``rank: gqs`` the candidates outnumber the beam a thousandfold); per checkout the peak RSS of
its interpreter. ``--config`` overrides a field of the generator's config in
every checkout (``candidates=4096``), to measure a non-default setting. Run on demand, never in CI.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np
from checkouts import run_in_checkout

ROOT = Path(__file__).resolve().parents[1]

RUN = r"""
import hashlib, json, resource, sys, time
from pathlib import Path
import numpy as np
import torch
from egbench.dataset.shards import read_index, read_shard
from egbench.grasp.candidates import candidate_tuples
from egbench.grasp.metrics import gqs
from egbench.hands.folders import gripper_by_name_or_folder
from egbench.interfaces import ObjectCloud
from egbench_efficientgrasp.generator import EfficientGraspConfig, EfficientGraspContactGenerator, finite_beam
from egbench_random.generator import RandomContactGenerator

args = json.loads(sys.argv[1])
torch.set_num_threads(1)
data = Path(args["data"])
eg = EfficientGraspContactGenerator(EfficientGraspConfig(checkpoint=args["checkpoint"], **args["config"]))
rand = RandomContactGenerator()
rss_start = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
rows = {}
for entry in read_index(data):
    if entry["split"] != args["split"] or (args["grippers"] and entry["gripper"] not in args["grippers"]):
        continue
    arrays, _ = read_shard(data / entry["shard"])
    key = ("points", "normals") if args["cloud"] == "observed" else ("label_points", "label_normals")
    if key[0] not in arrays or len(arrays[key[0]]) < 8:
        continue
    gripper = gripper_by_name_or_folder(entry["gripper"])
    cloud = ObjectCloud(arrays[key[0]].astype(float), arrays[key[1]].astype(float))
    centre, scale = arrays["object_centre"], float(arrays["object_scale"])
    row = rows.setdefault(gripper.name, {"eg": [], "random": [], "uniform": [], "eg_ms": [], "eg_cpu_ms": [],
                                         "random_ms": [], "beam": [], "digest": hashlib.sha256()})
    eg.propose(cloud, gripper, np.random.default_rng(0))  # the gripper feature, once
    for _ in range(args["repeats"]):
        start, cpu = time.perf_counter(), time.process_time()
        sets = eg.propose(cloud, gripper, np.random.default_rng(0))
        row["eg_ms"].append(1e3 * (time.perf_counter() - start))
        row["eg_cpu_ms"].append(1e3 * (time.process_time() - cpu))
    digest = row["digest"]
    digest.update(np.asarray(sets.point_scores.scores, float).tobytes() if sets.point_scores else b"")
    for s in sets:
        digest.update(s.points.tobytes() + s.normals.tobytes() + np.float64(s.score).tobytes())
    # which returned sets are the network's own (its last stage's beam) rather than random candidates it let pass
    completed = eg.input_cloud(cloud)
    beam = finite_beam(eg.scores(completed, gripper))[0]
    members = lambda points: tuple(sorted(map(tuple, np.round(points, 9))))
    own = {members(completed.points[b]) for b in beam}
    row["beam"].append(sum(members(s.points) in own for s in sets) / max(len(sets), 1))
    start = time.perf_counter()
    baseline = rand.propose(cloud, gripper, np.random.default_rng(0))
    row["random_ms"].append(1e3 * (time.perf_counter() - start))
    uniform = candidate_tuples(cloud.points, gripper, np.random.default_rng(0), 64, 0.01, True, None)
    for name, points, normals in (
        ("eg", sets[0].points if sets else None, sets[0].normals if sets else None),
        ("random", baseline[0].points if baseline else None, baseline[0].normals if baseline else None),
        ("uniform", cloud.points[uniform[0]] if len(uniform) else None,
         cloud.normals[uniform[0]] if len(uniform) else None),
    ):
        row[name].append(float(gqs(points[None], normals[None], centre, scale)[0]) if points is not None else 0.0)
for row in rows.values():
    row["digest"] = row["digest"].hexdigest()[:16]
rss_end = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"rows": rows, "peak_rss_mb": rss_end / 1024, "rss_growth_mb": (rss_end - rss_start) / 1024}))
"""


def run(checkout: Path, args: argparse.Namespace, config: dict[str, object]) -> dict:
    options = {
        "data": str(args.data.resolve()),
        "checkpoint": args.checkpoint,
        "split": args.split,
        "cloud": args.cloud,
        "grippers": args.grippers,
        "repeats": args.repeats,
        "config": config,
    }
    return run_in_checkout(checkout, RUN, json.dumps(options))


def parse_config(pairs: list[str]) -> dict[str, object]:
    """``KEY=VALUE`` pairs → config overrides, each value read as JSON where it parses (numbers, booleans)."""
    config: dict[str, object] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep:
            sys.exit(f"--config {pair!r}: expected KEY=VALUE")
        try:
            config[key] = json.loads(value)
        except json.JSONDecodeError:
            config[key] = value
    return config


def print_table(name: str, result: dict) -> None:
    print(
        f"{name}: peak RSS {result['peak_rss_mb']:.0f} MB "
        f"(peak RSS growth {result['rss_growth_mb']:.0f} MB over the run); load average "
        + " ".join(f"{x:.2f}" for x in os.getloadavg())
    )
    print(
        "| gripper | views | GQS top-1 efficientgrasp | > 0.75 | random (ranked by GQS) | > 0.75 | uniform tuple "
        "| > 0.75 | efficientgrasp ms mean | median | CPU ms mean | random ms | sets from the network's beam | digest |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for gripper, r in sorted(result["rows"].items()):
        cells = []
        for k in ("eg", "random", "uniform"):
            v = np.array(r[k])
            cells += [f"{v.mean():.3f}", f"{100 * (v > 0.75).mean():.0f} %"]
        print(
            f"| {gripper} | {len(r['eg'])} | "
            + " | ".join(cells)
            + f" | {np.mean(r['eg_ms']):.0f} | {np.median(r['eg_ms']):.0f} | {np.mean(r['eg_cpu_ms']):.0f}"
            + f" | {np.median(r['random_ms']):.0f} | {100 * np.mean(r['beam']):.1f} % | {r['digest']} |"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--checkpoint", default=None)
    parser.add_argument("--split", default="test")
    parser.add_argument("--cloud", choices=["observed", "label"], default="observed")
    parser.add_argument("--grippers", nargs="*", default=None)
    parser.add_argument("--repeats", type=int, default=1, help="timed proposals per view (the same rng seed)")
    parser.add_argument("--config", nargs="*", default=[], metavar="KEY=VALUE", help="generator config overrides")
    parser.add_argument("--baseline", type=Path, help="another egbench checkout to run side by side (before)")
    args = parser.parse_args(argv)
    config = parse_config(args.config)
    checkouts = {"after": ROOT} if args.baseline is None else {"before": args.baseline.resolve(), "after": ROOT}
    results = {name: run(path, args, config) for name, path in checkouts.items()}
    print(f"cloud: {args.cloud}; split {args.split}; config overrides {config or 'none'}")
    for name, result in results.items():
        print_table(name, result)
    if args.baseline is not None:
        before, after = results["before"]["rows"], results["after"]["rows"]
        for gripper in sorted(after):
            b, a = before[gripper], after[gripper]
            same = "identical" if b["digest"] == a["digest"] else "DIFFER"
            print(
                f"{gripper}: after/before mean ms = {np.mean(a['eg_ms']) / np.mean(b['eg_ms']):.2f}, CPU ms = "
                f"{np.mean(a['eg_cpu_ms']) / np.mean(b['eg_cpu_ms']):.2f}; proposals {same}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
