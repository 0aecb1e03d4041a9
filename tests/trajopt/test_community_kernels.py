"""The community solver's specialised kernels give the numbers of the plain constructions
bit for bit: the stage kernel without the unused input columns, the step Jacobians from the
rollout's own stages, the backward pass that leaves out the known zeros of ``A`` and ``b``,
and ``fmod`` taken without the call inside ``(-2 pi, 2 pi)``."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from pendulab import params as P
from pendulab.dynamics import equations as eq
from pendulab.dynamics.integrators import rk4
from pendulab.trajopt import ILQROptions, paper_problem
from pendulab.trajopt import _community as cm
from pendulab.trajopt import _kernels as kn
from pendulab.trajopt.ilqr import problem_arrays


def _models(rng):
    """Parameter vectors: the community's, the paper's, and random ones with friction."""
    out = [P.load("design_C.1/model_1.1", robot=r).as_array() for r in ("acrobot", "pendubot")]
    out += [P.load(m, robot="acrobot").as_array() for m in ("M1", "M2")]
    for _ in range(3):
        pv = P.load("M1", robot="pendubot").as_array().copy()
        pv[[eq.M1, eq.M2, eq.R1, eq.R2]] *= rng.uniform(0.8, 1.2, 4)
        pv[[eq.B1, eq.B2, eq.CF1, eq.CF2]] = rng.uniform(0.0, 0.2, 4)
        pv[eq.IR] = rng.uniform(0.0, 2e-4)
        out.append(pv)
    return out


def _bits(a):
    return np.asarray(a, dtype=np.float64).view(np.int64)


@numba.njit
def _stage_points(pv, Y, U, out_acc, out_jac, ref_acc, ref_jac):
    for n in range(Y.shape[0]):
        y, u = Y[n], U[n]
        a1, a2, jx, ju = eq.acceleration_and_state_jacobian(pv, y[0], y[1], y[2], y[3], u[0],
                                                            u[1])
        out_acc[n, 0], out_acc[n, 1] = a1, a2
        for c in range(4):
            out_jac[n, c], out_jac[n, 6 + c] = jx[c], jx[4 + c]
        out_jac[n, 4], out_jac[n, 5], out_jac[n, 10], out_jac[n, 11] = ju
        r = eq.state_derivative(pv, y[0], y[1], y[2], y[3], u[0], u[1])
        ref_acc[n, 0], ref_acc[n, 1] = r[2], r[3]
        j = eq.jacobian(pv, y[0], y[1], y[2], y[3], u[0], u[1])
        for c in range(12):
            ref_jac[n, c] = j[c]


def test_stage_kernel_gives_the_accelerations_and_jacobian_bit_for_bit(rng):
    for pv in _models(rng):
        n = 400
        Y = np.column_stack([rng.uniform(-9, 9, (n, 2)), rng.uniform(-10, 10, (n, 2))])
        Y[:20, 2:] = rng.uniform(-1e-3, 1e-3, (20, 2))  # near the Coulomb friction's kink
        U = rng.uniform(-6, 6, (n, 2))
        acc, jac, racc, rjac = (np.empty((n, 2)), np.empty((n, 12)), np.empty((n, 2)),
                                np.empty((n, 12)))
        _stage_points(pv, Y, U, acc, jac, racc, rjac)
        np.testing.assert_array_equal(_bits(acc), _bits(racc))
        np.testing.assert_array_equal(_bits(jac), _bits(rjac))


@numba.njit
def _reference_knot(pv, dt, x, u, F, i):
    """The step Jacobian built from the full 12-entry Jacobian at every RK4 stage point."""
    a1, a2, j1 = eq.acceleration_and_jacobian(pv, x[0], x[1], x[2], x[3], u[0], u[1])
    k1 = (x[2], x[3], a1, a2)
    y = (x[0] + 0.5 * dt * k1[0], x[1] + 0.5 * dt * k1[1], x[2] + 0.5 * dt * k1[2],
         x[3] + 0.5 * dt * k1[3])
    a1, a2, j2 = eq.acceleration_and_jacobian(pv, y[0], y[1], y[2], y[3], u[0], u[1])
    k2 = (y[2], y[3], a1, a2)
    y = (x[0] + 0.5 * dt * k2[0], x[1] + 0.5 * dt * k2[1], x[2] + 0.5 * dt * k2[2],
         x[3] + 0.5 * dt * k2[3])
    a1, a2, j3 = eq.acceleration_and_jacobian(pv, y[0], y[1], y[2], y[3], u[0], u[1])
    k3 = (y[2], y[3], a1, a2)
    y = (x[0] + dt * k3[0], x[1] + dt * k3[1], x[2] + dt * k3[2], x[3] + dt * k3[3])
    a1, a2, j4 = eq.acceleration_and_jacobian(pv, y[0], y[1], y[2], y[3], u[0], u[1])
    for r in range(4):
        for c in range(6):
            F[i, r, c] = 0.0
        F[i, r, r] = 1.0
    F[i, 0, 2] = dt
    F[i, 1, 3] = dt
    for r in range(2):
        for c in range(4):
            o = 6 * r + c
            F[i, 2 + r, c] += dt * (j1[o] + 2.0 * j2[o] + 2.0 * j3[o] + j4[o]) / 6.0
        for c in range(2):
            F[i, 2 + r, 4 + c] = dt * j1[6 * r + 4 + c]


@numba.njit
def _reference_linearize(pv, dt, X, U, F):
    for i in range(F.shape[0]):
        _reference_knot(pv, dt, (X[i, 0], X[i, 1], X[i, 2], X[i, 3]), (U[i, 0], U[i, 1]), F, i)


@numba.njit
def _reference_rollout(pv, x0, dt, U, X, lo, hi):
    X[0] = x0
    for i in range(X.shape[0] - 1):
        u = (min(max(U[i, 0], lo[0]), hi[0]), min(max(U[i, 1], lo[1]), hi[1]))
        xn = rk4(pv, (X[i, 0], X[i, 1], X[i, 2], X[i, 3]), u, dt)
        for j in range(4):
            X[i + 1, j] = xn[j]


@pytest.mark.parametrize("dt", [0.002, 0.01])
def test_rollout_with_jacobians_is_the_rollout_then_the_full_linearisation(rng, dt):
    """Knots inside and outside the torque limits; models with and without friction."""
    n = 60
    for pv in _models(rng):
        for tp in (pv, eq.param_tuple(pv)):
            a = 1 if pv[eq.D2] != 0.0 else 0
            lo, hi = np.array([-2.0, -2.0]), np.array([2.0, 2.0])
            U = np.zeros((n, 2))
            U[:, a] = rng.uniform(-3.0, 3.0, n)  # a third of the knots clipped
            x0 = np.concatenate([rng.uniform(-3, 3, 2), rng.uniform(-2, 2, 2)])
            X, F = np.empty((n, 4)), np.empty((n - 1, 4, 6))
            cm.rollout(tp, x0, dt, U, X, lo, hi, F)
            Xr, Fr = np.empty((n, 4)), np.empty((n - 1, 4, 6))
            _reference_rollout(pv, x0, dt, U, Xr, lo, hi)
            _reference_linearize(pv, dt, Xr, U, Fr)
            np.testing.assert_array_equal(_bits(X), _bits(Xr))
            np.testing.assert_array_equal(_bits(F), _bits(Fr))
            Fl = np.empty_like(F)
            cm.linearize(tp, dt, X, U, Fl)
            np.testing.assert_array_equal(_bits(Fl), _bits(Fr))
            X2 = np.empty_like(X)
            cm.rollout(tp, x0, dt, U, X2, lo, hi)
            np.testing.assert_array_equal(_bits(X2), _bits(Xr))


@numba.njit
def _reference_backward(pr, U, F, E, K, k, regu, a):
    """The sweep with the full 4 x 4 products (the solver's before it left the zeros out)."""
    Uref, Wx, Wu, n_track, scale = pr.Uref, pr.Wx, pr.Wu, pr.n_track, pr.scale
    N = E.shape[0] - 1
    Vx, Vxx, Qx, Qux = np.zeros(4), np.zeros((4, 4)), np.zeros(4), np.zeros(4)
    Qxx, P, b = np.zeros((4, 4)), np.zeros((4, 4)), np.zeros(4)
    ph = 0 if N < n_track else 1
    for j in range(4):
        Vx[j] = 2.0 * Wx[ph, 1, j, j] * E[N, j]
        Vxx[j, j] = 2.0 * Wx[ph, 1, j, j]
    expected = 0.0
    for i in range(N - 1, -1, -1):
        ph = 0 if i < n_track else 1
        e = E[i]
        for r in range(4):
            b[r] = F[i, r, 4 + a]
        for r in range(4):
            for c in range(4):
                s = 0.0
                for q in range(4):
                    s += Vxx[r, q] * F[i, q, c]
                P[r, c] = s
        Qu = 2.0 * scale * Wu[ph, a, a] * (U[i, a] - Uref[i, a])
        Quu = 2.0 * scale * Wu[ph, a, a]
        for r in range(4):
            Qu += b[r] * Vx[r]
            s = 0.0
            for q in range(4):
                s += Vxx[r, q] * b[q]
            Quu += b[r] * s
        for c in range(4):
            s = 2.0 * scale * Wx[ph, 0, c, c] * e[c]
            t = 0.0
            for r in range(4):
                s += F[i, r, c] * Vx[r]
                t += b[r] * P[r, c]
            Qx[c] = s
            Qux[c] = t
            for d in range(4):
                s = 0.0
                for r in range(4):
                    s += F[i, r, c] * P[r, d]
                Qxx[c, d] = s
            Qxx[c, c] += 2.0 * scale * Wx[ph, 0, c, c]
        inv = 1.0 / (Quu + regu)
        kk = -inv * Qu
        k[i, 0] = 0.0
        k[i, 1] = 0.0
        k[i, a] = kk
        for c in range(4):
            K[i, 1 - a, c] = 0.0
            K[i, a, c] = -inv * Qux[c]
        for c in range(4):
            Kc = K[i, a, c]
            Vx[c] = Qx[c] + Kc * Qu + 0.5 * (Qux[c] * kk + Kc * Quu * kk)
            for d in range(4):
                Kd = K[i, a, d]
                Vxx[c, d] = Qxx[c, d] + Qux[c] * Kd + Kc * Qux[d] + Kc * Quu * Kd
        expected += -Qu * kk - 0.5 * kk * Quu * kk
    return expected


@pytest.mark.parametrize("robot", ["acrobot", "pendubot"])
def test_structured_backward_pass_is_the_full_products_bit_for_bit(rng, robot):
    """On the solver's own Jacobians (random inputs and errors, two cost phases, zero and
    negative-zero entries) the gains and the expected reduction are the full sweep's."""
    problem = paper_problem(robot, "M1", N=40, dt=0.002)
    pr = problem_arrays(problem)
    a = cm.active_input(pr.pv, pr.lo, pr.hi)
    n = problem.N + 1
    for trial in range(6):
        U = np.zeros((n, 2))
        U[:, a] = rng.uniform(-4, 4, n)
        Uref = np.zeros((n, 2))
        Uref[:, a] = rng.uniform(-1, 1, n)
        if trial == 1:
            U[:10, a], Uref[:10, a] = -0.0, 0.0  # du = -0
        Wx = np.zeros((2, 2, 4, 4))
        for ph in range(2):
            for f in range(2):
                Wx[ph, f] = np.diag(rng.uniform(0, 10, 4) * (rng.random(4) < 0.8))
        Wu = np.zeros((2, 2, 2))
        Wu[:, a, a] = rng.uniform(0, 1, 2) if trial != 2 else 0.0
        p = pr._replace(Uref=Uref, Wx=Wx, Wu=Wu, n_track=int(rng.integers(0, n + 1)))
        X, F, E = np.empty((n, 4)), np.empty((n - 1, 4, 6)), np.empty((n, 4))
        cm.rollout(p.pv, p.x0 + rng.uniform(-1, 1, 4), p.dt, U, X, p.lo, p.hi, F)
        cm.cost(p, X, U, a, E)
        if trial == 3:
            E[::3] = -0.0
        for regu in (0.01, 1.0, 1e4):
            K, k, Kr, kr = (np.full((n, 2, 4), 7.0), np.full((n, 2), 7.0),
                            np.full((n, 2, 4), 7.0), np.full((n, 2), 7.0))
            got = cm._backward(p, U, F, E, K, k, regu, a)
            want = _reference_backward(p, U, F, E, Kr, kr, regu, a)
            assert _bits(got) == _bits(want)
            np.testing.assert_array_equal(_bits(K), _bits(Kr))
            np.testing.assert_array_equal(_bits(k), _bits(kr))


def test_fmod_shortcut_is_c_fmod_bit_for_bit(rng):
    v = np.concatenate([rng.uniform(-40, 40, 20000), rng.uniform(-7, 7, 20000),
                        [0.0, -0.0, 2 * np.pi, -2 * np.pi, np.nextafter(2 * np.pi, 0),
                         -np.nextafter(2 * np.pi, 0), np.inf, -np.inf, np.nan, 1e300, 5e-324]])

    @numba.njit
    def both(v, out, ref):
        for i in range(v.size):
            out[i] = cm._fmod_2pi(v[i])
            ref[i] = np.fmod(v[i], 2.0 * np.pi)

    out, ref = np.empty_like(v), np.empty_like(v)
    both(v, out, ref)
    np.testing.assert_array_equal(_bits(out), _bits(ref))


def test_solve_with_and_without_the_trial_jacobians_is_the_same(rng):
    """The MPC's form (the trials' Jacobians taken, none in the last trial) against the
    plain one (linearise every iteration)."""
    problem = paper_problem("acrobot", "M1", N=50, dt=0.002)
    pr = problem_arrays(problem)
    for max_iter, atol in ((6, 0.0), (10, 1e-3)):
        opts = ILQROptions(solver="community", rtol=0.0, max_iter=max_iter, atol=atol,
                           mu_init=1.0, mu_min=0.01, mu_max=1e4, mu_up=2.0,
                           mu_down=0.7).as_array()
        U0 = np.zeros((problem.N + 1, 2))
        U0[:, 1] = rng.uniform(-1, 1, problem.N + 1)
        runs = []
        for with_fn in (False, True):
            ws = kn.workspace(problem.N + 1, max_iter)
            ws.U[:] = U0
            out = cm.solve(pr, opts, ws, np.empty_like(ws.F) if with_fn else None)
            runs.append((out, ws.X.copy(), ws.U.copy(), ws.K.copy(), ws.k.copy(),
                         ws.hist.copy()))
        assert runs[0][0] == runs[1][0]
        for got, want in zip(runs[1][1:], runs[0][1:]):
            np.testing.assert_array_equal(_bits(got), _bits(want))
