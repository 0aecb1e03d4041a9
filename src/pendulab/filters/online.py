"""Online (causal) state filters as discrete affine systems.

Every filter here is one affine system on its own state ``z`` driven by
``w = [x_meas (4), u_prev (2)]``::

    y      = C z + D w + e_y        (the state estimate, 4)
    z_next = A z + B w + e_z

so one set of matrices serves the simulation's compiled filter stage
(:meth:`LinearFilter.matrices`) and the Python step :meth:`LinearFilter.__call__`, which
filters the rig's readings (:class:`pendulab.control.Filtered`).

A filter built on a model linearised at ``x_lin`` (the Kalman filter) is valid near
``x_lin`` modulo full turns: its ``center`` holds ``x_lin``'s angles, and each step runs in
the frame where the measured angles lie within pi of them (its state, the estimate, moved
by the same multiple of 2 pi, the output moved back), so ``q1 = -pi`` is the upright too.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from ..dynamics import linearize
from ..dynamics.angles import UPRIGHT, turn_shift
from ..errors import OptionError, ShapeError

if TYPE_CHECKING:
    from .._typing import ArrayLike, FloatArray
    from ..params import ModelParams

__all__ = ["FilterMatrices", "LinearFilter", "LowPass", "CutLowPass", "Butterworth",
           "KalmanFilter", "NoFilter"]


@dataclass(frozen=True)
class FilterMatrices:
    """Matrices of an affine filter ``y = C z + D w + e_y``, ``z_next = A z + B w + e_z``.

    ``A`` (nz, nz), ``B`` (nz, 6), ``C`` (4, nz), ``D`` (4, 6), offsets ``e_z`` (nz,),
    ``e_y`` (4,); ``center`` (4,): the angles ``q1, q2`` (rad) of the frame (module
    docstring), ``nan`` for none; a centred filter's state is its estimate (nz 4).
    """

    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray
    e_z: FloatArray
    e_y: FloatArray
    center: FloatArray = field(default_factory=lambda: np.full(4, np.nan))

    def __post_init__(self) -> None:
        c = np.asarray(self.center, dtype=np.float64).reshape(4)
        if np.isfinite(c[2:]).any() or (np.isfinite(c[:2]).any() and self.nz != 4):
            raise ShapeError("a filter centre takes the angles only, and needs the estimate as "
                             "the filter state (nz = 4)")
        object.__setattr__(self, "center", c)

    @property
    def nz(self) -> int:
        """Dimension of the filter state ``z``."""
        return int(self.A.shape[0])

    def shift(self, x_meas: FloatArray) -> FloatArray:
        """The frame shift (4,) of a measurement (rad; zeros without a centre)."""
        return np.array([turn_shift(x_meas[0], self.center[0]),
                         turn_shift(x_meas[1], self.center[1]), 0.0, 0.0])


class LinearFilter:
    """Base of the online filters: call ``reset(x0)``, then ``f(x_meas, u_prev) -> x_est``."""

    name = "filter"

    def __init__(self, mats: FilterMatrices) -> None:
        self._m = mats
        self._z = np.zeros(mats.nz)

    def matrices(self) -> FilterMatrices:
        """The filter's affine system (what ``simulate`` compiles)."""
        return self._m

    def initial_state(self, x0: ArrayLike) -> FloatArray:
        """Filter state that outputs ``x0`` in steady state with zero torque, (nz,)."""
        m = self._m
        if m.nz == 0:
            return np.zeros(0)
        w = np.concatenate([np.asarray(x0, dtype=np.float64), np.zeros(2)])
        rhs = m.B @ w + m.e_z
        z: FloatArray = np.linalg.lstsq(np.eye(m.nz) - m.A, rhs, rcond=None)[0]
        return z

    def reset(self, x0: ArrayLike) -> None:
        """Start in the steady state of the estimate ``x0`` (4,) (rad, rad/s)."""
        self._z = self.initial_state(x0)

    def __call__(self, x_meas: ArrayLike, u_prev: ArrayLike = (0.0, 0.0)) -> FloatArray:
        """The estimate (4,) after the measurement ``x_meas`` (4,); ``u_prev`` (2,) N m."""
        m = self._m
        x, z = np.asarray(x_meas, dtype=np.float64).reshape(4), self._z
        s = m.shift(x)
        moved = bool(s.any())  # into the frame of the centre (see the module docstring)
        if moved:
            x, z = x - s, z - s
        w = np.concatenate([x, np.asarray(u_prev, dtype=np.float64).reshape(2)])
        y = m.C @ z + m.D @ w + m.e_y
        z = m.A @ z + m.B @ w + m.e_z
        if moved:
            y, z = y + s, z + s
        self._z = z
        return y


def _passthrough() -> FilterMatrices:
    """The identity filter's matrices (no state)."""
    return FilterMatrices(np.zeros((0, 0)), np.zeros((0, 6)), np.zeros((4, 0)),
                          np.hstack([np.eye(4), np.zeros((4, 2))]), np.zeros(0), np.zeros(4))


class NoFilter(LinearFilter):
    """The identity: the estimate is the measurement."""

    name = "none"

    def __init__(self) -> None:
        super().__init__(_passthrough())


class LowPass(LinearFilter):
    """First-order low-pass ``y <- (1 - a) y + a x`` per component, ``alpha`` (4,) in (0, 1]."""

    name = "lowpass"

    def __init__(self, alpha: ArrayLike = (1.0, 1.0, 0.3, 0.3)) -> None:
        a = np.broadcast_to(np.asarray(alpha, dtype=np.float64), (4,)).copy()
        if np.any(a <= 0) or np.any(a > 1):
            raise OptionError(f"low-pass alpha must lie in (0, 1], got {a}")
        self.alpha = a
        # z is the previous output y_{k-1}; y_k = (1 - a) z + a x_k and z_next = y_k.
        A = np.diag(1 - a)
        B = np.hstack([np.diag(a), np.zeros((4, 2))])
        super().__init__(FilterMatrices(A, B, A.copy(), B.copy(), np.zeros(4), np.zeros(4)))


class CutLowPass:
    """:class:`LowPass` ``alpha`` (4,) behind a velocity dead zone ``velocity_cut`` (rad/s).

    A measured velocity below ``velocity_cut`` in magnitude reads as 0 before the low-pass
    (positions pass unchanged): the filter of the community's real runs, whose recorded
    ``vel_filt`` is exactly ``0.8 vel_filt_prev + 0.2 cut(vel_meas)`` with the cut at
    0.1 rad/s. Not affine: it runs in the Python filter stage (``simulate``) or through
    :class:`pendulab.control.Filtered` (the rig).
    """

    name = "lowpass-cut"

    def __init__(self, alpha: ArrayLike = (1.0, 1.0, 0.3, 0.3),
                 velocity_cut: float = 0.1) -> None:
        cut = float(velocity_cut)
        if not (np.isfinite(cut) and cut >= 0):
            raise OptionError(f"velocity_cut must be a number >= 0 (rad/s), got {velocity_cut!r}")
        self.lowpass = LowPass(alpha)
        self.alpha = self.lowpass.alpha
        self.velocity_cut = cut

    def _cut(self, x: ArrayLike) -> FloatArray:
        y = np.asarray(x, dtype=np.float64).reshape(4).copy()
        y[2:] = np.where(np.abs(y[2:]) < self.velocity_cut, 0.0, y[2:])
        return y

    def reset(self, x0: ArrayLike) -> None:
        """Start in the steady state of ``x0`` (4,) after the cut."""
        self.lowpass.reset(self._cut(x0))

    def __call__(self, x_meas: ArrayLike, u_prev: ArrayLike = (0.0, 0.0)) -> FloatArray:
        """The estimate (4,) after the measurement ``x_meas`` (4,) (``u_prev`` unused)."""
        return self.lowpass(self._cut(x_meas), u_prev)


class Butterworth(LinearFilter):
    """Causal digital Butterworth low-pass of ``order`` at ``cutoff`` Hz per component.

    ``components`` selects the filtered state components (default: the velocities); the
    others pass through. ``dt`` is the sampling period of the filter (s).
    """

    name = "butterworth"

    def __init__(self, cutoff: float, dt: float, order: int = 2,
                 components: tuple[int, ...] = (2, 3)) -> None:
        fs = 1.0 / dt
        if not 0 < cutoff < fs / 2:
            raise OptionError(f"Butterworth cutoff must lie in (0, {fs / 2:g}) Hz for dt = {dt}, "
                              f"got {cutoff}")
        if order < 1:
            raise OptionError(f"Butterworth order must be >= 1, got {order}")
        import scipy.signal  # heavy import, only where needed

        num, den = scipy.signal.butter(order, cutoff, fs=fs)
        a1, b1, c1, d1 = scipy.signal.tf2ss(num, den)
        comps = sorted(set(int(c) for c in components))
        if any(c < 0 or c > 3 for c in comps):
            raise OptionError(f"filter components must be in 0..3, got {components}")
        n = len(comps)
        A = scipy.linalg.block_diag(*([a1] * n))
        B = np.zeros((A.shape[0], 6))
        C = np.zeros((4, A.shape[0]))
        D = np.hstack([np.eye(4), np.zeros((4, 2))])
        for i, c in enumerate(comps):
            rows = slice(i * order, (i + 1) * order)
            B[rows, c] = b1[:, 0]
            C[c, rows] = c1[0]
            D[c, c] = d1[0, 0]
        self.cutoff, self.order, self.components = cutoff, order, tuple(comps)
        super().__init__(FilterMatrices(A, B, C, D, np.zeros(A.shape[0]), np.zeros(4)))


class KalmanFilter(LinearFilter):
    """Steady-state Kalman filter on the model linearised at ``x_lin`` (default upright).

    Full-state measurements with noise covariance ``R_meas`` (4,) variances, process noise
    ``Q_proc`` (4,) variances per filter step ``dt``. Uses the applied torque of the last
    step as input. Best near the linearisation point modulo full turns (balancing; see the
    module docstring); during large swings the linear model is wrong.
    """

    name = "kalman"

    def __init__(self, params: ModelParams, dt: float,
                 R_meas: ArrayLike = (1e-6, 1e-6, 1e-2, 1e-2),
                 Q_proc: ArrayLike = (1e-8, 1e-8, 1e-4, 1e-4),
                 x_lin: ArrayLike = UPRIGHT) -> None:
        xl = np.asarray(x_lin, dtype=np.float64)
        Ac, Bc = linearize(params, xl, np.zeros(2))
        n = 4
        M = scipy.linalg.expm(np.block([[Ac, Bc], [np.zeros((2, 6))]]) * dt)
        Ad, Bd = M[:n, :n], M[:n, n:]
        Qn = np.diag(np.asarray(Q_proc, dtype=np.float64))
        Rn = np.diag(np.asarray(R_meas, dtype=np.float64))
        if Qn.shape != (4, 4) or Rn.shape != (4, 4):
            raise ShapeError("Kalman Q_proc and R_meas must each have 4 entries")
        P = scipy.linalg.solve_discrete_are(Ad.T, np.eye(n), Qn, Rn)  # prior covariance
        L = P @ np.linalg.inv(P + Rn)
        IL = np.eye(n) - L
        c = xl - Ad @ xl
        A = IL @ Ad
        B = np.hstack([L, IL @ Bd])
        e = IL @ c
        self.gain = L
        center = np.array([xl[0], xl[1], np.nan, np.nan], dtype=np.float64)
        super().__init__(FilterMatrices(A, B, A.copy(), B.copy(), e, e.copy(), center))

    def initial_state(self, x0: ArrayLike) -> FloatArray:
        """The estimate itself is the filter state: ``x0`` (4,)."""
        return np.asarray(x0, dtype=np.float64).copy()
