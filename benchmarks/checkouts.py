"""Running a benchmark's measuring code in another checkout of egbench (a baseline), in a fresh interpreter."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path


def run_in_checkout(checkout: Path, code: str, *args: str) -> dict:
    """Run ``code`` (a script that prints one JSON object as its last line) with ``checkout``'s egbench and plugins
    first on the path and one BLAS thread; return that object, or exit naming the checkout and its stderr."""
    env = {**os.environ, "PYTHONPATH": f"{checkout}{os.pathsep}{checkout / 'plugins'}", "OMP_NUM_THREADS": "1"}
    proc = subprocess.run([sys.executable, "-c", code, *args], env=env, capture_output=True, text=True, cwd=checkout)
    if proc.returncode != 0:
        sys.exit(f"{checkout}: run failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])
