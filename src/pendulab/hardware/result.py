"""The named result of a rig run and its files.

:meth:`RunResult.write` puts in a directory: ``experiment.csv`` (the control cycles, SPEC.md
11 columns), ``brake.csv`` (the cycles of the damping brake, same columns), ``timing.csv``
(per-cycle timing) and ``result.json`` (why the run stopped, the fault, timing statistics,
the metadata: controller, parameters, firmware, limits, options, and the verdict's fields
when the run was judged).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..io.csv import read_csv, write_csv
from ..io.results import read_json, write_json
from .recorder import TIMING_COLUMNS, Recorder

__all__ = ["RunResult", "STOP_REASONS", "load_run"]

#: Why a run ends: ``completed`` (t_final reached), ``safety`` (a limit, the watchdog, a
#: motor error), ``controller`` (it raised or returned a bad torque), ``SIGINT`` /
#: ``SIGTERM`` (interrupted), ``error`` (anything else, e.g. the bus failed).
STOP_REASONS = ("completed", "safety", "controller", "SIGINT", "SIGTERM", "error")


@dataclass
class RunResult:
    """What a run of the real-time loop did.

    ``recording`` holds the control cycles (the last one is the cycle where a fault was
    found), ``brake`` the damping-brake cycles after it. ``fault`` says where the run
    stopped (cycle, time, message) unless it completed; ``disabled`` whether the motors'
    stop (zero torque, disable) went through. ``verdict`` is the task's judgement of the
    run, if one was asked for (an object with ``to_dict()``, e.g. a
    :class:`~pendulab.benchmark.judge.Judgement`); ``completed_safely`` says that the run
    completed and the motors stopped, ``ok`` that it also did the task when it was judged
    (a run that ends off the upright is not ``ok``).
    """

    stop_reason: str
    message: str
    recording: Recorder
    brake: Recorder
    stats: dict
    metadata: dict = field(default_factory=dict)
    fault: dict | None = None
    disabled: bool = False
    verdict: Any = None

    @property
    def completed_safely(self) -> bool:
        """True if the run completed and the motors were stopped (whatever the verdict)."""
        return self.stop_reason == "completed" and self.disabled

    @property
    def ok(self) -> bool:
        """``completed_safely`` and, if the run was judged, a success."""
        return self.completed_safely and (self.verdict is None
                                   or bool(getattr(self.verdict, "success", False)))

    def summary(self) -> dict:
        """The JSON-ready content of ``result.json`` (the verdict's fields at the top level)."""
        judged = {} if self.verdict is None else self.verdict.to_dict()
        return {**judged, "ok": self.ok, "completed_safely": self.completed_safely,
                "stop_reason": self.stop_reason, "message": self.message,
                "fault": self.fault, "disabled": self.disabled,
                "cycles": self.recording.n, "brake_cycles": self.brake.n,
                "clock": {"control_t0": self.recording.t0, "brake_t0": self.brake.t0},
                "timing": self.stats, "metadata": self.metadata}

    def write(self, out_dir: str | os.PathLike) -> dict[str, Path]:
        """Write the four files into ``out_dir`` (created); returns their paths."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        paths = {"experiment": write_csv(out / "experiment.csv", self.recording.columns()),
                 "brake": write_csv(out / "brake.csv", self.brake.columns())}
        timing = self.recording.timing()
        table = np.column_stack([timing[c] for c in TIMING_COLUMNS])
        paths["timing"] = out / "timing.csv"
        np.savetxt(paths["timing"], table, delimiter=",", header=",".join(TIMING_COLUMNS),
                   comments="", fmt="%.9g")
        paths["result"] = write_json(out / "result.json", self.summary())
        return paths


def load_run(out_dir: str | os.PathLike) -> tuple[dict, dict[str, np.ndarray]]:
    """Read back ``result.json`` and ``experiment.csv`` of a run directory ``out_dir``.

    Returns the summary and the columns (a run that ended before its first cycle has empty
    columns).
    """
    out = Path(out_dir)
    return read_json(out / "result.json"), read_csv(out / "experiment.csv", allow_empty=True)
