"""iLQR: gradients, expected decrease, box QP, the paper problems, bad input."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pendulab.dynamics import equations as eq
from pendulab.dynamics.angles import state_error
from pendulab.errors import ConvergenceError, OptionError, ParameterError, ShapeError
from pendulab.trajopt import ILQROptions, QuadraticCost, TrajOptProblem, ilqr, paper_problem
from pendulab.trajopt import _kernels as kn
from pendulab.trajopt.ilqr import problem_arrays


def _small_problem(robot="acrobot", energy=0.0):
    p = paper_problem(robot, "M1", N=40, dt=0.01)
    cost = dataclasses.replace(p.cost, energy=energy, energy_final=2 * energy)
    return dataclasses.replace(p, cost=cost)


def _state(problem, rng):
    """A random nominal (X, U) well inside the torque limits, and its Jacobians."""
    a = problem_arrays(problem)
    n = problem.N + 1
    U = np.zeros((n, 2))
    U[:-1] = rng.uniform(-1, 1, size=(problem.N, 2)) * problem.params.selection
    X = np.zeros((n, 4))
    kn.rollout(a, U, X)
    F = np.zeros((problem.N, 4, 6))
    kn.linearize(a.pv, a.dt, X, U, F)
    return a, X, U, F


def _cost(a, U):
    X = np.zeros((U.shape[0], 4))
    return kn.rollout(a, U.copy(), X)


def _work(X, U, F, K=None, k=None):
    """A workspace on the iterate (X, U), its Jacobians F and the gains K, k (zeros)."""
    n = X.shape[0]
    K = np.zeros((n, 2, 4)) if K is None else K
    k = np.zeros((n, 2)) if k is None else k
    return kn.Workspace(X, U, np.zeros((n, 4)), np.zeros((n, 2)), F, K, k, np.zeros(1))


@pytest.mark.parametrize("robot,energy", [("acrobot", 0.0), ("pendubot", 0.5)])
def test_cost_gradient_matches_finite_differences(robot, energy, rng):
    problem = _small_problem(robot, energy)
    a, X, U, F = _state(problem, rng)
    G = np.zeros((problem.N, 2))
    kn.cost_gradient(a, X, U, F, G)
    j = problem.params.active_joints[0]
    for i in (0, 7, 20, problem.N - 1):
        dU = np.zeros_like(U)
        dU[i, j] = 1e-6
        fd = (_cost(a, U + dU) - _cost(a, U - dU)) / 2e-6
        assert G[i, j] == pytest.approx(fd, rel=1e-5, abs=1e-9)
    assert np.all(G[:, 1 - j] == 0.0)


def test_expected_decrease_matches_actual(rng):
    problem = _small_problem("acrobot", energy=0.3)
    a, X, U, F = _state(problem, rng)
    ws = _work(X, U, F)
    wide = a._replace(lo=a.lo * 100, hi=a.hi * 100)
    ok, dv1, dv2 = kn.backward_pass(wide, ws, 1e-12)
    assert ok and dv1 < 0
    J0 = _cost(a, U)
    ratios = []
    for alpha in (1e-2, 1e-3, 1e-4):
        J = kn.forward_pass(wide, ws, alpha)
        ratios.append((J - J0) / (alpha * dv1 + alpha ** 2 * dv2))
    assert abs(ratios[-1] - 1.0) < 1e-3
    assert abs(ratios[-1] - 1.0) < abs(ratios[0] - 1.0) + 1e-9


def test_parameter_tuple_and_fused_linearisation_give_the_same_numbers(rng):
    # kn.solve and simulate() pass the parameters as a tuple (faster): same results
    problem = _small_problem("acrobot", energy=0.3)
    a, X, U, F = _state(problem, rng)
    pt = tuple(a.pv)
    assert pt == eq.param_tuple(a.pv)
    X2, F2 = np.zeros_like(X), np.zeros_like(F)
    J1 = _cost(a, U)
    J2 = kn.rollout(a._replace(pv=pt), U.copy(), X2)
    kn.linearize(pt, a.dt, X2, U, F2)
    assert J1 == J2
    np.testing.assert_array_equal(X2, X)
    np.testing.assert_array_equal(F2, F)
    # the rollout that also linearises (kn.solve's first) matches rollout + linearize
    X3, F3 = np.zeros_like(X), np.zeros_like(F)
    J3 = kn.rollout(a._replace(pv=pt), U.copy(), X3, F3)
    assert J3 == J1
    np.testing.assert_array_equal(X3, X)
    np.testing.assert_array_equal(F3, F)


def test_line_search_trial_stops_only_when_it_cannot_be_accepted(rng):
    problem = _small_problem("pendubot", energy=0.3)
    a, X, U, F = _state(problem, rng)
    assert kn.costs_nonnegative(a.Wx, a.Wu, a.We)
    ws = _work(X, U, F)
    kn.backward_pass(a, ws, 1.0)

    def trial(cap):
        ws.Xn[:] = 0.0
        J = kn.forward_pass(a, ws, 0.5, cap)
        return J, ws.Xn.copy()

    J_full, X_full = trial(np.inf)
    assert np.isfinite(J_full)
    J, Xn = trial(np.nextafter(J_full, np.inf))  # just above: must run to the end
    assert J == J_full and np.array_equal(Xn, X_full)
    J, Xn = trial(1e-3 * J_full)  # below the stage costs alone
    assert J == np.inf and not np.array_equal(Xn[-1], X_full[-1])  # stopped early


def test_fast_angle_wrap_is_wrap_to_pi_bit_for_bit(rng):
    import numba

    from pendulab.dynamics.angles import wrap_to_pi

    @numba.njit
    def fast(values, out):
        for i in range(values.size):
            out[i] = kn._wrap(values[i])

    pi = np.pi
    edges = [0.0, -0.0, pi, -pi, np.nextafter(pi, 4), np.nextafter(-pi, -4), 3 * pi, -3 * pi,
             2 * pi, -2 * pi, 1e-300, -1e-300, 1e6, -1e6, np.inf, -np.inf, np.nan]
    values = np.concatenate([edges, rng.uniform(-4, 4, 2000), rng.normal(0, 50, 2000)])
    out = np.empty_like(values)
    fast(values, out)
    with np.errstate(invalid="ignore"):  # numpy's mod of inf
        expected = np.array([wrap_to_pi(v) for v in values])
    assert np.array_equal(out, expected, equal_nan=True)
    assert np.array_equal(np.signbit(out), np.signbit(expected))


def test_line_search_trial_at_zero_step_repeats_the_rollout(rng):
    # the trial and the rollout write out the same stage arithmetic: with alpha = 0 and no
    # feedback the trial must reproduce the rollout's states and cost exactly
    problem = _small_problem("acrobot", energy=0.3)
    a, X, U, F = _state(problem, rng)
    J = kn.rollout(a, U, X.copy())
    ws = _work(X, U, F)  # zero gains
    Jt = kn.forward_pass(a, ws, 0.0)
    assert Jt == J
    np.testing.assert_array_equal(ws.Xn, X)


@pytest.mark.parametrize("robot", ["acrobot", "pendubot"])
def test_line_search_trial_with_jacobians_equals_trial_then_linearize(rng, robot):
    # solve() takes the only trial's Jacobians along (ls_steps 1) instead of linearising the
    # accepted step again: the trial's states, inputs and cost must not change, and its
    # Jacobians must be linearize()'s at the trial bit for bit
    problem = _small_problem(robot, energy=0.3)
    a, X, U, F = _state(problem, rng)
    ws = _work(X, U, F)
    assert kn.backward_pass(a, ws, 1.0)[0]
    J = kn.forward_pass(a, ws, 0.7)
    Xn, Un = ws.Xn.copy(), ws.Un.copy()
    Fn = np.full_like(F, np.nan)
    Jj = kn.forward_pass(a, ws, 0.7, np.inf, Fn)
    assert Jj == J and np.isfinite(J)
    np.testing.assert_array_equal(ws.Xn, Xn)
    np.testing.assert_array_equal(ws.Un, Un)
    Fl = np.zeros_like(F)
    kn.linearize(a.pv, a.dt, Xn, Un, Fl)
    np.testing.assert_array_equal(Fn, Fl)
    assert not np.array_equal(Fl, F)  # a new iterate: other Jacobians than the old ones


def test_costs_nonnegative_needs_diagonal_nonnegative_weights():
    def weights():
        Wx, Wu, We = np.zeros((2, 2, 4, 4)), np.zeros((2, 2, 2)), np.zeros((2, 2))
        Wx[:] = np.eye(4)
        Wu[:] = np.eye(2)
        return {"Wx": Wx, "Wu": Wu, "We": We}

    assert kn.costs_nonnegative(**weights())
    for name, idx, value in (("Wx", (1, 0, 0, 1), 0.1), ("Wx", (0, 1, 2, 2), -1.0),
                             ("Wu", (0, 0, 1), 0.1), ("Wu", (1, 1, 1), -1.0),
                             ("We", (1, 1), -1.0)):
        w = weights()
        w[name][idx] = value
        assert not kn.costs_nonnegative(**w), (name, idx, value)


def test_boxqp_is_exact(rng):
    d, free = np.zeros(2), np.zeros(2, dtype=bool)
    act = np.array([True, True])
    grid = np.stack(np.meshgrid(np.linspace(-1, 1, 401), np.linspace(-1, 1, 401)), -1)
    for _ in range(20):
        A = rng.normal(size=(2, 2))
        H = A @ A.T + 0.1 * np.eye(2)
        g = rng.normal(size=2) * 3
        lo, hi = -rng.uniform(0.2, 1, 2), rng.uniform(0.2, 1, 2)
        assert kn._boxqp(H, g, lo, hi, act, d, free)
        pts = np.clip(grid, lo, hi).reshape(-1, 2)
        vals = pts @ g + 0.5 * np.einsum("ni,ij,nj->n", pts, H, pts)
        best = d @ g + 0.5 * d @ H @ d
        assert best <= vals.min() + 1e-9
        assert np.all((d >= lo - 1e-12) & (d <= hi + 1e-12))


def test_paper_problem_swings_up(paper_solution):
    problem, traj = paper_solution
    assert traj.converged, traj.metadata["status"]
    assert traj.metadata["iterations"] < 400
    err = state_error(traj.X[-1], problem.goal)
    assert np.all(np.abs(err) < [0.05, 0.05, 0.1, 0.1]), err
    assert np.all(np.diff(traj.cost_history) <= 1e-12)
    lo, hi = problem.bounds
    assert np.all(traj.U >= lo - 1e-12) and np.all(traj.U <= hi + 1e-12)
    assert traj.X.shape == (6001, 4) and traj.K.shape == (6001, 2, 4)
    assert np.all(traj.K[:, 1 - problem.params.active_joints[0]] == 0.0)


def test_acrobot_m1_cost_matches_reference():
    from .conftest import solved

    _, traj = solved("acrobot", "M1")
    # the community's C++ iLQR reaches about 353 after ~930 iterations
    assert 300 < traj.cost < 365


def test_limits_are_active_and_respected():
    problem = paper_problem("acrobot", "M1", N=1500, dt=0.002)
    problem = dataclasses.replace(problem, params=problem.params.replace(tl2=2.0))
    traj = ilqr(problem, options=ILQROptions(max_iter=30))
    assert np.max(np.abs(traj.U[:, 1])) == pytest.approx(2.0)
    assert np.all(traj.U[:, 0] == 0.0)


def test_bad_input():
    problem = paper_problem("acrobot", "M1", N=100)
    with pytest.raises(ShapeError, match="goal"):
        dataclasses.replace(problem, goal=np.zeros(3))
    with pytest.raises(ParameterError, match="torque limit"):
        dataclasses.replace(problem, params=problem.params.replace(tl2=0.0))
    with pytest.raises(OptionError, match="N"):
        dataclasses.replace(problem, N=1)
    with pytest.raises(OptionError, match="dt"):
        dataclasses.replace(problem, dt=0.0)
    with pytest.raises(ShapeError, match="U0"):
        ilqr(problem, U0=np.zeros((7, 2)))
    with pytest.raises(OptionError, match="positive semi-definite"):
        QuadraticCost.from_weights([-1, 0, 0, 0], 1.0, np.ones(4))
    with pytest.raises(OptionError):
        ILQROptions(mu_init=0.0)
    with pytest.raises(OptionError, match="robot"):
        paper_problem("unicycle")
    with pytest.raises(ParameterError):
        TrajOptProblem(params="M1", cost=problem.cost, N=10, dt=0.01)
    for bad in ({"max_iter": 2.5}, {"ls_steps": 0}, {"max_iter": np.inf}, {"rtol": np.nan},
                {"atol": -1.0}):
        with pytest.raises(OptionError):
            ILQROptions(**bad)
    # direct construction is checked as from_weights is (shapes, definiteness)
    with pytest.raises(ShapeError, match="R must be"):
        QuadraticCost(Q=np.eye(4), R=np.ones(3), Qf=np.eye(4))
    with pytest.raises(OptionError, match="energy weight"):
        QuadraticCost(Q=np.eye(4), R=1.0, Qf=np.eye(4), energy=-1.0)


def test_whole_number_options_from_yaml_floats_work():
    problem = paper_problem("acrobot", "M1", N=40, dt=0.01)
    options = ILQROptions(max_iter=3.0, ls_steps=4.0)
    assert type(options.max_iter) is int and options.max_iter == 3
    traj = ilqr(problem, options=options)
    assert traj.metadata["iterations"] <= 3 and traj.metadata["gains"]
    cost = QuadraticCost(Q=[1, 1, 0.1, 0.1], R=0.5, Qf=10.0)
    np.testing.assert_array_equal(cost.R, 0.5 * np.eye(2))
    assert cost.Qf.shape == (4, 4) and cost.Qf[3, 3] == 10.0


def test_diverging_initial_rollout_is_a_clear_error():
    # RK4 at 0.5 s steps blows up from a tilted start: no Trajectory of inf/nan, but an
    # error that says why
    problem = dataclasses.replace(paper_problem("acrobot", "M1", N=200, dt=0.5),
                                  x0=np.array([1.0, 1.0, 0.0, 0.0]))
    with pytest.raises(ConvergenceError, match="rollout of the initial inputs diverges"):
        ilqr(problem)


def test_no_gains_are_handed_out_when_no_backward_pass_succeeds():
    # a negative input weight (which QuadraticCost refuses) makes every backward pass fail:
    # the solve ends at the regularisation limit and must not leave the zeros or partial
    # gains of a failed pass in K, k as if they were gains at the solution
    problem = _small_problem()
    a = problem_arrays(problem)
    a = a._replace(Wu=np.full_like(a.Wu, -1e6))
    ws = kn.workspace(problem.N + 1, 50)
    it, status, _ = kn.solve(a, ILQROptions(max_iter=50).as_array(), ws)
    assert status == kn.ST_REG_LIMIT
    assert np.all(np.isnan(ws.k))


@pytest.mark.parametrize("robot", ["acrobot", "pendubot"])
@pytest.mark.parametrize("limit", [100.0, 0.3])  # unconstrained, and clipped stages
def test_one_input_backward_pass_equals_the_full_sweep(rng, robot, limit):
    # the 5-column sweep of an underactuated robot gives the gains of the 6-column sweep
    # (the passive column's terms are zeros) bit for bit
    problem = _small_problem(robot, energy=0.3)
    a, X, U, F = _state(problem, rng)
    a = a._replace(lo=a.lo * limit, hi=a.hi * limit)
    n = problem.N + 1
    act = tuple(bool(v) for v in problem.params.selection)
    out = []
    for ins in ((0, 1), None):
        K, k = np.full((n, 2, 4), np.nan), np.full((n, 2), np.nan)
        ws = _work(X, U, F, K, k)
        res = kn._backward(a, ws, 0.5, ins, *act) if ins else kn.backward_pass(a, ws, 0.5)
        out.append((res, K[:-1], k[:-1]))
    (full, K_full, k_full), (one, K_one, k_one) = out
    assert full == one and full[0]
    np.testing.assert_array_equal(K_one, K_full)
    np.testing.assert_array_equal(k_one, k_full)
    passive = 1 - problem.params.active_joints[0]
    assert np.all(K_one[:, passive] == 0) and np.all(k_one[:, passive] == 0)
    assert np.any(K_one != 0) and (limit > 1 or np.any(K_one[:, 1 - passive] == 0))
