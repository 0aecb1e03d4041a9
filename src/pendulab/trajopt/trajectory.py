"""The :class:`Trajectory` result: a nominal state/input trajectory with optional gains.

Layout: one row per knot, like the CSV of SPEC.md 11. ``t`` (n,), ``X`` (n, 4), ``U`` (n, 2),
``K`` (n, 2, 4), ``k`` (n, 2), with n = N + 1 for N steps. ``U[i]``, ``K[i]``, ``k[i]`` act on
``[t_i, t_{i+1})``; the last row holds the input and gains after the end (an iLQR solution
repeats its last input and gains there).

Gain convention (the community's, so their files load unchanged):
``u = U_i + K_i (x - X_i)``, angle errors wrapped, i.e. ``K`` is the *negative* of an LQR
gain in ``u = -K x``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._typing import ArrayLike
from ..errors import DataFormatError, ShapeError
from ..io.csv import GROUPS, check_time, group, read_csv, write_csv

__all__ = ["Trajectory", "TRAJECTORY_COLUMNS"]

#: Columns every trajectory CSV must have.
TRAJECTORY_COLUMNS = ("time", "pos1", "pos2", "vel1", "vel2", "tau1", "tau2")
#: Relative tolerance on equal time steps when reading (files print about 6 digits).
_UNIFORM_RTOL = 1e-3


def _array(value: ArrayLike, shape: tuple[int, ...], name: str) -> np.ndarray:
    arr = np.array(value, dtype=np.float64)
    if arr.shape != shape:
        raise ShapeError(f"Trajectory.{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise DataFormatError(f"Trajectory.{name} contains non-finite values")
    return arr


@dataclass
class Trajectory:
    """A nominal trajectory (SI units: s, rad, rad/s, N m).

    Attributes
    ----------
    t : ndarray, shape (n,)
        Strictly increasing, uniform times (s).
    X : ndarray, shape (n, 4)
        States ``[q1, q2, dq1, dq2]`` (rad, rad/s).
    U : ndarray, shape (n, 2)
        Torques (N m); ``U[i]`` is held on ``[t_i, t_{i+1})``.
    K, k : ndarray, shape (n, 2, 4) and (n, 2), or None
        Feedback gains and feed-forward of the last iLQR backward pass (``None`` when
        unknown): ``u = U_i + K_i (x - X_i)``.
    cost_history : ndarray, shape (iterations + 1,)
        Cost after each iteration (empty for loaded files).
    converged : bool
        Whether the optimiser met its stopping criterion.
    metadata : dict
        Free-form information (solver, model name, weights, timing).
    """

    t: np.ndarray
    X: np.ndarray
    U: np.ndarray
    K: np.ndarray | None = None
    k: np.ndarray | None = None
    cost_history: np.ndarray = field(default_factory=lambda: np.zeros(0))
    converged: bool = False
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = np.array(self.t, dtype=np.float64)
        if t.ndim != 1:
            raise ShapeError(f"Trajectory.t must be one-dimensional, got shape {t.shape}")
        n = t.shape[0]
        check_time(t, "Trajectory.t", uniform=True, rtol=_UNIFORM_RTOL)
        self.t = t
        self.X = _array(self.X, (n, 4), "X")
        self.U = _array(self.U, (n, 2), "U")
        if self.K is not None:
            self.K = _array(self.K, (n, 2, 4), "K")
        if self.k is not None:
            self.k = _array(self.k, (n, 2), "k")
        self.cost_history = np.asarray(self.cost_history, dtype=np.float64).reshape(-1)

    # --- derived ----------------------------------------------------------------------
    @property
    def n_steps(self) -> int:
        """Number of steps N (knots minus one)."""
        return self.t.shape[0] - 1

    @property
    def dt(self) -> float:
        """Time step (s)."""
        return float((self.t[-1] - self.t[0]) / self.n_steps)

    @property
    def duration(self) -> float:
        """``t[-1] - t[0]`` (s)."""
        return float(self.t[-1] - self.t[0])

    @property
    def cost(self) -> float:
        """Final cost (NaN-free: ``inf`` when unknown)."""
        return float(self.cost_history[-1]) if self.cost_history.size else float("inf")

    @property
    def has_gains(self) -> bool:
        """Whether ``K`` is known."""
        return self.K is not None

    def index(self, t: float) -> int:
        """Index of the knot whose interval holds ``t`` (clamped to ``[0, n-1]``)."""
        i = int(np.floor((t - self.t[0]) / self.dt + 1e-9))
        return min(max(i, 0), self.n_steps)

    # --- files ------------------------------------------------------------------------
    def to_csv(self, path: str | os.PathLike) -> Path:
        """Write the SPEC.md 11 CSV (time, pos, vel, tau and the gains when known)."""
        columns = {"time": self.t, "x": self.X, "u": self.U}
        if self.K is not None:
            columns["K"] = self.K.reshape(-1, 8)
            columns["k"] = self.k if self.k is not None else np.zeros((self.t.size, 2))
        return write_csv(path, columns)

    @classmethod
    def from_csv(cls, path: str | os.PathLike) -> Trajectory:
        """Read a trajectory CSV (ours or the community's: gains optional, extra columns ignored).

        Raises :class:`DataFormatError` for missing columns or non-uniform time.
        """
        cols = read_csv(path, required=TRAJECTORY_COLUMNS)
        check_time(cols["time"], str(path), uniform=True, rtol=_UNIFORM_RTOL)
        gains = [c for c in GROUPS["K"] + GROUPS["k"] if c in cols]
        if gains and len(gains) != len(GROUPS["K"] + GROUPS["k"]):
            missing = [c for c in GROUPS["K"] + GROUPS["k"] if c not in cols]
            raise DataFormatError(f"{path}: incomplete gains, missing columns {missing}")
        K = group(cols, "K", required=False)
        k = group(cols, "k", required=False)
        return cls(t=cols["time"], X=group(cols, "x"), U=group(cols, "u"),
                   K=None if K is None else K.reshape(-1, 2, 4), k=k,
                   metadata={"source": str(path)})
