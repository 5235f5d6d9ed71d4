"""Running a suite: skip finished trials, run the rest in this process or a pool, store each as it finishes."""

from __future__ import annotations

import collections
import concurrent.futures as cf
import contextlib
import dataclasses
import multiprocessing
import os
import platform
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any, Generic, TypeVar

import egbench
from egbench.config.presets import resolve_protocol
from egbench.config.suite import LoadedSuite, expand
from egbench.errors import ConfigError
from egbench.registry import Registry
from egbench.results.fingerprint import Fingerprints, changes
from egbench.results.outcome import crashed_result, error_result, timeout_result
from egbench.results.report import META_CONFIGURATIONS, META_PLUGIN_FINGERPRINTS, config_hash, configuration
from egbench.results.store import ResultStore
from egbench.results.workers import WorkerContext, plan_groups, worker_init, worker_run
from egbench.trial.budget import defer_past_import, frames_now
from egbench.trial.types import TrialResult, TrialSpec

EXECUTORS = ("local", "ray")


@dataclasses.dataclass
class RunSummary:
    total: int
    skipped: int
    ran: int
    succeeded: int
    errors: int = 0
    interrupted: bool = False
    error_messages: collections.Counter = dataclasses.field(default_factory=collections.Counter)
    stale: int = 0  # finished trials run again: their plugins changed since (egbench.results.fingerprint)
    changed_plugins: collections.Counter = dataclasses.field(default_factory=collections.Counter)
    unfingerprinted: int = 0  # finished trials kept that were stored without plugin fingerprints


def provenance(registry: Registry, loaded: LoadedSuite) -> dict[str, Any]:
    return {
        "egbench_version": egbench.__version__,
        "python": platform.python_version(),
        "suite": loaded.suite.name,
        "suite_hash": loaded.hash,
        "suite_json": loaded.suite.model_dump(mode="json"),
        "plugins": [dataclasses.asdict(info) for info in registry.all_info()],
    }


def completed_or_cancelled(futures: Iterable[cf.Future]) -> Iterator[cf.Future]:
    """Futures as they finish; on Ctrl-C the pending ones are cancelled before the interrupt goes on."""
    futures = list(futures)
    try:
        yield from cf.as_completed(futures)
    except KeyboardInterrupt:
        for f in futures:
            f.cancel()
        raise


@dataclasses.dataclass
class Termination:
    """Whether a SIGTERM stopped the run (see ``sigterm_interrupts``)."""

    received: bool = False


@contextlib.contextmanager
def sigterm_interrupts() -> Iterator[Termination]:
    """Inside, SIGTERM stops a run as Ctrl-C does: finished trials stay stored, the pool is stopped. Main thread
    only (where Python runs signal handlers); the previous handler is back on exit."""
    termination = Termination()

    def interrupt(signum: int, frame: Any) -> None:
        termination.received = True
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield termination
    finally:
        signal.signal(signal.SIGTERM, previous)


class TrialTimedOut(BaseException):
    """Raised into a trial running in this process when it passes ``trial_timeout_s`` (a BaseException, so the
    trial's own ``except Exception`` does not store it as the trial's error)."""


@contextlib.contextmanager
def wall_clock_limit(seconds: float) -> Iterator[None]:
    """Inside, ``TrialTimedOut`` is raised after ``seconds`` of wall-clock time (SIGALRM; the main thread of a POSIX
    process only, elsewhere no limit). A trial inside native code is stopped when it returns to Python; one inside
    an import when the import is done, or ``IMPORT_GRACE_S`` late (``egbench.trial.budget.defer_past_import``)."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "setitimer"):
        yield
        return
    due, scope = time.monotonic() + seconds, frames_now()

    def expire(signum: int, frame: Any) -> None:
        if defer_past_import(frame, scope, due):
            return
        raise TrialTimedOut

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def run_in_process(
    specs: Iterable[TrialSpec], out_dir: Path, record: bool, timeout_s: float, registry: Registry, finished: Callable
) -> None:
    """Run trials one after another in this process, each within ``timeout_s``; a trial stopped by the limit is
    stored as ``error:timeout`` and the scenes it may have left half-stepped are rebuilt."""
    context = WorkerContext(registry)
    try:
        for group in plan_groups(list(specs)):
            try:
                with wall_clock_limit(timeout_s * len(group)):
                    results = context.run_group(group, out_dir, record)
            except TrialTimedOut:
                context.close()
                context = WorkerContext(registry)
                results = [timeout_result(spec, timeout_s) for spec in group]
            for result in results:
                finished(result)
    finally:
        context.close()


def _pool_results(group: list[TrialSpec], future: cf.Future, timeout_s: float) -> list[TrialResult]:
    """A finished pool task of one plan group as its results: the trials' own, or the error that ended them."""
    from pebble import ProcessExpired

    try:
        results = future.result()
        return results if isinstance(results, list) else [results]
    except ProcessExpired as exc:  # the worker died under this trial (segfault, OOM killer, kill -9)
        return [crashed_result(spec, exc.exitcode) for spec in group]
    except TimeoutError:  # pebble stopped the worker
        return [timeout_result(spec, timeout_s) for spec in group]
    except Exception as exc:  # the pool itself failed (a worker's initializer, a broken channel)
        return [error_result(spec, exc) for spec in group]


Task = TypeVar("Task", TrialSpec, list[TrialSpec])  # one trial, or the trials of one plan (run_group)


def scene_groups(tasks: Iterable[Task]) -> list[list[Task]]:
    """Runs of consecutive tasks that share a scene (simulator, arm, gripper, object): a worker builds it once."""
    groups: list[list[Task]] = []
    for task in tasks:
        if groups and _scene_key(groups[-1][0]) == _scene_key(task):
            groups[-1].append(task)
        else:
            groups.append([task])
    return groups


def _scene_key(task: TrialSpec | list[TrialSpec]) -> tuple:
    spec = task[0] if isinstance(task, list) else task
    return (spec.simulator, spec.arm, spec.gripper, spec.object_set, spec.object_name)


AHEAD = 2  # trials handed to each worker before it asks for more, so it never waits for the next one


class SceneDispatch(Generic[Task]):
    """Which task each of ``lanes`` workers runs next: whole scene groups (``scene_groups``) in suite order, so
    two workers never build the same scene for tasks one of them could run on it; a worker that finds no group
    left takes the last waiting task of the worker with the most waiting, so none idles while tasks wait."""

    def __init__(self, tasks: Iterable[Task], lanes: int):
        self.groups = collections.deque(scene_groups(tasks))
        self.waiting: list[collections.deque[Task]] = [collections.deque() for _ in range(lanes)]

    def next(self, lane: int) -> Task | None:
        if not self.waiting[lane]:
            if self.groups:
                self.waiting[lane].extend(self.groups.popleft())
            else:
                busiest = max(self.waiting, key=len)
                if not busiest:
                    return None
                self.waiting[lane].append(busiest.pop())
        return self.waiting[lane].popleft()


def run_in_pool(
    specs: Iterable[TrialSpec], out_dir: Path, record: bool, workers: int, timeout_s: float, finished: Callable
) -> None:
    """Run trials in ``workers`` processes that die with this one; a worker that dies or runs a trial past
    ``timeout_s`` costs that trial only (pebble replaces the worker). Ctrl-C stops the workers and goes on.

    Each worker is its own one-process pool, fed by ``SceneDispatch`` with plan groups (``plan_groups``: the
    trials that execute one plan under several protocols), each one task."""
    from pebble import ProcessPool

    tasks = plan_groups(list(specs))
    lanes = [
        ProcessPool(
            max_workers=1,
            initializer=worker_init,
            initargs=(os.getpid(),),
            context=multiprocessing.get_context("spawn"),
        )
        for _ in range(max(1, min(workers, len(tasks))))
    ]
    dispatch = SceneDispatch(tasks, len(lanes))
    running: dict[cf.Future, tuple[int, list[TrialSpec]]] = {}
    in_lane = [0] * len(lanes)

    def refill(lane: int) -> None:
        while in_lane[lane] < AHEAD and (group := dispatch.next(lane)) is not None:
            task = [s.canonical_json() for s in group] if len(group) > 1 else group[0].canonical_json()
            args = (task, str(out_dir), record)
            running[lanes[lane].schedule(worker_run, args=args, timeout=timeout_s * len(group))] = (lane, group)
            in_lane[lane] += 1

    try:
        for lane in range(len(lanes)):
            refill(lane)
        while running:
            # woken up each second: a signal that reached another thread is handled here without waiting for a trial
            done, _ = cf.wait(list(running), timeout=1.0, return_when=cf.FIRST_COMPLETED)
            for future in done:
                lane, group = running.pop(future)
                in_lane[lane] -= 1
                for result in _pool_results(group, future, timeout_s):
                    finished(result)
                refill(lane)
    finally:
        for pool in lanes:
            pool.stop()
        for pool in lanes:
            pool.join()


def finished_and_stale(
    store: ResultStore, specs: list[TrialSpec], fingerprints: Fingerprints
) -> tuple[set[str], dict[str, Any]]:
    """The finished trials that stay finished, and what made the others stale: a finished trial whose stored
    plugin fingerprints differ from the installed plugins' runs again. Rows stored without fingerprints are kept."""
    stored = store.finished_plugins()
    done: set[str] = set()
    changed: collections.Counter = collections.Counter()
    stale = unfingerprinted = 0
    for spec in specs:
        if spec.trial_id not in stored:
            continue
        old = stored[spec.trial_id]
        if old is None:
            unfingerprinted += 1
            done.add(spec.trial_id)
            continue
        differences = changes(old, fingerprints.of(spec))
        if differences:
            stale += 1
            changed.update(differences)
        else:
            done.add(spec.trial_id)
    return done, {"stale": stale, "changed_plugins": changed, "unfingerprinted": unfingerprinted}


def stale_notes(stale: dict[str, Any]) -> list[str]:
    lines = []
    if stale["stale"]:
        lines.append(f"{stale['stale']} finished trials run again: their plugins changed since they were stored")
        lines += [f"  {change} ({n} trials)" for change, n in sorted(stale["changed_plugins"].items())]
    if stale["unfingerprinted"]:
        lines.append(
            f"{stale['unfingerprinted']} finished trials were stored without plugin fingerprints (an older egbench) "
            "and are kept as they are; `egbench run --fresh` runs everything again"
        )
    return lines


def run_suite(
    loaded: LoadedSuite,
    out_dir: Path,
    registry: Registry | None = None,
    workers: int | None = None,
    record: bool = True,
    on_result: Callable[[TrialResult], None] | None = None,
    on_start: Callable[[int, int], None] | None = None,
    limit: int | None = None,
    executor: str = "local",
    address: str | None = None,
    on_note: Callable[[str], None] | None = None,
) -> RunSummary:
    """Run every unfinished trial of a suite into ``out_dir``; finished trials are never run twice.

    ``executor``: ``local`` (this process for one worker, else a process pool) or ``ray`` (Ray tasks on the
    cluster at ``address``, or on a local instance with ``workers`` CPUs). Either way this process is the one writer
    of the store."""
    if executor not in EXECUTORS:
        raise ConfigError(f"unknown executor {executor!r}; known: {', '.join(EXECUTORS)}")
    if executor == "ray":
        from egbench.results.ray_executor import import_ray

        import_ray()  # fail in one line before touching the store when Ray is missing
    elif address is not None:
        raise ConfigError("--address names a Ray cluster; it needs --executor ray")
    registry = registry or Registry.default()
    specs = expand(loaded, registry)
    ids = [s.trial_id for s in specs]
    if len(set(ids)) != len(ids):
        raise ConfigError(f"{loaded.path}: the suite lists the same trial twice (duplicate entries?)")
    store = ResultStore(out_dir)
    configurations = sorted({config_hash(configuration(dataclasses.asdict(s))) for s in specs})
    fingerprints = Fingerprints(registry)
    done, stale = finished_and_stale(store, specs, fingerprints)
    used = {f"{field}:{name}": fp for s in specs for field, fp in fingerprints.of(s).items() for name in [fp["name"]]}
    store.set_meta(
        {**provenance(registry, loaded), META_CONFIGURATIONS: configurations, META_PLUGIN_FINGERPRINTS: used}
    )
    if on_note:
        for line in stale_notes(stale):
            on_note(line)
    todo = [s for s in specs if s.trial_id not in done]
    # Trials that share a scene run together so each process builds it once.
    todo.sort(
        key=lambda s: (s.simulator, s.gripper, s.object_set, s.object_name, s.generator, s.ik_solver, s.trial_index)
    )
    summary = RunSummary(total=len(specs), skipped=len(specs) - len(todo), ran=0, succeeded=0, **stale)
    if limit is not None:
        todo = todo[:limit]
    if on_start:
        on_start(summary.skipped + len(todo), summary.skipped)
    timeout_s = resolve_protocol(loaded.suite.protocols[0], loaded.suite.overrides).trial_timeout_s

    def finished(result: TrialResult) -> None:
        result.plugins = fingerprints.of(result.spec)
        store.add(result)
        summary.ran += 1
        summary.succeeded += int(result.success)
        if result.failure and result.failure.startswith("error:"):
            summary.errors += 1
            summary.error_messages[str(result.details.get("error", result.failure)).splitlines()[0]] += 1
        if on_result:
            on_result(result)

    try:
        if executor == "ray":
            from egbench.results.ray_executor import run_on_ray

            # An existing cluster is used whole unless --workers caps it; a local instance gets the suite's workers.
            if todo:  # nothing to run: no cluster to start or reach
                limit_workers = workers or (None if address else loaded.suite.workers)
                run_on_ray(todo, out_dir, record, limit_workers, timeout_s, finished, address)
        elif (workers := workers or loaded.suite.workers) <= 1 or len(todo) <= 1:
            run_in_process(todo, out_dir, record, timeout_s, registry, finished)
        else:
            run_in_pool(todo, out_dir, record, workers, timeout_s, finished)
    except KeyboardInterrupt:
        summary.interrupted = True
    finally:
        store.close()
    return summary
