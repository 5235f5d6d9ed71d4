"""The single writer's throughput: trial results stored per second by ``ResultStore.add`` (one SQLite transaction
per trial, WAL, synchronous=FULL: each result is on disk before the next), the ceiling on trials/s of a run of any
size, since every executor stores through the driver's one store.

    python benchmarks/store_rate.py [--results 2000] [--out DIR]

The results are copies of one real-sized result (a trial spec of the quickstart, a payload with details) with
distinct trial ids. ``--out`` names where the store goes (default a temporary directory: its disk is what counts).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import tempfile
import time
from pathlib import Path

from egbench.config.suite import expand, load_suite
from egbench.registry import Registry
from egbench.results.outcome import trial_result
from egbench.results.store import ResultStore

SUITE = Path(__file__).resolve().parents[1] / "suites" / "quickstart.yaml"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--results", type=int, default=2000)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    spec = expand(load_suite(SUITE), Registry.default())[0]
    details = {"ik_residual_mm": 3.2, "residual_per_finger_mm": [1.0, 2.0, 3.0], "actuators": [0.1] * 4}
    base = trial_result(spec, {"gqs": 0.7, "ik_error_mm": 4.0, **details}, None, {"timestep": 0.002}, None)
    with tempfile.TemporaryDirectory(dir=args.out) as tmp:
        store = ResultStore(Path(tmp))
        t0 = time.perf_counter()
        for i in range(args.results):
            store.add(dataclasses.replace(base, trial_id=f"{i:016x}"))
        elapsed = time.perf_counter() - t0
        store.close()
    print(
        f"{args.results} results stored in {elapsed:.2f} s: {args.results / elapsed:.0f} results/s "
        f"(one transaction each); load {' '.join(f'{x:.2f}' for x in os.getloadavg())}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
