"""Offline (non-causal) filtering of recorded signals: zero-phase Butterworth, derivatives.

These work on whole recordings sampled at a uniform rate ``fs`` (Hz), along ``axis``
(default 0, time first). They are for analysis and system identification, never for the
control loop (use :mod:`pendulab.filters.online` there).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import DataFormatError, OptionError

if TYPE_CHECKING:
    from .._typing import ArrayLike, FloatArray

__all__ = ["butter_sos", "zero_phase", "derivative", "edge_samples"]


def butter_sos(cutoff: float, fs: float, order: int = 3) -> FloatArray:
    """Second-order sections of a low-pass Butterworth filter, shape (ceil(order/2), 6).

    ``cutoff`` is the -3 dB frequency of one pass in Hz, ``fs`` the sampling rate in Hz.
    """
    if not (np.isfinite(fs) and fs > 0):
        raise OptionError(f"sampling rate must be positive, got {fs} Hz")
    if not (np.isfinite(cutoff) and 0 < cutoff < 0.5 * fs):
        raise OptionError(f"cutoff must be between 0 and the Nyquist frequency {0.5 * fs:g} Hz, "
                          f"got {cutoff} Hz")
    if int(order) != order or order < 1:
        raise OptionError(f"filter order must be a positive integer, got {order}")
    import scipy.signal  # heavy import, only where needed

    sos: FloatArray = scipy.signal.butter(int(order), cutoff, btype="low", fs=fs,
                                          output="sos")
    return sos


def edge_samples(cutoff: float, fs: float, periods: float = 3.0) -> int:
    """Samples at each end disturbed by a zero-phase filter's start-up: ``periods / cutoff`` s."""
    return int(np.ceil(periods * fs / cutoff))


def zero_phase(x: ArrayLike, cutoff: float, fs: float, order: int = 3,
               axis: int = 0) -> FloatArray:
    """Zero-phase Butterworth low-pass (forward-backward, ``sosfiltfilt``) of ``x``.

    The magnitude response is the square of the order-``order`` filter's (so ``-6 dB`` at
    ``cutoff``) and the phase is zero. Returns an array of the shape of ``x``.
    """
    x = np.asarray(x, dtype=np.float64)
    sos = butter_sos(cutoff, fs, order)
    pad = 3 * (2 * len(sos) + 1)
    if x.ndim == 0 or x.shape[axis] <= pad:
        n = 0 if x.ndim == 0 else x.shape[axis]
        raise DataFormatError(f"signal too short to filter: {n} samples, need more than {pad}")
    import scipy.signal

    out: FloatArray = scipy.signal.sosfiltfilt(sos, x, axis=axis)
    return out


def derivative(x: ArrayLike, dt: float, axis: int = 0) -> FloatArray:
    """Time derivative of uniformly sampled ``x`` (step ``dt`` s) by central differences.

    Second-order accurate inside, first-order at the two ends; same shape as ``x``.
    """
    if not (np.isfinite(dt) and dt > 0):
        raise OptionError(f"time step must be positive, got {dt} s")
    x = np.asarray(x, dtype=np.float64)
    if x.ndim == 0 or x.shape[axis] < 2:
        raise DataFormatError("need at least 2 samples to differentiate")
    return np.gradient(x, dt, axis=axis)
