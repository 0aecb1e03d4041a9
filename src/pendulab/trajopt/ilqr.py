"""iLQR trajectory optimisation (SPEC.md 4.2) on the compiled core of :mod:`._kernels`.

Algorithm: RK4 discretisation with exact step derivatives; control-limited backward pass
(box QP per stage, free-set feedback gains, Tassa et al. 2014); Levenberg-Marquardt
regularisation ``Quu + mu diag(Quu)``, decreased after each accepted step and increased
after a failure; backtracking line search on the feedback rollout with an Armijo-type
acceptance test against the expected reduction. Stopping: the accepted (or expected)
cost reduction falls below ``atol + rtol |J|``.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np

from .._typing import ArrayLike, FloatArray
from ..errors import ConvergenceError, OptionError, ShapeError
from . import _community
from . import _kernels as kn
from .problem import TrajOptProblem
from .trajectory import Trajectory

__all__ = ["ILQROptions", "ilqr", "problem_arrays", "STATUS", "SOLVERS", "check_community"]

#: The solvers of :attr:`ILQROptions.solver` and their codes in the compiled core.
SOLVERS = {"pendulab": kn.SOLVER_PENDULAB, "community": kn.SOLVER_COMMUNITY}

#: Names of the solver's status codes.
STATUS = {kn.ST_MAX_ITER: "max_iter", kn.ST_CONVERGED: "converged",
          kn.ST_REG_LIMIT: "regularisation_limit", kn.ST_NONFINITE: "non_finite"}


@dataclass(frozen=True)
class ILQROptions:
    """Solver settings.

    max_iter : iterations (backward pass + line search) at most.
    rtol, atol : stop when the cost reduction is below ``atol + rtol |J|``.
    mu_init, mu_min, mu_max : dimensionless regularisation ``Quu + mu diag(Quu)``;
        reaching ``mu_max`` stops the solver.
    mu_up, mu_down : factors applied after a failed / an accepted iteration.
    ls_steps, ls_decay : line-search trials ``alpha = ls_decay^j``, ``j < ls_steps``.
    ls_accept : accept when the reduction exceeds this fraction of the expected one.
    solver : ``"pendulab"`` (the algorithm above) or ``"community"``: the community's iLQR
        (:mod:`._community`: one input, limits clipped in the dynamics, additive
        regularisation ``Quu + mu`` scaled by ``mu_down`` / ``mu_up`` (their 0.7 / 2), the
        full step always taken, stop when the expected reduction is below ``atol``; the
        line-search settings and ``rtol`` unused).
    """

    max_iter: int = 500
    rtol: float = 1e-4
    atol: float = 0.0
    mu_init: float = 1e-3
    mu_min: float = 1e-8
    mu_max: float = 1e10
    mu_up: float = 10.0
    mu_down: float = 0.3
    ls_steps: int = 12
    ls_decay: float = 0.5
    ls_accept: float = 1e-4
    solver: str = "pendulab"

    def __post_init__(self) -> None:
        if self.solver not in SOLVERS:
            raise OptionError(f"solver must be one of {', '.join(SOLVERS)}, got "
                              f"{self.solver!r}")
        for name in ("max_iter", "ls_steps"):
            value = getattr(self, name)
            if not (np.isfinite(value) and int(value) == value and value >= 1):
                raise OptionError(f"{name} must be a positive integer, got {value!r}")
            object.__setattr__(self, name, int(value))  # 100.0 from YAML: 100
        if not (self.rtol >= 0 and self.atol >= 0 and np.isfinite(self.rtol)
                and np.isfinite(self.atol)):
            raise OptionError(f"rtol and atol must be finite and >= 0, got {self.rtol}, "
                              f"{self.atol}")
        if not 0 < self.mu_min <= self.mu_init <= self.mu_max:
            raise OptionError("need 0 < mu_min <= mu_init <= mu_max, got "
                              f"{self.mu_min}, {self.mu_init}, {self.mu_max}")
        if not (self.mu_up > 1 and 0 < self.mu_down < 1 and 0 < self.ls_decay < 1):
            raise OptionError("need mu_up > 1, 0 < mu_down < 1 and 0 < ls_decay < 1")
        if not 0 <= self.ls_accept < 1:
            raise OptionError(f"ls_accept must be in [0, 1), got {self.ls_accept}")

    def as_array(self) -> np.ndarray:
        """The ``opts`` vector of the compiled core."""
        o = np.zeros(kn.N_OPTS)
        o[kn.O_MAX_ITER] = self.max_iter
        o[kn.O_RTOL], o[kn.O_ATOL] = self.rtol, self.atol
        o[kn.O_MU0], o[kn.O_MU_MIN], o[kn.O_MU_MAX] = self.mu_init, self.mu_min, self.mu_max
        o[kn.O_MU_UP], o[kn.O_MU_DOWN] = self.mu_up, self.mu_down
        o[kn.O_LS_STEPS], o[kn.O_LS_DECAY] = self.ls_steps, self.ls_decay
        o[kn.O_LS_ACCEPT] = self.ls_accept
        o[kn.O_SOLVER] = SOLVERS[self.solver]
        return o


def check_community(pv: np.ndarray, lo: np.ndarray, hi: np.ndarray, Wx: np.ndarray,
                    Wu: np.ndarray, We: np.ndarray) -> None:
    """Raise :class:`OptionError` unless the community solver can take the problem.

    It needs one actuated input with a nonzero range (``pv`` (19,), bounds ``lo``, ``hi``
    (2,) N m), diagonal weights ``Wx`` (2, 2, 4, 4) and ``Wu`` (2, 2, 2), and no energy
    terms (``We`` (2, 2) zero).
    """
    if _community.active_input(pv, lo, hi) < 0:
        raise OptionError("solver 'community' needs exactly one actuated input (acrobot or "
                          "pendubot) with a nonzero torque limit")
    off = [W - np.einsum("...ii->...i", W)[..., None] * np.eye(W.shape[-1]) for W in (Wx, Wu)]
    if any(np.any(o != 0.0) for o in off) or np.any(We != 0.0):
        raise OptionError("solver 'community' takes diagonal weights Q, R, Qf and no "
                          "energy terms")


def problem_arrays(problem: TrajOptProblem) -> kn.Problem:
    """The compiled core's :class:`~pendulab.trajopt._kernels.Problem` for ``problem``.

    A fixed-goal problem: both cost phases are equal, all N + 1 knots track the goal.
    """
    c = problem.cost
    Wx = np.empty((2, 2, 4, 4))
    Wx[:, 0], Wx[:, 1] = c.Q, c.Qf
    Wu = np.stack([c.R, c.R])
    We = np.array([[c.energy, c.energy_final]] * 2)
    lo, hi = problem.bounds
    n = problem.N + 1
    return kn.Problem(pv=problem.params.as_array(), x0=problem.x0, dt=problem.dt,
                      Xref=np.tile(problem.goal, (n, 1)), Uref=np.zeros((n, 2)), Wx=Wx, Wu=Wu,
                      We=We, Eref=problem.goal_energy, n_track=n, scale=problem.scale, lo=lo,
                      hi=hi)


def _initial_inputs(problem: TrajOptProblem, U0: ArrayLike | None) -> FloatArray:
    n = problem.N + 1
    U = np.zeros((n, 2))
    if U0 is None:
        return U
    U0 = np.asarray(U0, dtype=np.float64)
    if U0.ndim == 1 and U0.shape[0] in (problem.N, n):
        U0 = np.outer(U0, problem.params.selection)
    if U0.shape not in ((problem.N, 2), (n, 2)):
        raise ShapeError(f"U0 must have shape ({problem.N}, 2) or ({n}, 2), got {U0.shape}")
    if not np.all(np.isfinite(U0)):
        raise OptionError("U0 contains non-finite values")
    U[:U0.shape[0]] = U0 * problem.params.selection
    return U


def ilqr(problem: TrajOptProblem, U0: ArrayLike | None = None,
         options: ILQROptions | None = None) -> Trajectory:
    """Solve ``problem`` with iLQR from the initial inputs ``U0`` (N, 2) (default zero).

    Returns a :class:`Trajectory` with N + 1 knots, the gains ``K``, ``k`` of a backward
    pass at the solution (``u = U_i + K_i (x - X_i)``; ``None`` if no pass succeeds up to
    ``mu_max``, then ``metadata["gains"]`` is False), the cost history and ``converged``;
    ``metadata`` holds ``iterations``, ``status``, ``wall_time`` (s), ``mu`` and the problem.
    Raises :class:`~pendulab.errors.ConvergenceError` if the initial rollout diverges.
    """
    options = options or ILQROptions()
    arrays = problem_arrays(problem)
    n = problem.N + 1
    ws = kn.workspace(n, options.max_iter)._replace(U=_initial_inputs(problem, U0))
    X, U, K, k, hist = ws.X, ws.U, ws.K, ws.k, ws.hist
    start = time.perf_counter()
    if options.solver == "community":
        check_community(arrays.pv, arrays.lo, arrays.hi, arrays.Wx, arrays.Wu, arrays.We)
        iters, status, mu = _community.solve(arrays, options.as_array(), ws)
    else:
        iters, status, mu = kn.solve(arrays, options.as_array(), ws)
    wall = time.perf_counter() - start
    if status == kn.ST_NONFINITE:
        bad = int(np.argmin(np.all(np.isfinite(X), axis=1)))
        raise ConvergenceError(f"iLQR: the rollout of the initial inputs diverges (non-finite "
                               f"state at knot {bad} of {problem.N}, t = {bad * problem.dt:g} "
                               "s); use a smaller dt or other initial inputs U0")
    gains = not np.isnan(k).any()
    U[-1], K[-1], k[-1] = U[-2], K[-2], 0.0
    meta = {"solver": "ilqr", "iterations": int(iters), "status": STATUS[status],
            "gains": gains,
            "wall_time": wall, "mu": float(mu), "model": problem.params.name,
            "robot": problem.params.robot, "N": problem.N, "dt": problem.dt,
            "x0": problem.x0.tolist(), "goal": problem.goal.tolist(),
            "cost": problem.cost.to_dict(), "options": asdict(options)}
    return Trajectory(t=problem.dt * np.arange(n), X=X, U=U, K=K if gains else None,
                      k=k if gains else None,
                      cost_history=hist[:iters + 1], converged=status == kn.ST_CONVERGED,
                      metadata=meta)
