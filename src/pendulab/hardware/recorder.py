"""Preallocated per-cycle buffers of the real-time loop and their timing statistics.

Nothing is allocated or written to disk while the loop runs; :meth:`Recorder.columns` gives
the experiment columns of SPEC.md 11 (``time, pos, vel, tau, tau_con``, ``tau_fric`` when
the run compensated friction, ``tau_meas``) and
:meth:`Recorder.timing` the per-cycle timing, both cut at the last recorded cycle.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..contracts import RigState
from ..errors import OptionError

__all__ = ["Recorder", "timing_stats", "TIMING_COLUMNS"]

#: Per-cycle timing columns (s; ``overrun`` is 0/1).
TIMING_COLUMNS = ("time", "period", "latency", "compute", "roundtrip", "overrun")


class Recorder:
    """Buffers for at most ``capacity`` cycles.

    Per cycle: ``time`` (s since the start), the reading ``x`` (4,) and measured torque
    ``tau_meas`` (2,), the controller's output ``tau_con`` (2,), the friction compensation
    ``tau_fric`` (2,; a column only if ``compensated``) and the torque sent ``tau`` (2,)
    (zero until set: a cycle that failed before its command records no torque), and
    timing: ``latency`` (wake-up minus deadline), ``compute`` (read, checks and controller),
    ``roundtrip`` (command sent to replies in), ``overrun`` (finished after the next
    deadline). Times in s.
    """

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise OptionError(f"recorder capacity must be >= 1, got {capacity}")
        self.capacity = int(capacity)
        self.n = 0
        #: ``time.perf_counter()`` (s) at ``time = 0`` (set by the loop).
        self.t0: float | None = None
        self.time = np.zeros(capacity)
        self.x = np.zeros((capacity, 4))
        self.tau = np.zeros((capacity, 2))
        self.tau_con = np.zeros((capacity, 2))
        self.tau_fric = np.zeros((capacity, 2))
        #: Whether the run compensated friction (``tau_fric`` is then a column).
        self.compensated = False
        self.tau_meas = np.zeros((capacity, 2))
        self.latency = np.zeros(capacity)
        self.compute = np.zeros(capacity)
        self.roundtrip = np.zeros(capacity)
        self.overrun = np.zeros(capacity, dtype=bool)

    @property
    def full(self) -> bool:
        """True when no cycle is left."""
        return self.n >= self.capacity

    def begin(self, t: float, latency: float, state: RigState) -> int:
        """Start cycle ``n`` with its time and reading; returns its index."""
        k = self.n
        self.time[k] = t
        self.latency[k] = latency
        self.x[k] = state.x
        self.tau_meas[k] = state.tau
        self.n = k + 1
        return k

    def columns(self) -> dict[str, np.ndarray | None]:
        """Experiment CSV columns (SPEC.md 11) of the recorded cycles."""
        n = self.n
        return {"time": self.time[:n], "x": self.x[:n], "u": self.tau[:n],
                "tau_con": self.tau_con[:n],
                "tau_fric": self.tau_fric[:n] if self.compensated else None,
                "tau_meas": self.tau_meas[:n]}

    def timing(self) -> dict[str, np.ndarray]:
        """Per-cycle timing (:data:`TIMING_COLUMNS`); ``period`` is 0 for the first cycle."""
        n = self.n
        period = np.zeros(n)
        period[1:] = np.diff(self.time[:n])
        return {"time": self.time[:n], "period": period, "latency": self.latency[:n],
                "compute": self.compute[:n], "roundtrip": self.roundtrip[:n],
                "overrun": self.overrun[:n].astype(np.float64)}


def _summary(values: np.ndarray) -> dict[str, float | None]:
    if values.size == 0:
        return {"median": None, "p99": None, "max": None}
    return {"median": float(np.median(values)), "p99": float(np.percentile(values, 99)),
            "max": float(np.max(values))}


def timing_stats(recorder: Recorder, period: float) -> dict[str, Any]:
    """The timing statistics of a recording at the nominal ``period`` (s).

    Achieved rate (Hz), period, jitter ``|period - nominal|``, latency, compute and
    round-trip times (median, p99, max; s) and overrun counts.
    """
    timing = recorder.timing()
    n = recorder.n
    periods = timing["period"][1:]
    rate = float((n - 1) / (timing["time"][-1] - timing["time"][0])) if n > 1 else None
    overrun = recorder.overrun[:n]
    longest = run = 0
    for flag in overrun:
        run = run + 1 if flag else 0
        longest = max(longest, run)
    return {
        "cycles": n,
        "nominal_rate": 1.0 / period,
        "achieved_rate": rate,
        "period": _summary(periods),
        "jitter": _summary(np.abs(periods - period)),
        "latency": _summary(timing["latency"]),
        "compute": _summary(timing["compute"]),
        "roundtrip": _summary(timing["roundtrip"]),
        "overruns": int(overrun.sum()),
        "longest_overrun_streak": longest,
    }
