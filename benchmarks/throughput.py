"""Suite throughput: trials per second of a quickstart-like suite (recordings off), per executor and worker count,
optionally side by side with another checkout of egbench (the same suite, the same seeds, one run after another).

    python benchmarks/throughput.py [--simulator mujoco] [--workers 1 2] [--executor local ray]
                                    [--objects 3] [--trials-per-object 2] [--baseline DIR]
                                    [--ik-options JSON] [--baseline-ik-options JSON] [--batched-ik]

Each run is a fresh interpreter running ``run_suite`` into an empty directory, timed from before ``run_suite`` to
its return (worker start-up included, interpreter start-up not). Printed per run: trials, successes, wall time,
trials/s; per checkout and executor the 1→W scaling efficiency (trials/s with W workers / (W × with 1)); with
``--baseline`` the after/before ratio of trials/s and whether the two checkouts stored the same outcomes (with the
number of successes of each, since an optimisation that changes outcomes must not lower the success rate), and
when the first trial began and how long the run went on after the last result (start-up and shut-down, which
weigh on a short run's scaling). The load average is printed with every figure: on a shared machine, compare
only figures of one invocation.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

import yaml
from checkouts import run_in_checkout

ROOT = Path(__file__).resolve().parents[1]

RUN = r"""
import json, sys, time
from pathlib import Path
from egbench.config.suite import load_suite
from egbench.results.runner import run_suite
from egbench.results.store import ResultStore
suite, out, workers, executor = sys.argv[1], Path(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
kwargs = {} if executor == "local" else {"executor": executor}
arrived = []  # (seconds after t0 when the driver stored a result, that trial's seconds in its phases)
t0, c0 = time.perf_counter(), time.process_time()
summary = run_suite(
    load_suite(suite), out, workers=workers, record=False,
    on_result=lambda r: arrived.append((time.perf_counter() - t0, sum(r.timings_s.values()))), **kwargs
)
wall, cpu = time.perf_counter() - t0, time.process_time() - c0
store = ResultStore(out, create=False)
rows = list(store.rows())
store.close()
key = ("simulator", "gripper", "object_set", "object_name", "trial_index")  # the same trial, whatever its options
outcomes = {"/".join(str(r[k]) for k in key): [r["success"], r["failure"], r["gqs"]] for r in rows}
phases = {}
for r in rows:
    for k, v in json.loads(r["payload_json"]).get("timings_s", {}).items():
        phases[k] = phases.get(k, 0.0) + v
first_start = min((t - p for t, p in arrived), default=0.0)  # when the first trial began, at the latest
last_end = max((t for t, _ in arrived), default=wall)
print(json.dumps({"wall": wall, "cpu": cpu, "ran": summary.ran, "ok": summary.succeeded, "errors": summary.errors,
                  "outcomes": outcomes, "phases": phases, "first_start": first_start, "last_end": last_end}))
"""


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def run_once(checkout: Path, suite: Path, out: Path, workers: int, executor: str) -> dict:
    return run_in_checkout(checkout, RUN, str(suite), str(out), str(workers), executor)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--simulator", default="mujoco")
    parser.add_argument("--grippers", nargs="+", default=["barrett_bh8_280", "parallel_jaw"])
    parser.add_argument("--objects", type=int, default=3, help="primitives (plus the pybullet_data duck)")
    parser.add_argument("--trials-per-object", type=int, default=2)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--executor", nargs="+", default=["local"], choices=["local", "ray"])
    parser.add_argument("--baseline", type=Path, help="another egbench checkout to run side by side (before)")
    mine, theirs = parser.add_mutually_exclusive_group(), parser.add_mutually_exclusive_group()
    mine.add_argument(
        "--ik-options", type=json.loads, help="this checkout's analytic IK options as JSON: '{\"batched\": false}'"
    )
    mine.add_argument(
        "--batched-ik", action="store_true", help="batched: true (the analytic IK's default since 2026-12)"
    )
    theirs.add_argument("--baseline-ik-options", type=json.loads, help="the baseline's, the same way")
    theirs.add_argument("--baseline-batched-ik", action="store_true", help="the baseline's analytic IK batched")
    args = parser.parse_args(argv)

    suite = {
        "name": "throughput",
        "seed": 0,
        "simulators": [args.simulator],
        "grippers": args.grippers,
        "generators": ["random"],
        "ik_solvers": ["analytic"],
        "object_sets": [
            {"name": "primitives", "count": args.objects},
            {"name": "pybullet_data", "include": ["duck"]},
        ],
        "trials_per_object": args.trials_per_object,
        "protocol": "efficientgrasp-v2",
    }
    options = {
        "after": {"batched": True} if args.batched_ik else args.ik_options,
        "before": {"batched": True} if args.baseline_batched_ik else args.baseline_ik_options,
    }
    for name, given in options.items():
        if given is not None:
            print(f"{name}: the analytic IK with {json.dumps(given)}")
    checkouts = {"after": ROOT} if args.baseline is None else {"before": args.baseline.resolve(), "after": ROOT}
    results: dict[tuple[str, str, int], dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        paths = {}
        for name in checkouts:
            paths[name] = Path(tmp) / f"{name}.yaml"
            ik = "analytic" if options[name] is None else {"name": "analytic", "options": options[name]}
            paths[name].write_text(yaml.safe_dump({**suite, "ik_solvers": [ik]}, sort_keys=False))
        print(
            f"suite: {args.simulator}, {', '.join(args.grippers)}, random + analytic, efficientgrasp-v2, "
            f"{args.objects} primitives + duck × {args.trials_per_object} trials, recordings off"
        )
        print(
            f"{'checkout':<8} {'executor':<8} {'workers':>7} {'trials':>6} {'ok':>4} {'wall s':>8} "
            f"{'trials/s':>9}  load average (1, 5, 15 min)"
        )
        for executor in args.executor:
            for workers in args.workers:
                for name, checkout in checkouts.items():  # before and after back to back, for each setting
                    out = Path(tmp) / f"{name}-{executor}-{workers}"
                    r = run_once(checkout, paths[name], out, workers, executor)
                    results[name, executor, workers] = r
                    rate = r["ran"] / r["wall"]
                    total = sum(r["phases"].values()) or 1.0
                    shares = ", ".join(f"{k} {v / total:.0%}" for k, v in r["phases"].items())
                    # one local worker runs the trials in the timed process: its CPU time per trial is the figure
                    # a loaded machine distorts least
                    cpu = (
                        f"; {r['cpu'] / max(1, r['ran']):.2f} CPU s/trial"
                        if workers == 1 and executor == "local"
                        else ""
                    )
                    # where a short run loses to start-up and shut-down: before the first trial began (imports,
                    # preparation, workers starting) and after the last result came in (the pool stopping)
                    edges = (
                        f"; first trial began {r['first_start']:.2f} s in, {r['wall'] - r['last_end']:.2f} s after "
                        "the last result"
                        if "first_start" in r
                        else ""
                    )
                    print(
                        f"{name:<8} {executor:<8} {workers:>7} {r['ran']:>6} {r['ok']:>4} {r['wall']:>8.1f} "
                        f"{rate:>9.2f}  {load()}  [{shares}; {total / max(1, r['ran']):.2f} s/trial in phases{cpu}"
                        f"{edges}]" + (f"  ERRORS {r['errors']}" if r["errors"] else "")
                    )
    print()
    for name in checkouts:
        for executor in args.executor:
            one = results.get((name, executor, 1))
            for workers in args.workers:
                if one is None or workers == 1:
                    continue
                many = results[name, executor, workers]
                eff = (many["ran"] / many["wall"]) / (workers * one["ran"] / one["wall"])
                print(f"scaling {name} {executor} 1→{workers} workers: {eff:.0%} efficiency")
    if args.baseline is not None:
        for (name, executor, workers), after in results.items():
            if name != "after":
                continue
            before = results["before", executor, workers]
            ratio = (after["ran"] / after["wall"]) / (before["ran"] / before["wall"])
            same = before["outcomes"] == after["outcomes"]
            print(
                f"{executor} {workers} workers: after/before trials/s = {ratio:.2f}; outcomes "
                f"{'identical' if same else 'DIFFER'} (successes before {before['ok']}, after {after['ok']})"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
