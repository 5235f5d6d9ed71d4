"""Per-call time budgets for plugin code (``propose_timeout_s``, ``solve_timeout_s``).

In the main thread of a process (a pool worker, or ``--workers 1``) a call is interrupted when its budget runs out:
a ``signal.setitimer`` alarm raises ``CallTimeout`` in the plugin's Python code (a sleep, a loop, a wait on a
lock), so a slow plugin costs its budget and no more. An alarm someone else armed before (a trial-level limit) is
kept: it fires at its own time, through its own handler. Elsewhere (a thread) the call runs to its end and is
judged afterwards. Native code that never returns to Python is stopped by the trial's ``trial_timeout_s``.
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from collections.abc import Iterator
from typing import Any


class CallTimeout(BaseException):
    """A plugin call ran past its budget. A ``BaseException``, as ``KeyboardInterrupt`` is, so that a plugin's own
    ``except Exception`` does not swallow it."""

    def __init__(self, budget_s: float):
        super().__init__(f"ran longer than its budget of {budget_s:g} s")
        self.budget_s = budget_s


def _can_alarm() -> bool:
    return hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()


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

    def alarm(signum: int, frame: Any) -> None:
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
