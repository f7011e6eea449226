"""A wall-clock limit for a block of code in the main thread (SIGALRM), nestable.

A block that runs longer than its limit gets :class:`TimeoutError` raised in it, so a hung check
or report section becomes a named failure instead of a hang.  Limits nest: an inner limit never
outlives the outer one, and on leaving the inner block the outer timer is re-armed with what is
left of it.  Outside the main thread, or without SIGALRM, the block runs without a limit.
"""

from __future__ import annotations

import signal
import threading
import time
from contextlib import contextmanager

__all__ = ["time_limit"]


@contextmanager
def time_limit(seconds: float, what: str = "the block"):
    """Raise ``TimeoutError("<what> ran longer than <seconds> s")`` in this thread after ``seconds``."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "SIGALRM"):
        yield
        return
    outer_left = signal.getitimer(signal.ITIMER_REAL)[0]
    t0 = time.monotonic()

    def _raise(_sig, _frame):
        raise TimeoutError(f"{what} ran longer than {seconds:g} s")

    old = signal.signal(signal.SIGALRM, _raise)
    signal.setitimer(signal.ITIMER_REAL, min(seconds, outer_left) if outer_left > 0 else seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
        if outer_left > 0:
            signal.setitimer(signal.ITIMER_REAL, max(outer_left - (time.monotonic() - t0), 1e-3))
