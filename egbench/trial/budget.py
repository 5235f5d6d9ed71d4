"""Per-call time budgets for plugin code (``propose_timeout_s``, ``solve_timeout_s``).

In the main thread of a process (a pool worker, or ``--workers 1``) a call is interrupted when its budget runs out:
a ``signal.setitimer`` alarm raises ``CallTimeout`` in the plugin's Python code (a sleep, a loop, a wait on a
lock), so a slow plugin costs its budget and no more; an alarm that falls inside an import waits until the import is
done (``defer_past_import``). An alarm someone else armed before (a trial-level limit) is kept: it fires at its own
time, through its own handler. Elsewhere (a thread) the call runs to its end and is
judged afterwards. Native code that never returns to Python is stopped by the trial's ``trial_timeout_s``.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
import time
from collections.abc import Iterator
from typing import Any

IMPORT_RETRY_S = 0.005  # how soon an alarm that fell inside an import looks again
IMPORT_GRACE_S = 10.0  # how long past its time an alarm waits for an import to finish before it raises anyway


class CallTimeout(BaseException):
    """A plugin call ran past its budget. A ``BaseException``, as ``KeyboardInterrupt`` is, so that a plugin's own
    ``except Exception`` does not swallow it."""

    def __init__(self, budget_s: float):
        super().__init__(f"ran longer than its budget of {budget_s:g} s")
        self.budget_s = budget_s


def _can_alarm() -> bool:
    return hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()


def frames_now() -> dict[int, Any]:
    """The frames on the stack of the caller and above it, by id: where an alarm's scope began. The frames are kept
    (so no later frame takes one's id)."""
    frames, frame = {}, sys._getframe(1)
    while frame is not None:
        frames[id(frame)] = frame
        frame = frame.f_back
    return frames


def importing(frame: Any, scope: dict[int, Any]) -> bool:
    """Whether ``frame``, or a frame between it and ``scope`` (``frames_now`` where the alarm was armed), runs an
    import. An exception raised there can break the module for good: libraries guard optional imports with
    ``except BaseException`` (trimesh does, in dozens of modules), which keeps a stub in place of the module and
    swallows the exception."""
    while frame is not None and id(frame) not in scope:
        if frame.f_code.co_filename.startswith("<frozen importlib._bootstrap"):
            return True
        frame = frame.f_back
    return False


def defer_past_import(frame: Any, scope: dict[int, Any], due: float) -> bool:
    """Re-arm the alarm for ``IMPORT_RETRY_S`` instead of raising where it fell inside an import, for at most
    ``IMPORT_GRACE_S`` past its time ``due`` (``time.monotonic``): an import that never ends is interrupted."""
    if time.monotonic() < due + IMPORT_GRACE_S and importing(frame, scope):
        signal.setitimer(signal.ITIMER_REAL, IMPORT_RETRY_S)
        return True
    return False


@contextlib.contextmanager
def call_budget(budget_s: float | None) -> Iterator[None]:
    """Raise ``CallTimeout`` in the body once it has run ``budget_s`` wall-clock seconds (None: no budget)."""
    if budget_s is None:
        yield
        return
    start = time.monotonic()
    if not _can_alarm():
        yield
        if time.monotonic() - start > budget_s:
            raise CallTimeout(budget_s)
        return
    deadline = start + budget_s
    outer_delay, outer_interval = signal.getitimer(signal.ITIMER_REAL)
    outer_deadline = start + outer_delay if outer_delay > 0 else None
    previous = signal.getsignal(signal.SIGALRM)
    outer = {"pending": outer_deadline is not None}
    scope = frames_now()

    def alarm(signum: int, frame: Any) -> None:
        due = min(deadline, outer_deadline) if outer["pending"] and outer_deadline is not None else deadline
        if defer_past_import(frame, scope, due):
            return
        if time.monotonic() >= deadline - 1e-3 or not outer["pending"]:
            raise CallTimeout(budget_s)
        # The outer alarm's time came first: its handler runs now, and ours is armed for what is left.
        outer["pending"] = False
        signal.setitimer(signal.ITIMER_REAL, max(deadline - time.monotonic(), 1e-3))
        if callable(previous):
            previous(signum, frame)

    signal.signal(signal.SIGALRM, alarm)
    first = budget_s if outer_deadline is None else min(budget_s, outer_delay)
    signal.setitimer(signal.ITIMER_REAL, max(first, 1e-6))
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        if outer["pending"] and outer_deadline is not None:
            signal.setitimer(signal.ITIMER_REAL, max(outer_deadline - time.monotonic(), 1e-6), outer_interval)
