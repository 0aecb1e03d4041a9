"""Preprocessing of sys-id recordings (SPEC.md 6): resample, zero-phase filter, differentiate.

Each recording is resampled to a uniform grid, its positions, velocities and torques are
filtered with a zero-phase Butterworth low-pass (order 3), the filtered velocities are
differentiated to accelerations, which are filtered again, and the filter start-up at both
ends is trimmed. The recordings are then concatenated into one :class:`SysIdData`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import DataFormatError, OptionError
from ..filters.offline import derivative, edge_samples, zero_phase
from ..limits import MAX_SAMPLES, check_size
from .recording import Recording

if TYPE_CHECKING:
    from .._typing import FloatArray

__all__ = ["SysIdData", "preprocess", "resample"]

#: Default cutoff of the zero-phase filters in Hz (keeps motions up to about 3 Hz intact).
DEFAULT_CUTOFF = 6.0


@dataclass(frozen=True)
class SysIdData:
    """Preprocessed samples of one or more recordings, concatenated.

    ``time`` (n,) s (each recording's own clock), ``x`` (n, 4) filtered state, ``ddq``
    (n, 2) rad/s^2, ``tau`` (n, 2) filtered torque and ``tau_raw`` (n, 2) the unfiltered
    (resampled) torque in N m, ``segment`` (n,) index of the recording in ``names``, ``fs``
    the sampling rate in Hz and ``settings`` the preprocessing options.
    """

    time: FloatArray
    x: FloatArray
    ddq: FloatArray
    tau: FloatArray
    tau_raw: FloatArray
    segment: np.ndarray
    fs: float
    names: tuple[str, ...] = ()
    torque: str = "measured"
    settings: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.time.size)

    @property
    def duration(self) -> float:
        """Total duration of the samples in s."""
        return len(self) / self.fs


def resample(rec: Recording, fs: float, max_gap: float
             ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Linear interpolation of ``rec`` onto a uniform grid at ``fs`` Hz.

    Returns ``(time (m,), q (m, 2), dq (m, 2), tau (m, 2))``. Raises
    :class:`DataFormatError` if two samples are more than ``max_gap`` s apart.
    """
    steps = np.diff(rec.time)
    if steps.max() > max_gap:
        i = int(np.argmax(steps))
        raise DataFormatError(
            f"{rec.name}: gap of {steps[i]:.4g} s in the time stamps at t = {rec.time[i]:.6g} s "
            f"(longest allowed: {max_gap:.4g} s); split the recording there or raise max_gap")
    n = int(np.floor(rec.duration * fs + 1e-9)) + 1
    grid = rec.time[0] + np.arange(n) / fs
    def interp(a: FloatArray) -> FloatArray:
        return np.column_stack([np.interp(grid, rec.time, a[:, j]) for j in range(a.shape[1])])

    return grid, interp(rec.q), interp(rec.dq), interp(rec.tau)


def _check_finite(rec: Recording, arrays: Sequence[FloatArray]) -> None:
    """Refuse a recording whose filtered signals overflow (e.g. a velocity of 1e300)."""
    if all(np.all(np.isfinite(a)) and np.max(np.abs(a), initial=0.0) < 1e100 for a in arrays):
        return
    peaks = {name: float(np.max(np.abs(a))) for name, a in
             (("position", rec.q), ("velocity", rec.dq), ("torque", rec.tau))}
    name = max(peaks, key=lambda k: peaks[k])
    raise DataFormatError(f"{rec.name}: the filtered signals overflow (not finite or beyond "
                          f"1e100); the largest {name} is {peaks[name]:.3g}: check the recording")


def _median_rate(recordings: Sequence[Recording]) -> float:
    """Sampling rate (Hz) of the median time step of all recordings."""
    steps = np.concatenate([np.diff(r.time) for r in recordings])
    return float(1.0 / np.median(steps))


def preprocess(recordings: Recording | Sequence[Recording], *, cutoff: float = DEFAULT_CUTOFF,
               acc_cutoff: float | None = None, order: int = 3, fs: float | None = None,
               trim: float | None = None, max_gap: float | None = None) -> SysIdData:
    """Resample, filter and differentiate recordings for the fit (SPEC.md 6).

    Parameters
    ----------
    recordings : Recording or sequence of Recording
        One recording or several (all of the same torque source).
    cutoff : float
        Zero-phase Butterworth cutoff in Hz for positions, velocities and torques.
        Choose it well above the motion's frequencies but low enough to remove the
        velocity noise that differentiation amplifies (6 Hz suits 0.1-2 Hz excitation).
    acc_cutoff : float, optional
        Cutoff in Hz for the accelerations (default ``cutoff``).
    order : int
        Butterworth order of one pass (SPEC: 3).
    fs : float, optional
        Uniform sampling rate in Hz (default: 1 / median time step of the recordings).
    trim : float, optional
        Seconds dropped at both ends of each recording (default: 3 / min cutoff).
    max_gap : float, optional
        Longest allowed time step in s (default: 5 median time steps).

    Returns
    -------
    SysIdData
        The concatenated samples and the settings used.
    """
    recs = [recordings] if isinstance(recordings, Recording) else list(recordings)
    if not recs:
        raise OptionError("no recordings to preprocess")
    for r in recs:
        if not isinstance(r, Recording):
            raise OptionError(f"expected Recording objects, got {type(r).__name__}")
    torques = {r.torque for r in recs}
    if len(torques) > 1:
        raise OptionError(f"recordings mix torque sources {sorted(torques)}; use one")
    median_fs = _median_rate(recs)
    rate = median_fs if fs is None else float(fs)
    acc_cut = cutoff if acc_cutoff is None else float(acc_cutoff)
    for name, value in (("fs", rate), ("cutoff", cutoff), ("acc_cutoff", acc_cut)):
        if not (np.isfinite(value) and value > 0):
            raise OptionError(f"{name} must be a positive frequency (Hz), got {value}")
    total = sum(r.duration for r in recs)
    check_size(total * rate, MAX_SAMPLES, "samples",
               f"fs = {rate:g} Hz over {total:.3g} s of data")
    gap = 5.0 / median_fs if max_gap is None else float(max_gap)
    if trim is None:
        n_edge = edge_samples(min(cutoff, acc_cut), rate)
    elif not (np.isfinite(trim) and trim >= 0):
        raise OptionError(f"trim must be non-negative, got {trim} s")
    else:
        n_edge = int(round(trim * rate))
    dt = 1.0 / rate
    parts = []
    for index, rec in enumerate(recs):
        t, q, dq, tau = resample(rec, rate, gap)
        if t.size <= 2 * n_edge + 2:
            raise DataFormatError(
                f"{rec.name}: {rec.duration:.3g} s is too short; {n_edge / rate:.3g} s are "
                "trimmed at each end for the filter start-up")
        try:
            qf, dqf, tauf = (zero_phase(a, cutoff, rate, order) for a in (q, dq, tau))
            ddq = zero_phase(derivative(dqf, dt), acc_cut, rate, order)
        except DataFormatError as exc:
            raise DataFormatError(f"{rec.name}: {exc}") from None
        _check_finite(rec, (qf, dqf, tauf, ddq))
        keep = slice(n_edge, t.size - n_edge)
        parts.append((t[keep], np.hstack([qf, dqf])[keep], ddq[keep], tauf[keep], tau[keep],
                      np.full(t[keep].size, index)))
    time, x, ddq, tau, tau_raw, segment = (np.concatenate(p) for p in zip(*parts, strict=True))
    settings = {"cutoff": cutoff, "acc_cutoff": acc_cut, "order": order, "fs": rate,
                "trim": n_edge / rate, "max_gap": gap}
    return SysIdData(time, x, ddq, tau, tau_raw, segment, rate, tuple(r.name for r in recs),
                     recs[0].torque, settings)
