"""Unscented Kalman filter on the pendulum's own nonlinear dynamics.

Not an affine system, so :func:`pendulab.sim.simulate` runs it in its Python filter stage
(the Python loop); on the rig it runs through :class:`pendulab.control.Filtered`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numba
import numpy as np

from ..dynamics.angles import wrap_to_pi
from ..dynamics.integrators import rk4
from ..errors import ConvergenceError, OptionError, ShapeError

if TYPE_CHECKING:
    from .._typing import ArrayLike, FloatArray
    from ..params import ModelParams

__all__ = ["UnscentedKalmanFilter"]


@numba.njit(cache=True)
def _propagate(pv: tuple[float, ...], sigma: FloatArray, u1: float, u2: float, h: float,
               substeps: int) -> None:
    """Advance each row of ``sigma`` (m, 4) by ``substeps`` RK4 steps of ``h`` s, in place."""
    for i in range(sigma.shape[0]):
        x = (sigma[i, 0], sigma[i, 1], sigma[i, 2], sigma[i, 3])
        for _ in range(substeps):
            x = rk4(pv, x, (u1, u2), h)
        for j in range(4):
            sigma[i, j] = x[j]


def _variances(value: ArrayLike, name: str) -> FloatArray:
    """``value`` as 4 finite non-negative variances, or an error naming ``name``."""
    v = np.asarray(value, dtype=np.float64)
    if v.shape != (4,):
        raise ShapeError(f"UKF {name} must have 4 entries (variances of q1, q2, dq1, dq2), "
                         f"got shape {v.shape}")
    if not np.all(np.isfinite(v)) or np.any(v < 0):
        raise OptionError(f"UKF {name} must be finite non-negative variances, got {v}")
    return v


class UnscentedKalmanFilter:
    """Unscented Kalman filter on the model's RK4 dynamics, measuring the full state.

    Each call predicts the ``2 n + 1`` sigma points of the last estimate over ``dt`` with
    the RK4 step of the plant model (``substeps`` steps, holding the applied torque
    ``u_prev``), then corrects with the measurement of positions and velocities (as the
    simulation measures: ``y = x + noise``, a linear measurement, so the correction is the
    Kalman update of the predicted mean and covariance). The first call after ``reset``
    only corrects (its measurement is of the reset time). The estimate's angles follow the
    measured angles' turn (within pi of them).

    Parameters
    ----------
    params : ModelParams
        The model (its actuation is the plant's: ``u_prev`` is the applied torque, zero on
        a passive joint).
    dt : float
        Filter step (s), the control period.
    R_meas : array_like, shape (4,)
        Measurement noise variances of ``q1, q2`` (rad^2) and ``dq1, dq2`` ((rad/s)^2).
    Q_proc : array_like, shape (4,)
        Process noise variances added per step.
    P0 : array_like, shape (4,), optional
        Initial covariance (variances; default ``R_meas``).
    alpha, beta, kappa : float
        Spread of the sigma points (Wan and van der Merwe); the defaults give positive
        weights.
    substeps : int
        RK4 steps per filter step.
    """

    name = "ukf"

    def __init__(self, params: ModelParams, dt: float,
                 R_meas: ArrayLike = (1e-6, 1e-6, 1e-2, 1e-2),
                 Q_proc: ArrayLike = (1e-8, 1e-8, 1e-4, 1e-4), P0: ArrayLike | None = None,
                 alpha: float = 1.0, beta: float = 2.0, kappa: float = 0.0,
                 substeps: int = 1) -> None:
        if not (np.isfinite(dt) and dt > 0):
            raise OptionError(f"UKF dt must be a positive time in s, got {dt}")
        if isinstance(substeps, bool) or int(substeps) != substeps or substeps < 1:
            raise OptionError(f"UKF substeps must be a positive integer, got {substeps}")
        n = 4
        lam = alpha ** 2 * (n + kappa) - n
        if not (np.isfinite(lam) and n + lam > 0 and alpha > 0):
            raise OptionError(f"UKF sigma-point spread needs alpha > 0 and alpha^2 (4 + kappa)"
                              f" > 0, got alpha={alpha}, kappa={kappa}")
        self.params, self.dt, self.substeps = params, float(dt), int(substeps)
        self.R = np.diag(_variances(R_meas, "R_meas"))
        self.Q = np.diag(_variances(Q_proc, "Q_proc"))
        self.P0 = self.R.copy() if P0 is None else np.diag(_variances(P0, "P0"))
        self._pv = tuple(params.plant_array())
        self._scale = np.sqrt(n + lam)
        self.w_mean = np.full(2 * n + 1, 0.5 / (n + lam))
        self.w_cov = self.w_mean.copy()
        self.w_mean[0] = lam / (n + lam)
        self.w_cov[0] = lam / (n + lam) + 1.0 - alpha ** 2 + beta
        self.reset(np.zeros(4))

    def reset(self, x0: ArrayLike) -> None:
        """Start at ``x0`` (4,) with the covariance ``P0``."""
        self.x = np.asarray(x0, dtype=np.float64).reshape(4).copy()
        self.P = self.P0.copy()
        self._fresh = True

    def _predict(self, u_prev: FloatArray) -> None:
        """Move the estimate and covariance over one step holding ``u_prev`` (2,) N m."""
        try:
            root = np.linalg.cholesky(0.5 * (self.P + self.P.T))
        except np.linalg.LinAlgError:
            raise ConvergenceError("UKF covariance is not positive definite") from None
        offsets = self._scale * root.T  # rows: the columns of the matrix square root
        sigma = np.vstack([self.x, self.x + offsets, self.x - offsets])
        _propagate(self._pv, sigma, float(u_prev[0]), float(u_prev[1]),
                   self.dt / self.substeps, self.substeps)
        mean = self.w_mean @ sigma
        dev = sigma - mean
        self.x = mean
        self.P = (dev.T * self.w_cov) @ dev + self.Q

    def __call__(self, x_meas: ArrayLike, u_prev: ArrayLike = (0.0, 0.0)) -> FloatArray:
        """Estimate (4,) after the measurement ``x_meas`` (4,); ``u_prev`` (2,) N m."""
        y = np.asarray(x_meas, dtype=np.float64).reshape(4)
        if not self._fresh:
            self._predict(np.asarray(u_prev, dtype=np.float64).reshape(2))
        self._fresh = False
        innovation = y - self.x
        innovation[:2] = wrap_to_pi(innovation[:2])
        S = self.P + self.R
        K = np.linalg.solve(S.T, self.P.T).T  # P S^-1 (P, S symmetric)
        IK = np.eye(4) - K
        x = self.x + K @ innovation
        self.P = IK @ self.P @ IK.T + K @ self.R @ K.T  # Joseph form
        x[:2] = y[:2] + wrap_to_pi(x[:2] - y[:2])  # the measured angles' turn
        self.x = x
        return x.copy()
