"""Running trials as Ray tasks: on an existing cluster (``--address``) or on a local Ray instance started for the
run (loopback only, no dashboard). Results come back to the driver, which is the store's one writer.

A worker process lost under a trial (a node gone, the OOM killer, kill -9) makes Ray run that trial's task once
more (``MAX_RETRIES``); the driver stores each task's one result, so a trial is never stored twice. A trial still
unfinished ``trial_timeout_s`` after it was handed to a free worker is cancelled (its worker is killed) and stored
as ``error:timeout``; a worker lost on every try gives ``error:crashed``. Both run again next time, as in the pool.
"""

from __future__ import annotations

import collections
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from egbench.errors import EgbenchError
from egbench.results.outcome import crashed_result, error_result, timeout_result
from egbench.trial.types import TrialResult, TrialSpec

MAX_RETRIES = 1  # a trial whose worker died runs once more, then is stored as error:crashed
TASK_NAME = "egbench_trial"  # worker processes running a trial show as ``ray::egbench_trial``
LOCAL_CPUS_DEFAULT = 2
INSTALL_HINT = "the ray executor needs Ray: pip install 'egbench[ray]'"


class RayUnavailableError(EgbenchError):
    """``--executor ray`` without Ray installed, or a cluster that cannot be reached."""

    exit_code = 2


def import_ray() -> Any:
    try:
        import ray
    except ImportError as exc:
        raise RayUnavailableError(INSTALL_HINT) from exc
    return ray


def start_ray(address: str | None, workers: int | None) -> bool:
    """Connect to the cluster at ``address``, or start a local instance with ``workers`` CPUs bound to loopback
    without the dashboard. Returns whether this call started (and so must stop) Ray."""
    ray = import_ray()
    if ray.is_initialized():
        return False
    quiet = {"logging_level": "WARNING", "log_to_driver": False, "configure_logging": True}
    # A local instance's workers inherit this environment (PYTHONPATH included); a cluster's nodes need egbench
    # and the suite's plugins installed (docs/scaling.md).
    try:
        if address:
            ray.init(address=address, **quiet)
        else:
            ray.init(
                num_cpus=workers or LOCAL_CPUS_DEFAULT,
                include_dashboard=False,
                _node_ip_address="127.0.0.1",
                **quiet,
            )
    except (ConnectionError, RuntimeError, ValueError) as exc:
        where = f"the Ray cluster at {address}" if address else "a local Ray instance"
        raise RayUnavailableError(f"cannot start or reach {where}: {str(exc).splitlines()[0]}") from exc
    return True


def _results(ray: Any, group: list[TrialSpec], ref: Any, timed_out: bool, timeout_s: float) -> list[TrialResult]:
    """A finished task of one plan group (``egbench.results.workers.plan_groups``) as its results."""
    try:
        results = ray.get(ref)
        return results if isinstance(results, list) else [results]
    except ray.exceptions.TaskCancelledError:
        if timed_out:
            return [timeout_result(spec, timeout_s) for spec in group]
        return [error_result(spec, RuntimeError("cancelled")) for spec in group]
    except (ray.exceptions.WorkerCrashedError, ray.exceptions.NodeDiedError, ray.exceptions.ActorDiedError):
        return [crashed_result(spec, None) for spec in group]
    except Exception as exc:  # the task could not run (an import failed on the node, an object was lost)
        return [error_result(spec, exc) for spec in group]


def run_on_ray(
    specs: Iterable[TrialSpec],
    out_dir: Path,
    record: bool,
    workers: int | None,
    timeout_s: float,
    finished: Callable[[TrialResult], None],
    address: str | None = None,
) -> None:
    """Run trials as Ray tasks, at most one per CPU of the cluster in flight (``workers`` caps it), each result
    handed to ``finished`` in the driver as it arrives. Ctrl-C cancels the tasks in flight."""
    ray = import_ray()
    started = start_ray(address, workers)
    try:
        from egbench.results.workers import plan_groups, ray_worker_run

        task = ray.remote(num_cpus=1, max_retries=MAX_RETRIES, retry_exceptions=False)(ray_worker_run).options(
            name=TASK_NAME
        )
        cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
        window = min(workers, cpus) if workers else cpus
        todo = collections.deque(plan_groups(list(specs)))  # one task per plan (a list protocol: several trials)
        in_flight: dict[Any, tuple[list[TrialSpec], float]] = {}
        try:
            while todo or in_flight:
                while todo and len(in_flight) < window:
                    group = todo.popleft()
                    jobs = [s.canonical_json() for s in group] if len(group) > 1 else group[0].canonical_json()
                    ref = task.remote(jobs, str(Path(out_dir).resolve()), record)
                    in_flight[ref] = (group, time.monotonic() + timeout_s * len(group))
                ready, _ = ray.wait(list(in_flight), num_returns=1, timeout=1.0)
                for ref in ready:
                    group, _deadline = in_flight.pop(ref)
                    for result in _results(ray, group, ref, False, timeout_s):
                        finished(result)
                now = time.monotonic()
                for ref, (group, deadline) in list(in_flight.items()):
                    if now > deadline:
                        ray.cancel(ref, force=True)  # kills the worker running it; Ray starts another
                        in_flight.pop(ref)
                        for result in _results(ray, group, ref, True, timeout_s):
                            finished(result)
        except KeyboardInterrupt:
            for ref in in_flight:
                ray.cancel(ref, force=True)
            raise
    finally:
        if started:
            ray.shutdown()
