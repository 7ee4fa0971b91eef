"""Threads of a pool that solves several transport problems at once, shared as they finish.

A scan pair's matched problems are solved side by side, one thread each
(:func:`otmorph.plants.segment_transport.transport_matches`). The largest
starts first and usually ends last, alone, on one thread while the others
idle. With a share, a Sinkhorn solver asks before each run how many threads
it may use now: the pool's threads divided by the problems still running.
Each priced problem makes several runs (one per pricing round), so the last
problem takes every thread from its next run on. The result never depends on
the thread count (the products sum each row in the same order whatever the
blocks), so this changes time only.

Written by hand: ``concurrent.futures`` has no notion of work left.
"""

from __future__ import annotations

import threading
from contextlib import contextmanager
from numbers import Integral


class ThreadShare:
    """``total`` threads shared evenly among the solves running at the moment.

    Parameters
    ----------
    total : int
        Threads of the pool, ≥ 1.
    """

    def __init__(self, total: int):
        if not _is_count(total):
            raise ValueError(f"total: expected an integer ≥ 1, received {total!r}")
        self.total = int(total)
        self._running = 0
        self._lock = threading.Lock()

    @contextmanager
    def solving(self):
        """Hold one place among the running solves for the block's duration."""
        with self._lock:
            self._running += 1
        try:
            yield self
        finally:
            with self._lock:
                self._running -= 1

    def now(self) -> int:
        """Threads one running solve may use now: ``total`` // running, at least 1."""
        with self._lock:
            return max(1, self.total // max(1, self._running))


def threads_now(threads: int | ThreadShare) -> int:
    """A thread count from ``threads``: an integer as it is, a share asked now."""
    return threads.now() if isinstance(threads, ThreadShare) else threads


def check_threads(threads) -> None:
    """Raise ``ValueError`` unless ``threads`` is an integer ≥ 1 or a :class:`ThreadShare`."""
    if isinstance(threads, ThreadShare):
        return
    if not _is_count(threads):
        raise ValueError(f"threads: expected an integer ≥ 1 or a ThreadShare, received {threads!r}")


def _is_count(value) -> bool:
    """A whole number ≥ 1 (numpy's too), not a bool."""
    return not isinstance(value, bool) and isinstance(value, Integral) and value >= 1
