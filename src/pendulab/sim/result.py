"""``SimResult``: the record of one simulated run, with CSV/JSON round trips."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ..dynamics.angles import UPRIGHT, state_error
from ..errors import OptionError
from ..io import group, read_csv, write_csv

if TYPE_CHECKING:
    from .._typing import ArrayLike, FloatArray

__all__ = ["SimResult", "DEFAULT_EPS", "SUCCESS_RULES", "run_success"]

#: Success tolerance ``|wrapped x - x*| < eps`` of the paper's benchmark.
DEFAULT_EPS = np.array([0.1, 0.1, 0.5, 0.5])
#: How a run succeeds from its goal mask: ``reached`` (at the goal at some sample: the
#: paper's benchmark, leaderboard v1) or ``final`` (at the goal at the last sample:
#: leaderboard v2 and its performance score, ``pendulab simulate`` and ``swingup``).
SUCCESS_RULES = ("reached", "final")


def run_success(inside: ArrayLike, rule: str = "final") -> bool:
    """The one success definition of a run.

    Parameters
    ----------
    inside : array_like of bool, shape (N+1,)
        The samples at the goal (e.g. :meth:`SimResult.inside`, or the leaderboards'
        end-effector height test).
    rule : str
        One of :data:`SUCCESS_RULES`.

    Returns
    -------
    bool
        ``reached``: some sample is inside; ``final``: the last one is.

    Raises
    ------
    OptionError
        If ``rule`` is unknown.
    """
    inside = np.asarray(inside, dtype=bool)
    if rule == "reached":
        return bool(inside.any())
    if rule == "final":
        return bool(inside.size and inside[-1])
    raise OptionError(f"unknown success rule {rule!r}; expected one of {', '.join(SUCCESS_RULES)}")


@dataclass
class SimResult:
    """The record of one run; all arrays have N+1 rows, one per sample time.

    Parameters
    ----------
    t : ndarray, shape (N+1,)
        Sample times (s).
    x : ndarray, shape (N+1, 4)
        True states ``[q1, q2, dq1, dq2]`` (rad, rad/s).
    u : ndarray, shape (N+1, 2)
        Actuator torques (N m), without the perturbation; ``u[k]`` acts on
        ``[t_k, t_k+1)``, the last row is what the loop would apply next.
    u_con : ndarray, shape (N+1, 2)
        Controller outputs (N m).
    u_pert : ndarray, shape (N+1, 2)
        External perturbation torques (N m).
    x_meas, x_est : ndarray, shape (N+1, 4)
        Measured and estimated (filtered) states (rad, rad/s).
    meta : dict
        Run description: dt, integrator, seed, effects, wall time, ...
    u_fric : ndarray, shape (N+1, 2), or None
        The friction compensation (N m), part of ``u``; ``None`` for a run without.
    """

    t: FloatArray
    x: FloatArray
    u: FloatArray
    u_con: FloatArray
    u_pert: FloatArray
    x_meas: FloatArray
    x_est: FloatArray
    meta: dict[str, Any] = field(default_factory=dict)
    u_fric: FloatArray | None = None

    @property
    def final_state(self) -> FloatArray:
        """A copy of the last state ``x[-1]`` (4,)."""
        return self.x[-1].copy()

    def error(self, goal: ArrayLike = UPRIGHT) -> FloatArray:
        """Wrapped errors ``x - goal`` (N+1, 4) (rad, rad/s)."""
        return state_error(self.x, goal)

    def inside(self, eps: ArrayLike = DEFAULT_EPS, goal: ArrayLike = UPRIGHT
               ) -> npt.NDArray[np.bool_]:
        """Boolean (N+1,): state within ``eps`` (4,) of the goal (4,) (wrapped angles)."""
        return np.all(np.abs(self.error(goal)) < np.asarray(eps), axis=-1)

    def success(self, eps: ArrayLike = DEFAULT_EPS, rule: str = "final",
                goal: ArrayLike = UPRIGHT) -> bool:
        """:func:`run_success` of the run within ``eps`` of the goal under ``rule``."""
        return run_success(self.inside(eps, goal), rule)

    def reached(self, eps: ArrayLike = DEFAULT_EPS, goal: ArrayLike = UPRIGHT) -> bool:
        """The state came within ``eps`` of the goal at some time (paper success rule)."""
        return self.success(eps, "reached", goal)

    def ends_at(self, eps: ArrayLike = DEFAULT_EPS, goal: ArrayLike = UPRIGHT) -> bool:
        """The final state is within ``eps`` of the goal (leaderboard v2 success rule)."""
        return self.success(eps, "final", goal)

    def stays_from(self, eps: ArrayLike = DEFAULT_EPS, goal: ArrayLike = UPRIGHT
                   ) -> float | None:
        """Time (s) from which the state stays within ``eps`` to the end, or None."""
        inside = self.inside(eps, goal)
        if not inside[-1]:
            return None
        outside = np.flatnonzero(~inside)
        return float(self.t[0] if outside.size == 0 else self.t[outside[-1] + 1])

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write the run as a CSV in the SPEC.md 11 layout and return its path.

        Columns: ``pos/vel/tau``, ``*_meas``, ``*_filt``, ``tau_con``, ``tau_fric`` if
        compensated, ``tau_pert``.
        """
        return write_csv(path, {"time": self.t, "x": self.x, "u": self.u, "x_meas": self.x_meas,
                                "x_filt": self.x_est, "tau_con": self.u_con,
                                "tau_fric": self.u_fric, "tau_pert": self.u_pert})

    @classmethod
    def from_csv(cls, path: str | os.PathLike[str], meta: dict[str, Any] | None = None
                 ) -> SimResult:
        """Read a result CSV (missing optional groups become copies of x / u / zeros)."""
        cols = read_csv(path, required=("time", "pos1", "pos2", "vel1", "vel2", "tau1", "tau2"))
        x, u = group(cols, "x"), group(cols, "u")
        opt = lambda name, default: (g if (g := group(cols, name, required=False)) is not None  # noqa: E731
                                     else default)
        return cls(t=cols["time"], x=x, u=u, u_con=opt("tau_con", u.copy()),
                   u_pert=opt("tau_pert", np.zeros_like(u)), x_meas=opt("x_meas", x.copy()),
                   x_est=opt("x_filt", x.copy()), meta=dict(meta or {}),
                   u_fric=group(cols, "tau_fric", required=False))
