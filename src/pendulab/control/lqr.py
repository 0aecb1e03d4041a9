"""LQR at the upright (SPEC.md 4.1): design functions and the controller."""

from __future__ import annotations

import numba
import numpy as np
import scipy.linalg

from .._typing import ArrayLike, FloatArray
from ..contracts import CompiledPolicy, Controller, as_state
from ..dynamics import linearize
from ..dynamics.angles import UPRIGHT, state_error, wrap_to_pi
from ..errors import OptionError, ShapeError
from ..params import ModelParams

__all__ = ["lqr", "dlqr", "riccati_residual", "LQRController", "active_input_matrix",
           "check_weights", "lqr_policy"]


def check_weights(Q: ArrayLike, R: ArrayLike, n: int, m: int, names: tuple[str, str] = ("Q", "R")
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Validated weights: ``Q`` (n, n) or its diagonal (n,); ``R`` (m, m), (m,) or a scalar.

    ``names`` are the weights' names in error messages (e.g. ``("Qf", "R")``).
    """
    qn, rn = names
    Q, R = _numbers(Q, qn), _numbers(R, rn)
    Q = np.diag(Q) if np.ndim(Q) == 1 else np.atleast_2d(Q)
    if np.ndim(R) == 0:
        R = float(R) * np.eye(m)  # one weight for every active input
    R = np.diag(np.atleast_1d(R)) if np.ndim(R) == 1 else R
    if Q.shape != (n, n):
        raise ShapeError(f"{qn} must be ({n}, {n}) or ({n},), got {Q.shape}")
    if R.shape != (m, m):
        raise ShapeError(f"{rn} must be ({m}, {m}) or ({m},) for {m} input(s), got {R.shape}")
    if not np.allclose(Q, Q.T) or np.min(np.linalg.eigvalsh(Q)) < -1e-12:
        raise OptionError(f"{qn} must be symmetric positive semi-definite")
    if not np.allclose(R, R.T) or np.min(np.linalg.eigvalsh(R)) <= 0:
        raise OptionError(f"{rn} must be symmetric positive definite")
    return Q.astype(np.float64), R.astype(np.float64)


def _numbers(value: ArrayLike, name: str) -> np.ndarray:
    """``value`` as a finite float array, or :class:`OptionError` naming ``name``."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise OptionError(f"{name} must be a number or an array of numbers, got "
                          f"{value!r}") from None
    if not np.all(np.isfinite(arr)):
        raise OptionError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def lqr(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Continuous-time LQR: ``K = R^-1 B^T S`` with S from the algebraic Riccati equation.

    ``A`` (n, n), ``B`` (n, m); weights as :func:`check_weights` takes them. Returns ``K``
    (m, n) and ``S`` (n, n).
    """
    A = np.asarray(A, dtype=np.float64)
    B = np.asarray(B, dtype=np.float64)
    Q, R = check_weights(Q, R, A.shape[0], B.shape[1])
    try:
        S = scipy.linalg.solve_continuous_are(A, B, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise OptionError(f"the Riccati equation has no stabilising solution ({exc}); "
                          "is (A, B) stabilisable and (A, Q) detectable?") from None
    K = np.linalg.solve(R, B.T @ S)
    return K, S


def dlqr(A: ArrayLike, B: ArrayLike, Q: ArrayLike,
         R: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Discrete-time LQR: ``K = (R + B^T S B)^-1 B^T S A``.

    ``A`` (n, n), ``B`` (n, m); returns ``K`` (m, n), ``S`` (n, n).
    """
    A = np.asarray(A, dtype=np.float64)
    B = np.asarray(B, dtype=np.float64)
    Q, R = check_weights(Q, R, A.shape[0], B.shape[1])
    S = scipy.linalg.solve_discrete_are(A, B, Q, R)
    K = np.linalg.solve(R + B.T @ S @ B, B.T @ S @ A)
    return K, S


def riccati_residual(A: np.ndarray, B: np.ndarray, Q: ArrayLike, R: ArrayLike,
                     S: np.ndarray) -> float:
    """Max-abs residual of ``A^T S + S A - S B R^-1 B^T S + Q`` relative to ``|Q|``.

    ``A`` (n, n), ``B`` (n, m), ``S`` (n, n).
    """
    Q, R = check_weights(Q, R, np.shape(A)[0], np.shape(B)[1])
    res = A.T @ S + S @ A - S @ B @ np.linalg.solve(R, B.T @ S) + Q
    return float(np.max(np.abs(res)) / max(1.0, np.max(np.abs(Q))))


def active_input_matrix(params: ModelParams, B: np.ndarray) -> np.ndarray:
    """Columns of ``B`` (..., 4, 2) for the active joints only."""
    return B[..., list(params.active_joints)]


@numba.njit(cache=True)
def lqr_policy(t, x, data):
    """The compiled LQR ``u = clip(-K wrap(x - goal))``: ``(u1, u2)`` (N m).

    ``data = [K (8, row-major), goal (4), limits (2)]``.
    """
    e0 = wrap_to_pi(x[0] - data[8])
    e1 = wrap_to_pi(x[1] - data[9])
    e2 = x[2] - data[10]
    e3 = x[3] - data[11]
    u1 = -(data[0] * e0 + data[1] * e1 + data[2] * e2 + data[3] * e3)
    u2 = -(data[4] * e0 + data[5] * e1 + data[6] * e2 + data[7] * e3)
    return min(max(u1, -data[12]), data[12]), min(max(u2, -data[13]), data[13])


class LQRController(Controller):
    """Saturated LQR about ``goal`` (default upright): ``u = clip(-K (x - goal))``.

    The design model is ``params`` (its actuation decides the input columns, R is
    (n_active,) or (n_active, n_active)). ``torque_limit`` (N m) defaults to the model's.
    Attributes: ``K`` (2, 4) with zero rows for passive joints, ``S`` (4, 4).
    """

    def __init__(self, params: ModelParams, Q: ArrayLike = (10.0, 10.0, 1.0, 1.0),
                 R: ArrayLike = 1.0, goal: ArrayLike = UPRIGHT,
                 torque_limit: ArrayLike | None = None) -> None:
        self.params = params
        self.robot = params.robot
        self.goal = as_state(goal, "goal")
        A, B = linearize(params, self.goal, np.zeros(2))
        active = list(params.active_joints)
        Kact, self.S = lqr(A, B[:, active], Q, R)
        self.K = np.zeros((2, 4))
        self.K[active] = Kact
        self.Q, self.R = check_weights(Q, R, 4, len(active))
        self.A, self.B = A, B
        limit = params.torque_limit if torque_limit is None else torque_limit
        self.torque_limit = np.broadcast_to(np.asarray(limit, dtype=np.float64), (2,)) * \
            params.selection

    def cost_to_go(self, x: ArrayLike) -> np.ndarray:
        """``V(x) = e^T S e`` with wrapped angle errors; ``x`` (..., 4) -> (...)."""
        e = state_error(x, self.goal)
        return np.einsum("...i,ij,...j->...", e, self.S, e)

    def __call__(self, t: float, x: ArrayLike) -> FloatArray:
        """The saturated torques (2,) (N m) in the state ``x`` (4,) (``t`` unused)."""
        e = state_error(x, self.goal)
        return np.clip(-self.K @ e, -self.torque_limit, self.torque_limit)

    def compiled(self) -> CompiledPolicy:
        """The compiled policy :func:`lqr_policy` with this controller's gains."""
        data = np.concatenate([self.K.reshape(-1), self.goal, self.torque_limit])
        return CompiledPolicy(lqr_policy, data)
