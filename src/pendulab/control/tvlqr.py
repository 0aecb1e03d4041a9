"""Time-varying LQR along a nominal trajectory (SPEC.md 4.3).

Design: linearise the RK4 step at the trajectory's dt along the nominal (exact discrete
Jacobians ``A_i = d x_{i+1} / d x_i``, ``B_i = d x_{i+1} / d u_i`` of the step that the
simulator integrates, by the chain rule through the four stages,
:func:`pendulab.trajopt.derivatives.rk4_jacobian`), then run the finite-horizon discrete
Riccati recursion backwards from ``S_N = Qf``:

``K_i = (R dt + B_i^T S_{i+1} B_i)^-1 B_i^T S_{i+1} A_i``,
``S_i = Q dt + A_i^T S_{i+1} (A_i - B_i K_i)``.

The stage weights are multiplied by dt so that the discrete cost approximates the
continuous one, ``x_N^T Qf x_N + int (x^T Q x + u^T R u) dt``, of the paper's
(continuous-time, Drake) TVLQR: the same Q, R, Qf give the same gains, and ``S_i``
approximates the continuous cost-to-go matrix S(t).

Control: ``u = u_d(t) - K(t) (x - x_d(t))`` with wrapped angle errors, saturated to the
torque limit; ``t`` clamped to the trajectory (the last knot holds ``U[-1]`` and the last
gain). ``K`` has zero rows for passive joints.
"""

from __future__ import annotations

import functools
import hashlib
import os
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numba
import numpy as np

from .._typing import ArrayLike, FloatArray
from ..contracts import CompiledPolicy, Controller
from ..dynamics.angles import UPRIGHT, state_error, wrap_to_pi
from ..errors import OptionError
from ..io.cache import cached_value
from ..params import ModelParams
from ..trajopt._kernels import linearize
from .combinators import (
    AfterTime,
    CostToGoBelow,
    Nominal,
    SwitchingController,
    call_policy,
    knot,
    load_preset,
)
from .lqr import LQRController, check_weights

if TYPE_CHECKING:
    from ..trajopt import Trajectory

__all__ = ["TVLQRController", "tvlqr_design", "tvlqr_gains", "rk4_jacobians",
           "riccati_residuals", "tvlqr_preset", "tvlqr_with_lqr"]


def rk4_jacobians(params: ModelParams, X: ArrayLike, U: ArrayLike,
                  dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact Jacobians of the RK4 step along ``X`` (N, 4), ``U`` (N, 2): (N, 4, 4), (N, 4, 2)."""
    X = np.ascontiguousarray(X, dtype=np.float64)
    U = np.ascontiguousarray(U, dtype=np.float64)
    F = np.empty((X.shape[0], 4, 6))
    linearize(tuple(params.as_array()), float(dt), X, U, F)
    return F[:, :, :4].copy(), F[:, :, 4:].copy()


def tvlqr_gains(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, Qf: np.ndarray,
                dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Finite-horizon discrete Riccati recursion (see the module docstring).

    ``A`` (N, 4, 4), ``B`` (N, 4, m) for the m active inputs, ``Q`` (4, 4), ``R`` (m, m),
    ``Qf`` (4, 4) in the continuous-cost scaling. Returns ``K`` (N, m, 4), ``S`` (N+1, 4, 4).
    """
    n_steps, m = A.shape[0], B.shape[2]
    Qd, Rd = Q * dt, R * dt
    K = np.empty((n_steps, m, 4))
    S = np.empty((n_steps + 1, 4, 4))
    S[-1] = Qf
    for i in range(n_steps - 1, -1, -1):
        SA, SB = S[i + 1] @ A[i], S[i + 1] @ B[i]
        K[i] = np.linalg.solve(Rd + B[i].T @ SB, SB.T @ A[i])
        Si = Qd + A[i].T @ (SA - SB @ K[i])
        S[i] = 0.5 * (Si + Si.T)
    return K, S


def riccati_residuals(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray,
                      K: np.ndarray, S: np.ndarray, dt: float) -> np.ndarray:
    """Relative residual of each step (N,) in the Joseph form of the recursion.

    ``S_i = Q dt + K^T R dt K + (A - B K)^T S_{i+1} (A - B K)``, with the shapes of
    :func:`tvlqr_gains` (``K`` (N, m, 4), ``S`` (N+1, 4, 4)). It vanishes only if ``K_i`` is
    the optimal gain for ``S_{i+1}`` and ``S_i`` the matching cost-to-go (a check
    independent of the recursion's own formula).
    """
    Acl = A - B @ K
    rhs = (Q * dt + np.swapaxes(K, 1, 2) @ (R * dt) @ K
           + np.swapaxes(Acl, 1, 2) @ S[1:] @ Acl)
    scale = np.maximum(1.0, np.max(np.abs(S[:-1]), axis=(1, 2)))
    return np.max(np.abs(S[:-1] - rhs), axis=(1, 2)) / scale


@numba.njit(cache=True)
def tracking_policy(t, x, data):
    """``u = clip(U_i - K_i wrap(x - x_d(t)))``.

    data = [n, t0, dt, limit1, limit2, X (n*4), U (n*2), K (n*8, row-major (2, 4))].
    """
    n = int(data[0])
    i, frac = knot(data, t)
    j = min(i + 1, n - 1)
    ox, ou, ok = 5, 5 + 4 * n, 5 + 6 * n
    e = np.empty(4)
    for c in range(4):
        xd = data[ox + 4 * i + c] + frac * (data[ox + 4 * j + c] - data[ox + 4 * i + c])
        e[c] = x[c] - xd
    e[0] = wrap_to_pi(e[0])
    e[1] = wrap_to_pi(e[1])
    u = np.empty(2)
    for r in range(2):
        acc = data[ou + 2 * i + r]
        for c in range(4):
            acc -= data[ok + 8 * i + 4 * r + c] * e[c]
        u[r] = min(max(acc, -data[3 + r]), data[3 + r])
    return u[0], u[1]


@functools.cache
def _code_digest() -> str:
    """Hash of the sources and libraries that compute a design.

    A design cached by other code is not used: this module, the trajectory and dynamics
    packages, numpy and numba.
    """
    root = Path(__file__).resolve().parent.parent
    digest = hashlib.sha256(f"{np.__version__} {numba.__version__}".encode())
    for path in [Path(__file__).resolve(), *sorted((root / "trajopt").glob("*.py")),
                 *sorted((root / "dynamics").glob("*.py"))]:
        digest.update(path.read_bytes())
    return digest.hexdigest()


def tvlqr_design(params: ModelParams, nominal: Nominal, Q: np.ndarray, R: np.ndarray,
                 Qf: np.ndarray, active: list[int],
                 cache: str | os.PathLike | None = None) -> tuple[np.ndarray, ...]:
    """The design along ``nominal``: ``A``, ``B``, ``K``, ``S``.

    ``A`` (N, 4, 4), ``B`` (N, 4, m) of the ``m`` active inputs (:func:`rk4_jacobians`),
    ``K`` (N, m, 4) and ``S`` (N+1, 4, 4) (:func:`tvlqr_gains`); weights ``Q`` (4, 4),
    ``R`` (m, m), ``Qf`` (4, 4).

    With ``cache`` (a folder), the arrays are read from, or written to, a file named by a
    hash of every input (model, nominal, weights) and of the code computing them
    (:func:`_code_digest`): the same arrays, bit for bit, without compiling or loading the
    linearisation kernel (most of a first run's compile) or running the recursion
    (:func:`~pendulab.io.cache.cached_value`: atomic writes, a bounded folder, least
    recently used designs evicted).
    """
    def design() -> tuple[np.ndarray, ...]:
        A, B = rk4_jacobians(params, nominal.X[:-1], nominal.U[:-1], nominal.dt)
        B = B[:, :, active]
        K, S = tvlqr_gains(A, B, Q, R, Qf, nominal.dt)
        return A, B, K, S

    path = None
    if cache is not None:
        digest = hashlib.sha256(_code_digest().encode())
        for arr in (params.as_array(), nominal.t, nominal.X, nominal.U, Q, R, Qf,
                    np.asarray(active, dtype=np.float64)):
            a = np.ascontiguousarray(arr, dtype=np.float64)
            digest.update(f"{a.shape}".encode() + a.tobytes())
        path = Path(cache) / f"{digest.hexdigest()[:24]}.npz"
    return cached_value(path, design, _read_design, _write_design,
                        unreadable=(OSError, ValueError, KeyError, zipfile.BadZipFile))


def _read_design(path: Path) -> tuple[np.ndarray, ...]:
    """The arrays ``A``, ``B``, ``K``, ``S`` of a cached design file."""
    with np.load(path) as saved:
        return tuple(saved[k] for k in ("A", "B", "K", "S"))


def _write_design(arrays: tuple[np.ndarray, ...], path: Path) -> None:
    """Write the design ``A``, ``B``, ``K``, ``S`` to ``path`` (``.npz``)."""
    A, B, K, S = arrays
    np.savez(path, A=A, B=B, K=K, S=S)


class TVLQRController(Controller):
    """TVLQR stabilising a nominal trajectory on the design model ``params``.

    ``TVLQRController(params, traj)`` with a :class:`pendulab.trajopt.Trajectory` (or any
    object with ``t``, ``X``, ``U``), or ``TVLQRController(params, t, X, U)`` with arrays
    ``t`` (n,), ``X`` (n, 4), ``U`` (n, 2) or (n-1, 2). ``Q`` (4,) or (4, 4), ``R`` for the
    active input(s), ``Qf`` (default ``Q``); ``torque_limit`` (N m) defaults to the model's.
    ``cache``: a folder keeping the design (:func:`tvlqr_design`; default none).
    Attributes: ``K`` (n, 2, 4) (the last knot repeats the last gain), ``S`` (n, 4, 4),
    ``A``, ``B`` (n-1, 4, 4 | 2), ``nominal``, ``tracked`` (``X``, ``U``, ``K`` it applies:
    the nominal and ``K`` unless :meth:`track` replaced them).
    """

    def __init__(self, params: ModelParams, trajectory: Trajectory | ArrayLike,
                 X: ArrayLike | None = None, U: ArrayLike | None = None, *,
                 Q: ArrayLike = (1.0, 1.0, 1.0, 1.0), R: ArrayLike = 1.0,
                 Qf: ArrayLike | None = None, torque_limit: ArrayLike | None = None,
                 cache: str | os.PathLike | None = None) -> None:
        self.params = params
        self.robot = params.robot
        self.nominal = nom = Nominal.of(trajectory, X, U)
        active = list(params.active_joints)
        if not active:
            raise OptionError("TVLQR needs at least one actuated joint")
        self.Q, self.R = check_weights(Q, R, 4, len(active))
        self.Qf = self.Q if Qf is None else check_weights(Qf, R, 4, len(active), ("Qf", "R"))[0]
        limit = params.torque_limit if torque_limit is None else torque_limit
        self.torque_limit = np.broadcast_to(np.asarray(limit, dtype=np.float64), (2,)) * \
            params.selection
        if np.all(self.torque_limit[active] <= 0):
            raise OptionError(f"the torque limit of the active joint(s) is "
                              f"{self.torque_limit[active]}; TVLQR cannot act")
        self.A, self.B, Kact, self.S = tvlqr_design(params, nom, self.Q, self.R, self.Qf,
                                                    active, cache=cache)
        self.K = np.zeros((nom.n, 2, 4))
        self.K[:-1, active] = Kact
        self.K[-1] = self.K[-2]
        self.tracked = (nom.X, nom.U, self.K)
        self._data = np.concatenate([nom.header(), self.torque_limit, nom.X.reshape(-1),
                                     nom.U.reshape(-1), self.K.reshape(-1)])

    def track(self, X: ArrayLike, U: ArrayLike, K: ArrayLike) -> None:
        """Track ``X`` (n, 4), ``U`` (n, 2) N m with the gains ``K`` (n, 2, 4) instead.

        On the nominal's knots, in place of the designed ones (e.g. smoothed: the
        community's TVLQR follows cubic fits of its trajectory and gains). The design
        (``A``, ``B``, ``K``, ``S``) and :attr:`nominal` stay; :attr:`tracked` holds what
        is tracked, with the passive rows of ``K`` and the passive column of ``U`` zeroed.
        """
        n = self.nominal.n
        X, U, K = (np.asarray(a, dtype=np.float64) for a in (X, U, K))
        if X.shape != (n, 4) or U.shape != (n, 2) or K.shape != (n, 2, 4):
            raise OptionError(f"track needs X (n, 4), U (n, 2), K (n, 2, 4) with n = {n}, got "
                              f"{X.shape}, {U.shape}, {K.shape}")
        sel = self.params.selection
        self.tracked = (X, U * sel, K * sel[:, None])
        self._data = np.concatenate([self.nominal.header(), self.torque_limit,
                                     *(a.reshape(-1) for a in self.tracked)])

    def riccati_residual(self) -> float:
        """Largest relative residual of the recursion (about machine precision)."""
        K = self.K[:-1, list(self.params.active_joints)]
        return float(np.max(riccati_residuals(self.A, self.B, self.Q, self.R, K, self.S,
                                              self.nominal.dt)))

    def cost_to_go(self, t: float, x: ArrayLike) -> float:
        """``e^T S(t) e`` with the wrapped error of ``x`` (4,) to the nominal state at ``t``."""
        e = state_error(x, self.nominal.state(t))
        return float(e @ self.S[self.nominal.index(t)] @ e)

    def __call__(self, t: float, x: ArrayLike) -> FloatArray:
        """The saturated tracking torques (2,) (N m) at ``t`` (s) in the state ``x`` (4,)."""
        return call_policy(tracking_policy, t, x, self._data)

    def compiled(self) -> CompiledPolicy:
        """The compiled :func:`tracking_policy` with this controller's nominal and gains."""
        return CompiledPolicy(tracking_policy, self._data.copy())


def tvlqr_preset(robot: str) -> dict[str, Any]:
    """The paper's TVLQR weights for ``robot`` (``Q``, ``R``, ``Qf``; from presets/tvlqr.yml)."""
    entry = load_preset("tvlqr", robot)
    entry.setdefault("Qf", entry["Q"])
    return entry


def tvlqr_with_lqr(params: ModelParams, trajectory: Trajectory | ArrayLike, *,
                   lqr: LQRController | None = None, cut: float | None = None,
                   torque_limit: ArrayLike | None = None,
                   cache: str | os.PathLike | None = None,
                   **weights: ArrayLike) -> SwitchingController:
    """TVLQR along ``trajectory`` handing over to an LQR at the upright.

    Weights default to the paper preset of ``params.robot`` (keyword ``Q``, ``R``, ``Qf``
    override). The handover happens when the LQR cost-to-go drops below ``cut``, or, with
    ``cut=None``, at the end of the nominal trajectory. ``lqr`` defaults to an LQR with the
    same Q and R. A cut-based handover helps where the nominal ends outside the saturated
    LQR's basin (the acrobot on M1 with 5 N m is the tight case). ``cache``: a folder
    keeping the TVLQR design (:func:`tvlqr_design`).
    """
    w = tvlqr_preset(params.robot) | weights
    tv = TVLQRController(params, trajectory, Q=w["Q"], R=w["R"], Qf=w["Qf"],
                         torque_limit=torque_limit, cache=cache)
    if lqr is None:
        lqr = LQRController(params, Q=w["Q"], R=w["R"], goal=UPRIGHT, torque_limit=torque_limit)
    cond = AfterTime(tv.nominal.t_end) if cut is None else CostToGoBelow(lqr, cut)
    return SwitchingController(tv, lqr, cond)
