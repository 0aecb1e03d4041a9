"""Real-time aids for the control loop.

Deadlines on the monotonic clock, the garbage collector held off, and optional SCHED_FIFO
priority and CPU pinning where allowed.
"""

from __future__ import annotations

import contextlib
import gc
import os
import time
from collections.abc import Callable, Iterator
from typing import Any

from ..errors import OptionError

__all__ = ["wait_until", "realtime_context"]


def wait_until(deadline_ns: int, spin_ns: int) -> int:
    """Sleep until ``spin_ns`` before the deadline (``time.perf_counter_ns``), then spin.

    Returns the wake-up time (ns). Returns at once if the deadline has passed.
    """
    now = time.perf_counter_ns()
    remaining = deadline_ns - now
    if remaining > spin_ns:
        time.sleep((remaining - spin_ns) * 1e-9)
    now = time.perf_counter_ns()
    while now < deadline_ns:
        now = time.perf_counter_ns()
    return now


@contextlib.contextmanager
def realtime_context(priority: int | None = None,
                     cpu: int | None = None) -> Iterator[dict[str, Any]]:
    """Hold the garbage collector off; optionally raise and pin the calling thread.

    With ``priority`` (1..99) the thread runs with SCHED_FIFO, with ``cpu`` it is pinned to
    that CPU. Yields a dict saying what was granted; restores everything on exit. Refusals
    (no permission, no such CPU) are reported, not raised.
    """
    info: dict[str, Any] = {"gc_disabled": True, "sched_fifo": None, "cpu": None}
    if priority is not None and not 1 <= int(priority) <= 99:
        raise OptionError(f"real-time priority must be in 1..99, got {priority}")
    was_enabled = gc.isenabled()
    gc.collect()
    gc.disable()
    restore: list[Callable[[], None]] = []
    try:
        if priority is not None:
            info["sched_fifo"] = _try_fifo(int(priority), restore)
        if cpu is not None:
            info["cpu"] = _try_pin(int(cpu), restore)
        yield info
    finally:
        for undo in reversed(restore):
            with contextlib.suppress(OSError):
                undo()
        if was_enabled:
            gc.enable()


def _try_fifo(priority: int, restore: list[Callable[[], None]]) -> str:
    if not hasattr(os, "sched_setscheduler"):
        return "not available on this platform"
    try:
        policy, param = os.sched_getscheduler(0), os.sched_getparam(0)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except OSError as exc:
        return f"refused ({exc.strerror}); run with CAP_SYS_NICE or an rtprio limit"
    restore.append(lambda: os.sched_setscheduler(0, policy, param))
    return f"priority {priority}"


def _try_pin(cpu: int, restore: list[Callable[[], None]]) -> str:
    if not hasattr(os, "sched_setaffinity"):
        return "not available on this platform"
    try:
        before = os.sched_getaffinity(0)
        os.sched_setaffinity(0, {cpu})
    except OSError as exc:
        return f"refused ({exc.strerror})"
    restore.append(lambda: os.sched_setaffinity(0, before))
    return f"cpu {cpu}"
