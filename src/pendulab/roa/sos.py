"""Sums-of-squares ROA estimates with pydrake (optional extra ``sos``).

The closed-loop dynamics are replaced by their Taylor polynomials (degree 3 by default)
about the goal, computed by pydrake from the plant's own elementwise vector field (for the
pendulum: :mod:`pendulab.dynamics.equations` evaluated on symbolic variables). For a fixed
rho, the S-procedure certificate

    -dV/dt - lambda(x) (rho - V(x)) - sum_k mu_k(x) g_k(x) - eps |x|^2   is SOS,

with SOS multipliers lambda, mu_k of degree 2 or 4, proves ``dV/dt < 0`` on the region
``{V <= rho, g_k >= 0}`` *of the polynomial model*. The ``plain`` form uses the unsaturated
feedback everywhere (one region, no g); the ``saturation`` form splits the state space per
input into the unsaturated region and the two saturated ones (3^m regions). The largest
feasible rho is found by bisection. The program is posed in coordinates ``w`` with
``e = sqrt(rho) L^-T w`` (``S = L L^T``), so the level set is always the unit ball.

The certificate is about a Taylor model solved numerically by an SDP solver: the result is
only trusted after :func:`~pendulab.roa.sampling.verify` simulated the true closed loop
from its boundary (:attr:`ROAEstimate.status`).
"""

from __future__ import annotations

import contextlib
import itertools
import logging
import time
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._typing import ArrayLike, SeedLike
from ..errors import OptionError, check_choice, require
from .closed_loop import ClosedLoop
from .result import FORMS, SOLVERS, ROAEstimate
from .sampling import (
    BOUNDARY_SHELL,
    DEFAULT_RUNS,
    RunSettings,
    initial_level,
    seed_streams,
    verified_estimate,
)

__all__ = ["SOLVERS", "FORMS", "PolynomialModel", "sos", "sos_feasible"]

#: Options given to a solver unless the caller passes its own: SCS (first order) can take
#: minutes per bisection step near the threshold; stopped early it counts as infeasible.
DEFAULT_SOLVER_OPTIONS = {"scs": {"max_iters": 5000}}
_PURPOSE = "SOS region-of-attraction estimation"


def _drake() -> tuple[Any, Any]:
    """The pydrake modules used here (raises :class:`MissingExtraError` without pydrake)."""
    require("pydrake", "sos", _PURPOSE)
    import pydrake.solvers as solvers
    import pydrake.symbolic as sym

    return sym, solvers


@contextlib.contextmanager
def _quiet_drake() -> Iterator[None]:
    """Hide drake's INFO messages (SCS reports every infeasible bisection step)."""
    logger = logging.getLogger("drake")
    level = logger.level
    logger.setLevel(max(level, logging.WARNING))
    try:
        yield
    finally:
        logger.setLevel(level)


def make_solver(name: str, options: Mapping[str, Any] | None = None) -> tuple[Any, Any]:
    """A pydrake solver by name (``clarabel``, ``scs``, ``csdp``) and its ``SolverOptions``.

    ``options`` maps solver option names to values (default:
    :data:`DEFAULT_SOLVER_OPTIONS`).
    """
    _, solvers = _drake()
    classes = {"clarabel": solvers.ClarabelSolver, "scs": solvers.ScsSolver,
               "csdp": solvers.CsdpSolver}
    if name not in classes:
        raise OptionError(f"unknown SDP solver {name!r}; expected one of {', '.join(SOLVERS)}")
    solver = classes[name]()
    if not (solver.available() and solver.enabled()):
        raise OptionError(f"the {name} solver is not available in this pydrake build")
    settings = solvers.SolverOptions()
    chosen = DEFAULT_SOLVER_OPTIONS.get(name, {}) if options is None else options
    for key, value in chosen.items():
        settings.SetOption(solver.solver_id(), key, value)
    return solver, settings


def _homogeneous_parts(sym: Any, poly: Any, degree: int, rtol: float = 1e-10) -> list[Any]:
    """Split a polynomial into homogeneous parts of degree 0..degree (small terms dropped)."""
    coeffs = {m: float(c.Evaluate()) for m, c in poly.monomial_to_coefficient_map().items()}
    scale = max((abs(c) for c in coeffs.values()), default=0.0)
    parts: list[dict[Any, Any]] = [dict() for _ in range(degree + 1)]
    for mono, c in coeffs.items():
        if abs(c) > rtol * scale and mono.total_degree() <= degree:
            parts[mono.total_degree()][mono] = sym.Expression(c)
    return [sym.Polynomial(p) if p else sym.Polynomial() for p in parts]


@dataclass
class _Region:
    """One region of the state space, in the normalised coordinates ``z = L^T e``.

    ``dV/dt`` per homogeneous degree and constraints ``g = g0 + g1(z)`` (>= 0 in the
    region).
    """

    vdot_parts: list[Any]
    constraints: list[tuple[float, Any]]
    contains_goal: bool


class PolynomialModel:
    """Taylor polynomials of the closed loop in normalised coordinates ``z = L^T e``.

    In them ``V = |z|^2``; one model per region of the chosen ``form``.
    """

    def __init__(self, loop: ClosedLoop, form: str = "saturation",
                 taylor_degree: int = 3) -> None:
        check_choice(form, FORMS, "SOS form")
        if taylor_degree < 1:
            raise OptionError(f"taylor_degree must be >= 1, got {taylor_degree}")
        sym, _ = _drake()
        self.sym, self.loop, self.form, self.degree = sym, loop, form, int(taylor_degree)
        d = loop.dim
        self.z = np.array([sym.Variable(f"z{i}") for i in range(d)])
        self.variables = sym.Variables(self.z)
        L = np.linalg.cholesky(loop.S)
        T = np.linalg.inv(L.T)  # e = T z
        e = [sum(T[i, j] * self.z[j] for j in range(d)) for i in range(d)]
        u_lin = [-sum(loop.K[k, i] * e[i] for i in range(d)) for k in range(loop.K.shape[0])]
        self.regions = [self._region(e, L, inputs, cons, goal)
                        for inputs, cons, goal in self._partition(u_lin)]
        A = L.T @ loop.linearization() @ T  # linear part of dz/dt
        self.decay = float(np.min(np.linalg.eigvalsh(-(A + A.T))))
        if self.decay <= 0:
            raise OptionError("V = e^T S e does not decrease along the linearised closed loop; "
                              "it cannot certify a region of attraction")

    def _partition(self, u_lin: list[Any]
                   ) -> list[tuple[list[Any], list[tuple[float, Any]], bool]]:
        """(inputs, constraints, contains_goal) per region; constraints are (g0, g1 expr)."""
        sym = self.sym
        if self.form == "plain":
            return [(u_lin, [], True)]
        per_input: list[list[tuple[Any, list[tuple[float, Any]], bool]]] = []
        for k, u in enumerate(u_lin):
            umax = float(self.loop.u_max[k])
            if not np.isfinite(umax):
                per_input.append([(u, [], True)])
                continue
            un = u / umax
            per_input.append([(u, [(1.0, -un), (1.0, un)], True),
                              (sym.Expression(umax), [(-1.0, un)], False),
                              (sym.Expression(-umax), [(-1.0, -un)], False)])
        return [([c[0] for c in combo], [g for c in combo for g in c[1]],
                 all(c[2] for c in combo)) for combo in itertools.product(*per_input)]

    def _region(self, e: list[Any], L: np.ndarray, inputs: list[Any],
                cons: list[tuple[float, Any]], contains_goal: bool) -> _Region:
        sym, z, deg = self.sym, self.z, self.degree
        with np.errstate(invalid="ignore"):  # numpy's object loops over symbolic terms
            f_e = self.loop.plant.symbolic(e, inputs)
        d = len(z)
        f_z = [sum(L[j, i] * f_e[j] for j in range(d)) for i in range(d)]  # dz/dt = L^T de/dt
        origin = {zi: 0.0 for zi in z}
        parts = [_homogeneous_parts(sym, sym.Polynomial(sym.TaylorExpand(f, origin, deg),
                                                        self.variables), deg)
                 for f in f_z]
        # dV/dt = 2 z . dz/dt, split by the degree of dz/dt's terms
        vdot = [sum((2.0 * sym.Polynomial(z[i], self.variables) * parts[i][j]
                     for i in range(d)), sym.Polynomial()) for j in range(deg + 1)]
        constraints = [(g0, sym.Polynomial(g1, self.variables)) for g0, g1 in cons]
        return _Region(vdot, constraints, contains_goal)


def _multiplier(prog: Any, sym: Any, variables: Any, degree: int, with_constant: bool) -> Any:
    basis = [m for m in sym.MonomialBasis(variables, degree // 2)
             if with_constant or m.total_degree() > 0]
    return prog.NewSosPolynomial(np.array(basis))[0]


def sos_feasible(model: PolynomialModel, rho: float, solver: Any, multiplier_degree: int = 2,
                 eps: float = 1e-4, solver_options: Any = None) -> bool:
    """Whether the SDP solver finds the S-procedure certificate for level ``rho``.

    In ``w = z / sqrt(rho)``, per region: ``-dV/dt / rho - lambda (1 - |w|^2) -
    sum mu_k g_k - eps decay |w|^2`` is SOS (``decay``: the linear decay rate of V).
    """
    sym, _ = _drake()
    from pydrake.solvers import MathematicalProgram

    s = float(np.sqrt(rho))
    prog = MathematicalProgram()
    prog.AddIndeterminates(model.z)
    var = model.variables
    w2 = sym.Polynomial(sum(zi * zi for zi in model.z), var)
    for region in model.regions:
        # dV/dt in w, divided by rho: sum_j s^(j - 1) H_j(w)
        vdot = sum((s ** (j - 1) * h for j, h in enumerate(region.vdot_parts)),
                   sym.Polynomial())
        lam = _multiplier(prog, sym, var, multiplier_degree, not region.contains_goal)
        p = -vdot - lam * (1.0 - w2) - (eps * model.decay) * w2
        for g0, g1 in region.constraints:
            mu = _multiplier(prog, sym, var, multiplier_degree, not region.contains_goal)
            p = p - mu * (g0 + s * g1)
        prog.AddSosConstraint(p)
    with _quiet_drake():
        result = solver.Solve(prog, None, solver_options)
    return bool(result.is_success())


def sos(loop: ClosedLoop, solver: str = "clarabel", form: str = "saturation",
        taylor_degree: int = 3, multiplier_degree: int = 2, rho_max: float | None = None,
        box: ArrayLike | None = None, rtol: float = 0.01, rho_min_ratio: float = 1e-6,
        seed: SeedLike = None, n_verify: int = 200, shell: float = BOUNDARY_SHELL,
        runs: RunSettings = DEFAULT_RUNS,
        solver_options: Mapping[str, Any] | None = None) -> ROAEstimate:
    """The largest SOS-certified level (of the Taylor model) by geometric bisection.

    The search runs over ``[rho_min_ratio rho_max, rho_max]`` (``rho_max`` defaults to the
    largest ellipsoid in the search ``box``) until ``rho_hi / rho_lo <= 1 + rtol``; rho is
    0 when even the lower end is infeasible. The estimate is then checked by simulation
    (``n_verify`` runs): an SOS rho is trusted only if ``status == "verified"``.
    ``solver_options`` maps option names of the chosen solver to values.
    """
    if multiplier_degree not in (2, 4):
        raise OptionError(f"multiplier_degree must be 2 or 4, got {multiplier_degree}")
    if not rtol > 0:
        raise OptionError(f"rtol must be positive, got {rtol}")
    entropy, (_, rng_verify) = seed_streams(seed)
    start = time.perf_counter()
    sdp, settings = make_solver(solver, solver_options)
    model = PolynomialModel(loop, form, taylor_degree)
    t_model = time.perf_counter() - start
    history: list[dict[str, Any]] = []

    def feasible(rho: float) -> bool:
        t0 = time.perf_counter()
        ok = sos_feasible(model, rho, sdp, multiplier_degree, solver_options=settings)
        history.append({"rho": rho, "feasible": ok, "seconds": time.perf_counter() - t0})
        return ok

    hi = initial_level(loop, rho_max, box)
    lo = hi * rho_min_ratio
    if feasible(hi):
        rho = hi
    elif not feasible(lo):
        rho = 0.0
    else:
        while hi / lo > 1.0 + rtol:
            mid = float(np.sqrt(lo * hi))
            lo, hi = (mid, hi) if feasible(mid) else (lo, mid)
        rho = lo
    info = {"form": form, "taylor_degree": taylor_degree,
            "multiplier_degree": multiplier_degree, "regions": len(model.regions),
            "rho_max": history[0]["rho"], "rtol": rtol, "bisection": history,
            "model_seconds": t_model, "model_notes": loop.plant.symbolic_notes,
            "solver_options": (DEFAULT_SOLVER_OPTIONS.get(solver, {}) if solver_options is None
                               else dict(solver_options))}
    return verified_estimate(loop, rho, "sos", entropy, rng_verify, n_verify, shell, runs,
                             time.perf_counter() - start, info, solver=solver)
