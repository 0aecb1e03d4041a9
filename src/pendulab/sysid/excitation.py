"""Excitation trajectories: finite Fourier series optimised for a well-conditioned regressor.

Each joint follows (Swevers et al., 1997), with ``w = 2 pi / period`` and ``l = 1..N``::

    dq_j(t) = sum_l  a_jl sin(l w t) + b_jl cos(l w t)
    q_j(t)  = q0_j + sum_l (-a_jl cos(l w t) + b_jl sin(l w t)) / (l w)

The trajectory is periodic, and :func:`design_excitation` makes it start and end at rest
(``q = start``, ``dq = ddq = 0``), so repeated periods join smoothly. The coefficients
(the best of a few SLSQP runs from seeded random ones) minimise a criterion of the stacked
regressor on one period, subject to position, velocity and torque limits (torque by
inverse dynamics of a nominal model): by default the relative standard errors the fit
would give, which needs a well-conditioned regressor *and* large contributions of every
parameter; or the bare scaled condition number, which is blind to amplitude.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.optimize import minimize

from ..dynamics import REGRESSOR_KEYS, composed_parameters, inverse_dynamics
from ..errors import OptionError
from ..params import ModelParams
from .fit import DEFAULT_FREE, parse_keys, scaled_condition, stacked_regressor
from .reference import Reference

if TYPE_CHECKING:
    from .._typing import ArrayLike, FloatArray

__all__ = ["FourierTrajectory", "ExcitationDesign", "design_excitation", "CRITERIA",
           "relative_error_factor"]

#: Design criteria: ``condition`` (scaled condition number of the regressor) and
#: ``relative`` (RMS relative standard error for unit noise, see :func:`relative_error_factor`).
CRITERIA = ("relative", "condition")
#: Most harmonics of an excitation (its SLSQP problem has 4 N coefficients).
MAX_HARMONICS = 50
#: Most random starts of one design (each is a full SLSQP run).
MAX_STARTS = 100


def _pair(value: ArrayLike, name: str) -> FloatArray:
    """``value`` as one positive value per joint (2,), or an error naming ``name``."""
    arr = np.asarray(value, dtype=np.float64).reshape(-1)
    arr = np.repeat(arr, 2) if arr.size == 1 else arr
    if arr.shape != (2,) or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise OptionError(f"{name} must be positive (one value or one per joint), got {value!r}")
    return arr


@dataclass(frozen=True)
class FourierTrajectory(Reference):
    """A finite Fourier series per joint (see the module docstring).

    ``a``, ``b`` (2, N) rad/s, offset ``q0`` (2,) rad, ``period`` in s.
    """

    period: float
    a: FloatArray
    b: FloatArray
    q0: FloatArray

    def __post_init__(self) -> None:
        if not (np.isfinite(self.period) and self.period > 0):
            raise OptionError(f"period must be positive, got {self.period} s")
        a, b = (np.atleast_2d(np.asarray(v, dtype=np.float64)) for v in (self.a, self.b))
        if a.shape != b.shape or a.shape[0] != 2 or a.shape[1] < 1:
            raise OptionError(f"a and b must both have shape (2, N), got {a.shape}, {b.shape}")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "q0", np.asarray(self.q0, dtype=np.float64).reshape(2))

    @property
    def duration(self) -> float:
        """One period in s."""
        return self.period

    @property
    def harmonics(self) -> int:
        """Number of harmonics N."""
        return int(self.a.shape[1])

    @property
    def frequencies(self) -> FloatArray:
        """Frequencies of the harmonics in Hz, (N,)."""
        return np.arange(1, self.harmonics + 1) / self.period

    def evaluate(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Positions, velocities and accelerations at times ``t`` (n,): three (n, 2) arrays."""
        ts = np.asarray(t, dtype=np.float64).reshape(-1)
        lw = 2.0 * np.pi / self.period * np.arange(1, self.harmonics + 1)
        s, c = np.sin(np.outer(ts, lw)), np.cos(np.outer(ts, lw))
        q = self.q0 + (-c @ (self.a / lw).T + s @ (self.b / lw).T)
        dq = s @ self.a.T + c @ self.b.T
        ddq = c @ (self.a * lw).T - s @ (self.b * lw).T
        return q, dq, ddq

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready coefficients."""
        return {"period": self.period, "a": self.a.tolist(), "b": self.b.tolist(),
                "q0": self.q0.tolist()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> FourierTrajectory:
        """Inverse of :meth:`to_dict`."""
        return cls(float(data["period"]), data["a"], data["b"], data["q0"])

    @classmethod
    def at_rest(cls, period: float, coeffs: ArrayLike,
                start: ArrayLike = (0.0, 0.0)) -> FourierTrajectory:
        """A trajectory that starts (and ends) at rest at ``start`` (2,) rad.

        ``coeffs`` (2, 2 (N - 1)) are the free coefficients ``[a_2..a_N, b_2..b_N]`` per
        joint; ``a_1``, ``b_1`` and ``q0`` follow from ``q(0) = start``, ``dq(0) = ddq(0) = 0``.
        """
        cf = np.asarray(coeffs, dtype=np.float64).reshape(2, -1)
        m = cf.shape[1] // 2
        a_rest, b_rest = cf[:, :m], cf[:, m:]
        harm = np.arange(2, m + 2)
        a = np.hstack([-(a_rest * harm).sum(axis=1, keepdims=True), a_rest])
        b = np.hstack([-b_rest.sum(axis=1, keepdims=True), b_rest])
        lw = 2.0 * np.pi / period * np.arange(1, m + 2)
        q0 = np.asarray(start, dtype=np.float64) + (a / lw).sum(axis=1)
        return cls(period, a, b, q0)


@dataclass
class ExcitationDesign:
    """Result of :func:`design_excitation`.

    The ``trajectory``, the scaled ``condition_number`` of its regressor for the ``free``
    parameters, the ``limits`` and the ``peaks`` reached (each ``{"q", "dq", "tau"}`` ->
    (2,) lists, rad, rad/s, N m), and the optimiser's report.
    """

    trajectory: FourierTrajectory
    condition_number: float
    free: tuple[str, ...]
    criterion: str
    objective: float
    limits: dict[str, list[float]]
    peaks: dict[str, list[float]]
    success: bool
    message: str
    seed: int | None
    iterations: int = 0
    #: Objective of the chosen start at its start, after every SLSQP iteration and after
    #: the final scaling into the limits (its last entry is ``objective``).
    history: list[float] = field(default_factory=list, repr=False)
    #: Random starts the design is the best of.
    starts: int = 1

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (with the coefficients)."""
        return {"trajectory": self.trajectory.to_dict(),
                "condition_number": self.condition_number, "free": list(self.free),
                "criterion": self.criterion, "objective": self.objective,
                "limits": self.limits, "peaks": self.peaks, "success": self.success,
                "message": self.message, "seed": self.seed, "iterations": self.iterations,
                "starts": self.starts}


def relative_error_factor(A: FloatArray, nominal: FloatArray) -> float:
    """RMS over parameters of ``std_error / |nominal|`` for unit torque noise, times sqrt(rows).

    ``A`` (m, k) is a stacked regressor, ``nominal`` (k,) the expected values (zeros count
    as 1). Small when the columns are well conditioned *and* every parameter's torque
    contribution is large compared with the noise (an A-optimal, relative criterion).
    """
    scale = np.where(nominal != 0, np.abs(nominal), 1.0)
    W = A * scale
    try:
        cov = np.linalg.inv(W.T @ W)
    except np.linalg.LinAlgError:
        return 1e12
    return float(min(np.sqrt(max(np.mean(np.diag(cov)), 0.0) * A.shape[0]), 1e12))


class _Problem:
    """Objective and constraints of the excitation design on a time grid."""

    def __init__(self, params: ModelParams, period: float, harmonics: int,
                 free: tuple[str, ...], start: FloatArray, limits: dict[str, FloatArray],
                 n_grid: int, criterion: str) -> None:
        self.params, self.period, self.free, self.start = params, period, free, start
        self.limits, self.criterion = limits, criterion
        comp = dict(zip(REGRESSOR_KEYS, composed_parameters(params), strict=True))
        self.nominal = np.array([comp[k] for k in free])
        self.n_coef = 4 * (harmonics - 1)
        t = np.arange(n_grid) * period / n_grid
        self.t = t
        # q - start and dq are linear in the free coefficients: tabulate the maps
        basis = [self.traj(e).evaluate(t) for e in np.eye(self.n_coef)]
        self.Pq = np.stack([b[0] - start for b in basis], axis=-1)  # (n, 2, n_coef)
        self.Pdq = np.stack([b[1] for b in basis], axis=-1)

    def traj(self, c: FloatArray) -> FourierTrajectory:
        """The trajectory of the free coefficients ``c`` (n_coef,)."""
        return FourierTrajectory.at_rest(self.period, np.reshape(c, (2, -1)), self.start)

    def regressor(self, c: FloatArray) -> FloatArray:
        """Stacked regressor of the free parameters on the design grid."""
        q, dq, ddq = self.traj(c).evaluate(self.t)
        return stacked_regressor(self.params, np.hstack([q, dq]), ddq, self.free)

    def condition(self, c: FloatArray) -> float:
        """Scaled condition number of the regressor."""
        return scaled_condition(self.regressor(c))

    def objective(self, c: FloatArray) -> float:
        """log10 of the design criterion."""
        A = self.regressor(c)
        if self.criterion == "condition":
            return float(np.log10(min(scaled_condition(A), 1e12)))
        return float(np.log10(relative_error_factor(A, self.nominal)))

    def torque(self, c: FloatArray, t: FloatArray | None = None) -> FloatArray:
        """Inverse-dynamics torques (n, 2) N m on ``t`` (default the design grid)."""
        q, dq, ddq = self.traj(c).evaluate(self.t if t is None else t)
        return inverse_dynamics(self.params, np.hstack([q, dq]), ddq)

    def constraints(self) -> list[dict[str, Any]]:
        """SLSQP inequality constraints: position, velocity (linear) and torque limits."""
        out: list[dict[str, Any]] = []
        for P, key in ((self.Pq, "q"), (self.Pdq, "dq")):
            lim = self.limits[key] - (self.start if key == "q" else 0.0)
            lim_lo = self.limits[key] + (self.start if key == "q" else 0.0)
            G = P.reshape(-1, self.n_coef)
            hi, lo = np.tile(lim, len(self.t)), np.tile(lim_lo, len(self.t))
            out.append({"type": "ineq", "fun": lambda c, G=G, hi=hi: hi - G @ c,
                        "jac": lambda c, G=G: -G})
            out.append({"type": "ineq", "fun": lambda c, G=G, lo=lo: lo + G @ c,
                        "jac": lambda c, G=G: G})
        def torque_room(c: FloatArray) -> FloatArray:
            tau = self.torque(c)
            return np.concatenate([(self.limits["tau"] - tau).ravel(),
                                   (self.limits["tau"] + tau).ravel()])

        out.append({"type": "ineq", "fun": torque_room})
        return out

    def peaks(self, c: FloatArray, t: FloatArray) -> dict[str, FloatArray]:
        """Peaks of ``|q|``, ``|dq|``, ``|tau|`` (2,) on the times ``t``."""
        q, dq, _ = self.traj(c).evaluate(t)
        return {"q": np.abs(q).max(axis=0), "dq": np.abs(dq).max(axis=0),
                "tau": np.abs(self.torque(c, t)).max(axis=0)}

    def excess(self, c: FloatArray, t: FloatArray) -> float:
        """Largest ratio peak / limit over q, dq and tau (<= 1 is feasible)."""
        pk = self.peaks(c, t)
        return max(float((pk[k] / self.limits[k]).max()) for k in ("q", "dq", "tau"))

    def shrink(self, c: FloatArray, t: FloatArray, target: float = 1.0) -> FloatArray:
        """Scale ``c`` down until the peaks on ``t`` are within ``target`` of the limits."""
        for _ in range(200):
            ratio = self.excess(c, t)
            if ratio <= target:
                return c
            c = c * min(0.98, target / ratio)
        raise OptionError("cannot meet the excitation limits; raise tau_max or check "
                          "that start lies within q_max")


def design_excitation(params: ModelParams, *, period: float = 10.0, harmonics: int = 5,
                      q_max: ArrayLike = (1.5, 2.0), dq_max: ArrayLike = (6.0, 10.0),
                      tau_max: ArrayLike | None = None,
                      free: str | Sequence[str] = DEFAULT_FREE,
                      start: ArrayLike = (0.0, 0.0),
                      criterion: str = "relative", seed: int | None = 0, maxiter: int = 100,
                      starts: int = 3, n_grid: int | None = None) -> ExcitationDesign:
    """Optimise a Fourier excitation for identifying ``free`` on the model ``params``.

    Parameters
    ----------
    params : ModelParams
        Nominal model (for the regressor and the inverse-dynamics torque).
    period : float
        Period in s (lowest frequency ``1 / period`` Hz).
    harmonics : int
        Number of harmonics N >= 2.
    q_max, dq_max, tau_max : float or array_like, shape (2,)
        Limits of ``|q|`` (rad), ``|dq|`` (rad/s) and ``|tau|`` (N m), one value or one
        per joint (default ``tau_max``: half the model's torque limits).
    free : str or sequence of str
        Parameters whose regressor columns should be well conditioned.
    start : array_like, shape (2,)
        Rest position (rad) where the trajectory starts and ends.
    criterion : {"relative", "condition"}
        The design criterion (:data:`CRITERIA`).
    seed : int or None
        Seed of the random initial coefficients (same seed, same trajectory).
    maxiter : int
        SLSQP iterations of each start.
    starts : int
        Random starts (drawn one after the other from ``seed``); the design is the best
        of them. The criterion has many local minima, so one start can end far from the
        best (e.g. at 10^3.46 instead of 10^2.72 for M1's default design).
    n_grid : int, optional
        Time samples of the period for the design (default ``40 N``); the limits are
        re-checked on a grid four times finer.
    """
    if not (np.isfinite(period) and period > 0):
        raise OptionError(f"period must be a positive number of seconds, got {period}")
    if int(harmonics) != harmonics or not 2 <= harmonics <= MAX_HARMONICS:
        raise OptionError(f"harmonics must be an integer >= 2 and <= {MAX_HARMONICS}, "
                          f"got {harmonics}")
    n_harm = int(harmonics)
    limits = {"q": _pair(q_max, "q_max"), "dq": _pair(dq_max, "dq_max"),
              "tau": _pair(0.5 * params.torque_limit if tau_max is None else tau_max,
                           "tau_max")}
    rest = np.asarray(start, dtype=np.float64).reshape(2)
    if np.any(np.abs(rest) >= limits["q"]):
        raise OptionError(f"start {rest} must lie inside q_max {limits['q']}")
    names = parse_keys(free, "free parameters")
    if not names:
        raise OptionError("no free parameters to excite")
    n_t = 40 * n_harm if n_grid is None else int(n_grid)
    if criterion not in CRITERIA:
        raise OptionError(f"criterion must be one of {CRITERIA}, got {criterion!r}")
    problem = _Problem(params, float(period), n_harm, names, rest, limits, n_t, criterion)
    fine = np.arange(4 * n_t) * period / (4 * n_t)

    if int(starts) != starts or not 1 <= starts <= MAX_STARTS:
        raise OptionError(f"starts must be an integer >= 1 and <= {MAX_STARTS}, got {starts}")
    rng = np.random.default_rng(seed)
    runs = [_optimise(problem, problem.shrink(rng.standard_normal(problem.n_coef), problem.t,
                                              target=0.5), fine, int(maxiter))
            for _ in range(int(starts))]
    c, sol, history = min(runs, key=lambda run: run[2][-1])  # ties: the first start
    traj = problem.traj(c)
    return ExcitationDesign(
        trajectory=traj, condition_number=problem.condition(c), free=names,
        criterion=criterion, objective=problem.objective(c),
        limits={k: v.tolist() for k, v in limits.items()},
        peaks={k: v.tolist() for k, v in problem.peaks(c, fine).items()},
        success=bool(sol.success), message=str(sol.message), seed=seed,
        iterations=int(sol.nit), history=history, starts=int(starts))


def _optimise(problem: _Problem, c0: FloatArray, fine: FloatArray, maxiter: int
              ) -> tuple[FloatArray, Any, list[float]]:
    """One SLSQP run from ``c0``: ``(coefficients, scipy result, objective history)``.

    The gradient is by central differences: the criterion has many local minima, and
    forward differences (error of the order of the step) ended runs early at a "positive
    directional derivative" in a minimum that depended on the machine's floating point.
    The result is scaled into the limits on the ``fine`` grid; the history ends with its
    objective (never above the start's).
    """
    history = [problem.objective(c0)]
    sol = minimize(problem.objective, c0, jac="3-point", method="SLSQP",
                   constraints=problem.constraints(),
                   options={"maxiter": maxiter, "ftol": 1e-6},
                   callback=lambda c: history.append(problem.objective(c)))
    c = sol.x if np.all(np.isfinite(sol.x)) else c0
    if problem.objective(c) > problem.objective(c0):
        c = c0
    c = problem.shrink(c, fine)
    history.append(problem.objective(c))
    return c, sol, history
