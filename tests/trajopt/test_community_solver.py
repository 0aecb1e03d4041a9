"""The community's iLQR (``ILQROptions(solver="community")``): its regularisation schedule,
its stopping rule, its additive regularisation and approximate Jacobians; the default
solver untouched."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pendulab.errors import OptionError
from pendulab.trajopt import ILQROptions, ilqr, paper_problem
from pendulab.trajopt import _community as cm
from pendulab.trajopt import _kernels as kn
from pendulab.trajopt.ilqr import SOLVERS, problem_arrays


def _problem(robot="acrobot", N=30, dt=0.01):
    return paper_problem(robot, "M1", N=N, dt=dt)


def _work(n, max_iter):
    return kn.workspace(n, max_iter)


def _opts(**kw):
    return ILQROptions(**({"solver": "community", "rtol": 0.0, "mu_init": 1.0,
                           "mu_min": 0.01, "mu_max": 1e4, "mu_up": 2.0, "mu_down": 0.7}
                          | kw)).as_array()


def test_regularisation_follows_the_accepted_and_rejected_steps():
    """x0.7 after a step that lowers the cost, x2 after one that does not, clamped."""
    problem = _problem()
    a = problem_arrays(problem)
    ws = _work(problem.N + 1, 8)
    it, status, mu = cm.solve(a, _opts(max_iter=8, atol=0.0, mu_min=0.3), ws)
    assert it == 8 and status == kn.ST_MAX_ITER
    hist = ws.hist[:it + 1]
    assert np.all(np.diff(hist) <= 0.0) and hist[-1] < hist[0]  # the cost never rises
    expected = 1.0
    for before, after in zip(hist[:-1], hist[1:]):
        expected = min(max(expected * (0.7 if after < before else 2.0), 0.3), 1e4)
    assert mu == pytest.approx(expected, rel=1e-12)
    lowered = np.diff(hist) < 0.0
    assert lowered.any() and not lowered.all()  # both branches taken (their approximate
    # Jacobians stall on this problem's large final position weights)


def test_steps_that_never_lower_the_cost_double_mu_up_to_its_limit():
    """All weights zero: no step lowers J = 0, mu doubles until it reaches mu_max."""
    problem = _problem()
    a = problem_arrays(problem)
    a = a._replace(Wx=np.zeros_like(a.Wx), Wu=np.zeros_like(a.Wu))
    ws = _work(problem.N + 1, 10)
    it, status, mu = cm.solve(a, _opts(max_iter=10, atol=0.0, mu_max=8.0), ws)
    assert (it, status, mu) == (4, kn.ST_REG_LIMIT, 8.0)  # 1 -> 2 -> 4 -> 8, then stop
    # with the stop on the expected reduction (0 here), after the first forward pass
    ws = _work(problem.N + 1, 10)
    it, status, mu = cm.solve(a, _opts(max_iter=10, atol=1e-6, mu_max=8.0), ws)
    assert (it, status, mu) == (1, kn.ST_CONVERGED, 2.0)


def test_the_step_is_taken_before_the_expected_reduction_stops_the_solve():
    """Their rule: backward pass, forward pass, then the test; pendulab's stops first."""
    problem = _problem()
    a = problem_arrays(problem)
    theirs = _work(problem.N + 1, 5)
    it, status, mu = cm.solve(a, _opts(max_iter=5, atol=1e12), theirs)
    assert (it, status) == (1, kn.ST_CONVERGED) and mu == pytest.approx(0.7)
    assert theirs.hist[1] < theirs.hist[0] and np.any(theirs.U != 0.0)
    ours = _work(problem.N + 1, 5)
    opts = ILQROptions(rtol=0.0, atol=1e12).as_array()
    it, status, _ = kn.solve(a, opts, ours)
    assert (it, status) == (1, kn.ST_CONVERGED)
    assert ours.hist[1] == ours.hist[0] and np.all(ours.U == 0.0)


@pytest.mark.parametrize("robot", ["acrobot", "pendubot"])
def test_backward_pass_regularises_additively(robot, rng):
    """At the last stage ``k = -Qu / (Quu + regu)``, ``K = -Qux / (Quu + regu)``."""
    problem = _problem(robot, N=12)
    a = problem_arrays(problem)
    j = 0 if robot == "pendubot" else 1
    n = problem.N + 1
    ws = _work(n, 1)
    ws.U[:-1, j] = rng.uniform(-2, 2, size=problem.N)
    cm.rollout(a.pv, a.x0, a.dt, ws.U, ws.X, a.lo, a.hi)
    cm.linearize(a.pv, a.dt, ws.X, ws.U, ws.F)
    e = np.array(cm._error(ws.X, problem.N, a.Xref, problem.N))
    Vx, Vxx = 2.0 * np.diag(a.Wx[0, 1]) * e, 2.0 * a.Wx[0, 1]
    A, b = ws.F[-1, :, :4], ws.F[-1, :, 4 + j]
    R = a.Wu[0, j, j]
    Qu = 2 * a.scale * R * (ws.U[-2, j] - a.Uref[-2, j]) + b @ Vx
    Quu = 2 * a.scale * R + b @ Vxx @ b
    Qux = b @ Vxx @ A
    for regu in (0.01, 1.0, 100.0):
        cm.backward_pass(a, ws, regu, j)
        assert ws.k[-2, j] == pytest.approx(-Qu / (Quu + regu), rel=1e-10)
        np.testing.assert_allclose(ws.K[-2, j], -Qux / (Quu + regu), rtol=1e-10)
        assert ws.k[-2, 1 - j] == 0.0 and np.all(ws.K[-2, 1 - j] == 0.0)


def test_jacobians_approximate_the_rk4_step_to_second_order(rng):
    problem = _problem(N=5)
    a = problem_arrays(problem)
    X = rng.uniform(-2, 2, size=(6, 4))
    U = np.zeros((6, 2))
    U[:, 1] = rng.uniform(-3, 3, size=6)
    errors = []
    for dt in (1e-3, 1e-4):
        theirs, exact = np.zeros((5, 4, 6)), np.zeros((5, 4, 6))
        cm.linearize(a.pv, dt, X, U, theirs)
        kn.linearize(a.pv, dt, X, U, exact)
        errors.append(np.abs(theirs - exact).max())
    # an approximation (not the exact derivative), off by O(dt^2)
    assert errors[1] > 0.0 and 50.0 < errors[0] / errors[1] < 200.0


def test_rollout_clips_the_input_in_the_dynamics_only():
    problem = _problem(N=10)
    a = problem_arrays(problem)
    U = np.zeros((11, 2))
    U[:, 1] = 50.0
    X, Xc = np.zeros((11, 4)), np.zeros((11, 4))
    cm.rollout(a.pv, a.x0, a.dt, U, X, a.lo, a.hi)
    Uc = U.copy()
    Uc[:, 1] = a.hi[1]
    cm.rollout(a.pv, a.x0, a.dt, Uc, Xc, a.lo, a.hi)
    np.testing.assert_array_equal(X, Xc)
    assert np.all(U[:, 1] == 50.0)  # the iterate keeps its value


def test_offline_solve_and_checks():
    problem = _problem()
    traj = ilqr(problem, options=ILQROptions(solver="community", max_iter=50, rtol=0.0,
                                             atol=1e-9, mu_init=1.0, mu_min=0.01,
                                             mu_up=2.0, mu_down=0.7))
    hist = traj.cost_history
    assert hist[-1] < hist[0] and traj.metadata["options"]["solver"] == "community"
    with pytest.raises(OptionError, match="solver must be one of pendulab, community"):
        ILQROptions(solver="theirs")
    full = dataclasses.replace(problem, params=problem.params.replace(actuation="full",
                                                                      tl1=5.0, tl2=5.0))
    with pytest.raises(OptionError, match="exactly one actuated input"):
        ilqr(full, options=ILQROptions(solver="community"))
    energy = dataclasses.replace(problem, cost=dataclasses.replace(problem.cost, energy=0.1))
    with pytest.raises(OptionError, match="diagonal weights Q, R, Qf and no energy"):
        ilqr(energy, options=ILQROptions(solver="community"))


def test_default_solver_is_pendulabs():
    assert ILQROptions().solver == "pendulab" and SOLVERS["pendulab"] == kn.SOLVER_PENDULAB
    assert ILQROptions().as_array()[kn.O_SOLVER] == kn.SOLVER_PENDULAB
    problem = _problem()
    default = ilqr(problem, options=ILQROptions(max_iter=20))
    named = ilqr(problem, options=ILQROptions(max_iter=20, solver="pendulab"))
    theirs = ilqr(problem, options=ILQROptions(max_iter=20, solver="community"))
    np.testing.assert_array_equal(default.U, named.U)
    np.testing.assert_array_equal(default.cost_history, named.cost_history)
    assert not np.array_equal(default.U, theirs.U)
