"""Raw sys-id recordings: :class:`Recording` and loading the community's CSV layout.

A recording is one run of the pendulum with time ``(n,)`` in s, positions ``q`` and
velocities ``dq`` ``(n, 2)`` in rad and rad/s, and joint torques ``tau`` ``(n, 2)`` in N m.
Files use the columns of SPEC.md 11: ``pos_meas*``/``vel_meas*`` (else ``pos*``/``vel*``)
and ``tau_meas*`` (motor-reported, ``torque="measured"``) or ``tau_con*`` (else ``tau*``,
``torque="commanded"``).
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import DataFormatError, OptionError
from ..io import check_time, pick_group, read_csv, write_csv

if TYPE_CHECKING:
    from .._typing import FloatArray, PathLike

__all__ = ["Recording", "TORQUE_SOURCES", "load_recording", "load_recordings"]

#: Torque sources and the column groups tried for each, in order.
TORQUE_SOURCES = {"measured": ("tau_meas",), "commanded": ("tau_con", "tau")}
_STATE_SOURCES = {"pos": ("pos_meas", "pos"), "vel": ("vel_meas", "vel")}


@dataclass(frozen=True)
class Recording:
    """One recorded run of both joints.

    ``time`` (n,) s, ``q`` (n, 2) rad, ``dq`` (n, 2) rad/s, ``tau`` (n, 2) N m (array-like
    on construction); ``name`` says where it came from, ``torque`` which torque it holds.
    Validated on construction: finite values, matching lengths, strictly increasing time
    (raises :class:`~pendulab.errors.DataFormatError`).
    """

    time: FloatArray
    q: FloatArray
    dq: FloatArray
    tau: FloatArray
    name: str = "recording"
    torque: str = "measured"

    def __post_init__(self) -> None:
        time = np.asarray(self.time, dtype=np.float64)
        if time.ndim != 1:
            raise DataFormatError(f"{self.name}: time must have shape (n,), got {time.shape}")
        object.__setattr__(self, "time", time)
        for field in ("q", "dq", "tau"):
            arr = np.asarray(getattr(self, field), dtype=np.float64)
            if arr.shape != (time.size, 2):
                raise DataFormatError(f"{self.name}: {field} must have shape ({time.size}, 2) "
                                      f"to match time, got {arr.shape}")
            object.__setattr__(self, field, arr)
        for field in ("time", "q", "dq", "tau"):
            arr = getattr(self, field)
            bad = ~np.isfinite(arr)
            if bad.any():
                row = int(np.argwhere(bad)[0][0])
                raise DataFormatError(f"{self.name}: non-finite value in {field} at sample {row} "
                                      f"(t = {time[row]:.6g} s)")
        check_time(time, self.name)

    def __len__(self) -> int:
        return int(self.time.size)

    @property
    def duration(self) -> float:
        """Length of the run in s."""
        return float(self.time[-1] - self.time[0])

    def to_csv(self, path: PathLike) -> Path:
        """Write ``time, pos_meas*, vel_meas*`` and ``tau_meas*`` or ``tau_con*``."""
        tau_group = "tau_meas" if self.torque == "measured" else "tau_con"
        return write_csv(path, {"time": self.time, "x_meas": np.hstack([self.q, self.dq]),
                                tau_group: self.tau})


def load_recording(path: PathLike, torque: str = "measured") -> Recording:
    """Read one recording CSV; ``torque`` is ``"measured"`` or ``"commanded"``.

    Raises :class:`DataFormatError` for missing files or columns, non-numeric or non-finite
    values and non-increasing time.
    """
    if torque not in TORQUE_SOURCES:
        raise OptionError(f"torque must be one of {sorted(TORQUE_SOURCES)}, got {torque!r}")
    columns = read_csv(path)
    q, _ = pick_group(columns, _STATE_SOURCES["pos"], path, "position")
    dq, _ = pick_group(columns, _STATE_SOURCES["vel"], path, "velocity")
    try:
        tau, _ = pick_group(columns, TORQUE_SOURCES[torque], path, f"{torque} torque")
    except DataFormatError as exc:
        other = "commanded" if torque == "measured" else "measured"
        raise DataFormatError(f"{exc} (the file may hold {other} torques: --torque {other})"
                              ) from None
    return Recording(columns["time"], q, dq, tau, name=Path(path).name, torque=torque)


def load_recordings(paths: PathLike | Iterable[PathLike],
                    torque: str = "measured") -> list[Recording]:
    """Read one or many recording CSVs (see :func:`load_recording`)."""
    files: list[PathLike] = [paths] if isinstance(paths, (str, os.PathLike)) else list(paths)
    seen: dict[Path, str] = {}
    for p in files:
        key = Path(p).resolve()
        if key in seen:
            raise OptionError(f"{p}: the same recording is given twice ({seen[key]}); its "
                              "samples would count double")
        seen[key] = str(p)
    recordings = [load_recording(p, torque) for p in files]
    if not recordings:
        raise OptionError("no recordings given")
    return recordings
