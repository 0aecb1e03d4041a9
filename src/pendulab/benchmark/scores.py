"""Leaderboard performance criteria and scores (SPEC.md 9), as pure functions of a run.

A run is ``t`` (n,) in s, measured states ``x`` (n, 4) and commanded torques ``u`` (n, 2);
time steps may be non-uniform (real recordings): each sample ``k < n - 1`` counts for
``t[k+1] - t[k]``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..dynamics.angles import is_up
from ..errors import OptionError, ShapeError
from ..sim.result import run_success

if TYPE_CHECKING:
    from .._typing import ArrayLike, FloatArray

__all__ = ["Criteria", "performance_criteria", "score_v1", "score_v2", "score_v3", "is_up",
           "V1_WEIGHTS", "V2_NORMALISERS"]

#: v1: (weight, normaliser) per criterion.
V1_WEIGHTS = {"swingup_time": (0.2, 10.0), "max_torque": (0.1, 6.0), "energy": (0.1, 100.0),
              "integrated_torque": (0.1, 60.0), "torque_cost": (0.1, 360.0),
              "torque_smoothness": (0.2, 12.0), "velocity_cost": (0.2, 1000.0)}
#: v2 normalisers for the simulation and for the real system.
V2_NORMALISERS = {
    "simulation": {"swingup_time": 20.0, "energy": 60.0, "torque_cost": 20.0,
                   "torque_smoothness": 0.1, "velocity_cost": 400.0},
    "real": {"swingup_time": 20.0, "energy": 60.0, "torque_cost": 100.0,
             "torque_smoothness": 4.0, "velocity_cost": 400.0},
}


@dataclass(frozen=True)
class Criteria:
    """The performance criteria of one run (SPEC.md 9).

    Attributes
    ----------
    success : bool
        Up at the end, for more than the last sample, and the planned length run.
    swingup_time : float or None
        Start of the final up segment (s from the run's start); None if the run ends down.
    energy : float
        ``sum_k |(q_k+1 - q_k) u_k|`` over both joints (J).
    max_torque : float
        ``max |u|`` (N m).
    integrated_torque : float
        ``sum_k |u_k| dt_k`` over both joints (N m s).
    torque_cost : float
        ``sum_k |u_k|^2 dt_k`` (N^2 m^2 s).
    torque_smoothness : float
        Sum over the joints of the std of the torque steps (N m).
    velocity_cost : float
        ``sum_k |dq_k|^2 dt_k`` of the joint velocities (rad^2/s).
    uptime : float
        Time spent up (s).
    duration : float
        Length of the run (s).
    """

    success: bool
    swingup_time: float | None
    energy: float
    max_torque: float
    integrated_torque: float
    torque_cost: float
    torque_smoothness: float
    velocity_cost: float
    uptime: float
    duration: float

    def to_dict(self) -> dict[str, Any]:
        """The criteria as a dict."""
        return asdict(self)


def _check(t: ArrayLike, x: ArrayLike, u: ArrayLike
           ) -> tuple[FloatArray, FloatArray, FloatArray]:
    t = np.asarray(t, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    u = np.asarray(u, dtype=np.float64)
    if t.ndim != 1 or t.size < 2:
        raise ShapeError(f"t must have shape (n,) with n >= 2, got {t.shape}")
    if x.shape != (t.size, 4) or u.shape != (t.size, 2):
        raise ShapeError(f"x must be ({t.size}, 4) and u ({t.size}, 2); got {x.shape}, {u.shape}")
    if np.any(np.diff(t) <= 0):
        raise ShapeError("t must increase strictly")
    return t, x, u


def performance_criteria(t: ArrayLike, x: ArrayLike, u: ArrayLike, l1: float, l2: float,
                         t_planned: float | None = None) -> Criteria:
    """The criteria of SPEC.md 9 for a run.

    Parameters
    ----------
    t : array_like, shape (n,)
        Times (s), strictly increasing, n >= 2.
    x : array_like, shape (n, 4)
        States (rad, rad/s).
    u : array_like, shape (n, 2)
        Torques (N m).
    l1, l2 : float
        Link lengths (m) of the "up" height rule.
    t_planned : float, optional
        The planned length (s); default the run's.

    Raises
    ------
    ShapeError
        If the shapes disagree or ``t`` does not increase strictly.
    """
    t, x, u = _check(t, x, u)
    dt = np.diff(t)
    up = is_up(x, l1, l2)
    duration = float(t[-1] - t[0])
    planned = duration if t_planned is None else float(t_planned)
    swingup = None
    if up[-1]:
        down = np.flatnonzero(~up)
        start = 0 if down.size == 0 else down[-1] + 1
        swingup = float(t[start] - t[0])
    # up at the end (the final rule on the height test), for more than the last sample, and
    # the run was not cut short
    success = (run_success(up, "final") and swingup is not None and swingup < duration
               and duration >= 0.99 * planned - 1e-9)
    dq_step = np.diff(x[:, :2], axis=0)
    uk = u[:-1]
    return Criteria(
        success=bool(success),
        swingup_time=swingup,
        energy=float(np.sum(np.abs(dq_step * uk))),
        max_torque=float(np.max(np.abs(u))),
        integrated_torque=float(np.sum(np.abs(uk).sum(axis=1) * dt)),
        torque_cost=float(np.sum((uk ** 2).sum(axis=1) * dt)),
        torque_smoothness=float(np.std(np.diff(u[:, 0])) + np.std(np.diff(u[:, 1]))),
        velocity_cost=float(np.sum((x[:-1, 2:] ** 2).sum(axis=1) * dt)),
        uptime=float(np.sum(dt[up[:-1]])),
        duration=duration,
    )


def _values(c: Criteria | Mapping[str, Any]) -> dict[str, Any]:
    return c.to_dict() if isinstance(c, Criteria) else dict(c)


def score_v1(criteria: Criteria | Mapping[str, Any]) -> float:
    """``S = success (1 - sum_i w_i c_i / n_i)`` with :data:`V1_WEIGHTS`."""
    c = _values(criteria)
    if not c.get("success", True) or c.get("swingup_time") is None:
        return 0.0
    return float(1.0 - sum(w * c[k] / n for k, (w, n) in V1_WEIGHTS.items()))


def score_v2(criteria: Criteria | Mapping[str, Any],
             normalisers: str | Mapping[str, float] = "simulation") -> float:
    """``S = success (1 - 1/5 sum_i tanh(pi c_i / n_i))`` over the five v2 criteria."""
    c = _values(criteria)
    if isinstance(normalisers, str):
        if normalisers not in V2_NORMALISERS:
            raise OptionError(f"unknown normalisers {normalisers!r}; use 'simulation' or 'real'")
        normalisers = V2_NORMALISERS[normalisers]
    if not c.get("success", True) or c.get("swingup_time") is None:
        return 0.0
    terms = [np.tanh(np.pi * c[k] / n) for k, n in normalisers.items()]
    return float(1.0 - np.mean(terms))


def score_v3(uptime: float, t_final: float) -> float:
    """``S = uptime / t_final`` of the v3 run with random resets."""
    if t_final <= 0:
        raise OptionError("t_final must be positive")
    return float(uptime / t_final)
