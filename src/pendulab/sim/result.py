"""``SimResult``: the record of one simulated run, with CSV/JSON round trips."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..dynamics.angles import UPRIGHT, state_error
from ..errors import OptionError
from ..io import group, read_csv, write_csv

__all__ = ["SimResult", "DEFAULT_EPS", "SUCCESS_RULES", "run_success"]

#: Success tolerance ``|wrapped x - x*| < eps`` of the paper's benchmark.
DEFAULT_EPS = np.array([0.1, 0.1, 0.5, 0.5])
#: How a run succeeds from its goal mask: ``reached`` (at the goal at some sample: the
#: paper's benchmark, leaderboard v1) or ``final`` (at the goal at the last sample:
#: leaderboard v2 and its performance score, ``pendulab simulate`` and ``swingup``).
SUCCESS_RULES = ("reached", "final")


def run_success(inside, rule: str = "final") -> bool:
    """The one success definition of a run.

    Parameters
    ----------
    inside : (N+1,) bool, the samples at the goal (e.g. :meth:`SimResult.inside`, or the
        leaderboards' end-effector height test).
    rule : one of :data:`SUCCESS_RULES`.
    """
    inside = np.asarray(inside, dtype=bool)
    if rule == "reached":
        return bool(inside.any())
    if rule == "final":
        return bool(inside.size and inside[-1])
    raise OptionError(f"unknown success rule {rule!r}; expected one of {', '.join(SUCCESS_RULES)}")


@dataclass
class SimResult:
    """One run: times ``t`` (N+1,), true states ``x`` (N+1, 4), actuator torques ``u`` (N+1, 2)
    (without perturbation; ``u[k]`` acts on ``[t_k, t_k+1)``, the last row is what the loop
    would apply next), controller outputs ``u_con``, perturbations ``u_pert``, measured and
    estimated states ``x_meas``, ``x_est`` (all N+1 rows), ``meta`` (dt, integrator, seed,
    effects, wall time, ...) and the friction compensation ``u_fric`` (N+1, 2), part of
    ``u``, or ``None`` for a run without."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    u_con: np.ndarray
    u_pert: np.ndarray
    x_meas: np.ndarray
    x_est: np.ndarray
    meta: dict = field(default_factory=dict)
    u_fric: np.ndarray | None = None

    @property
    def final_state(self) -> np.ndarray:
        return self.x[-1].copy()

    def error(self, goal=UPRIGHT) -> np.ndarray:
        """Wrapped errors ``x - goal`` (N+1, 4)."""
        return state_error(self.x, goal)

    def inside(self, eps=DEFAULT_EPS, goal=UPRIGHT) -> np.ndarray:
        """Boolean (N+1,): state within ``eps`` of the goal (wrapped angles)."""
        return np.all(np.abs(self.error(goal)) < np.asarray(eps), axis=-1)

    def success(self, eps=DEFAULT_EPS, rule: str = "final", goal=UPRIGHT) -> bool:
        """:func:`run_success` of the run within ``eps`` of the goal under ``rule``."""
        return run_success(self.inside(eps, goal), rule)

    def reached(self, eps=DEFAULT_EPS, goal=UPRIGHT) -> bool:
        """The state came within ``eps`` of the goal at some time (paper success rule)."""
        return self.success(eps, "reached", goal)

    def ends_at(self, eps=DEFAULT_EPS, goal=UPRIGHT) -> bool:
        """The final state is within ``eps`` of the goal (leaderboard v2 success rule)."""
        return self.success(eps, "final", goal)

    def stays_from(self, eps=DEFAULT_EPS, goal=UPRIGHT) -> float | None:
        """Time from which the state stays within ``eps`` to the end, or None."""
        inside = self.inside(eps, goal)
        if not inside[-1]:
            return None
        outside = np.flatnonzero(~inside)
        return float(self.t[0] if outside.size == 0 else self.t[outside[-1] + 1])

    def to_csv(self, path: str | os.PathLike) -> Path:
        """Write the SPEC.md 11 layout (``pos/vel/tau``, ``*_meas``, ``*_filt``, ``tau_con``,
        ``tau_fric`` if compensated, ``tau_pert``)."""
        return write_csv(path, {"time": self.t, "x": self.x, "u": self.u, "x_meas": self.x_meas,
                                "x_filt": self.x_est, "tau_con": self.u_con,
                                "tau_fric": self.u_fric, "tau_pert": self.u_pert})

    @classmethod
    def from_csv(cls, path: str | os.PathLike, meta: dict | None = None) -> SimResult:
        """Read a result CSV (missing optional groups become copies of x / u / zeros)."""
        cols = read_csv(path, required=("time", "pos1", "pos2", "vel1", "vel2", "tau1", "tau2"))
        x, u = group(cols, "x"), group(cols, "u")
        opt = lambda name, default: (g if (g := group(cols, name, required=False)) is not None  # noqa: E731
                                     else default)
        return cls(t=cols["time"], x=x, u=u, u_con=opt("tau_con", u.copy()),
                   u_pert=opt("tau_pert", np.zeros_like(u)), x_meas=opt("x_meas", x.copy()),
                   x_est=opt("x_filt", x.copy()), meta=dict(meta or {}),
                   u_fric=group(cols, "tau_fric", required=False))
