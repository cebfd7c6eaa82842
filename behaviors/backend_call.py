"""Backend calls in a future, polled by ``update()``, with a modelled latency on the robot clock.

A VLM call takes seconds. The tree keeps ticking while it runs (the low-level stream keeps
perceiving), and the leaf completes only once the call returned AND the modelled latency (robot
seconds; None = the call's measured wall latency) has elapsed on the robot clock, so episode
durations count decision time the way the paper's real-time runs do.

In simulation the world could run faster than the backend computes; a :class:`CallTracker` tells
the runner to hold the simulated clock while a call whose modelled time is up is still computing,
so durations do not depend on the host's speed.
"""

from __future__ import annotations

import concurrent.futures
import threading
from collections.abc import Callable
from typing import Any

_EXECUTOR: concurrent.futures.ThreadPoolExecutor | None = None
_EXECUTOR_LOCK = threading.Lock()


def executor() -> concurrent.futures.ThreadPoolExecutor:
    """The shared single worker that runs backend calls (backends are called one at a time)."""
    global _EXECUTOR
    with _EXECUTOR_LOCK:
        if _EXECUTOR is None:
            _EXECUTOR = concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="reasonnav-backend")
        return _EXECUTOR


class CallTracker:
    """Calls in flight, so a simulation runner can hold its clock while one is still computing."""

    def __init__(self) -> None:
        self._pending: dict[int, tuple[concurrent.futures.Future[Any], float, float | None]] = {}
        self._released: set[int] = set()
        self.completed = 0

    def begin(self, future: concurrent.futures.Future[Any], started: float, latency: float | None) -> None:
        """Register a call started at robot time ``started`` with modelled ``latency`` seconds."""
        self._pending[id(future)] = (future, started, latency)

    def end(self, future: concurrent.futures.Future[Any]) -> None:
        """Forget a call (done or abandoned)."""
        if self._pending.pop(id(future), None) is not None:
            self.completed += 1
        self._released.discard(id(future))

    def hold(self, now: float) -> bool:
        """Whether the simulated clock should wait at robot time ``now`` (the runner asks after each tick).

        It waits for a call still computing once its modelled time is up, and, once, for a call
        whose time is up that finished after its leaf last looked (during that tick): the next
        tick, at the same robot time, collects it. So a call is collected at the first tick its
        modelled time is up, whenever it finished in wall time; without the second rule a call
        finishing during a tick was collected one tick later, and episodes depended on the host's
        speed (a cold OCR model, another process on the cores).
        """
        hold = False
        for key, (fut, started, latency) in list(self._pending.items()):
            up = latency is None or now - started >= latency - 1e-9
            if not fut.done():
                hold = hold or up
            elif up and latency is not None and key not in self._released:
                self._released.add(key)  # once: a call nobody collects does not hold the clock for ever
                hold = True
        return hold

    def wait(self, timeout: float) -> None:
        """Block the runner (never a leaf) up to ``timeout`` wall seconds for pending calls to finish."""
        futures = [f for f, _, _ in self._pending.values() if not f.done()]
        if futures:
            concurrent.futures.wait(futures, timeout=timeout, return_when=concurrent.futures.FIRST_COMPLETED)

    @property
    def in_flight(self) -> int:
        """Number of calls not yet collected."""
        return len(self._pending)


class PendingCall:
    """One backend call running in the shared executor.

    Args:
        fn: the backend method.
        args: its arguments.
        started: robot time the call was made, seconds.
        latency: modelled latency in robot seconds; None uses the measured wall latency.
        tracker: optional :class:`CallTracker`.
    """

    def __init__(
        self,
        fn: Callable[..., Any],
        args: tuple[Any, ...],
        started: float,
        latency: float | None,
        tracker: CallTracker | None = None,
    ) -> None:
        self.started = started
        self.latency = latency
        self.tracker = tracker
        self.future = executor().submit(fn, *args)
        if tracker is not None:
            tracker.begin(self.future, started, latency)

    def ready(self, now: float) -> bool:
        """True once the call returned and its modelled latency elapsed on the robot clock."""
        if not self.future.done():
            return False
        latency = self.latency
        if latency is None:
            exc = self.future.exception()
            record = None if exc is not None else getattr(self.future.result(), "record", None)
            latency = float(getattr(record, "latency_s", 0.0) or 0.0)
        return now - self.started >= latency - 1e-9

    def result(self) -> Any:
        """The call's result (re-raises its exception); only after :meth:`ready`."""
        if self.tracker is not None:
            self.tracker.end(self.future)
        return self.future.result()

    def abandon(self) -> None:
        """Stop waiting for the call (the leaf was interrupted); the worker finishes it and drops it."""
        if self.tracker is not None:
            self.tracker.end(self.future)
        self.future.cancel()
