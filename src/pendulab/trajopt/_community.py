"""The community's iLQR (their C++ ``ilqr.cpp``) as a compiled solver on pendulab's data.

``solver: community`` of :class:`~pendulab.trajopt.ILQROptions`: the iLQR that the
community's ``ilqr-mpc`` leaderboard entry runs, rewritten from the facts of their code
(``docs/trajopt.md`` lists them). It takes the same :class:`~._kernels.Problem` and
:class:`~._kernels.Workspace` as :func:`~._kernels.solve` and differs from it in:

- **one input**, the active one (their ``n_u = 1``); the passive input stays 0;
- **torque limits** in the dynamics only: every RK4 step clips its input into
  ``[lo, hi]`` (their simulator's step), while the iterate, the cost and the derivatives
  keep the unclipped input; no box constraint in the backward pass;
- **step Jacobians** approximated as ``A = I + dt (J(x) + 2 J(y2) + 2 J(y3) + J(y4)) / 6``
  (the continuous Jacobian ``J`` at the RK4 stage points, unclipped input) and
  ``B = dt M(x)^-1 D``, not the exact derivative of the step;
- **cost**: diagonal weights; angle errors ``fmod(q1, 2 pi) - q1_ref + 1e-6`` and
  ``fmod(q2 + pi, 2 pi) - pi - q2_ref + 1e-6`` (C's ``fmod``, sign of the dividend), the
  velocity errors as they are;
- **regularisation** additive, ``Quu + mu``; ``mu`` times ``mu_down`` after a step that
  lowers the cost at all (their 0.7), else times ``mu_up`` (their 2) unless it already is
  ``mu_max`` (then stop), kept in ``[mu_min, mu_max]``;
- **value update** ``Vx = Qx + K^T Qu + (Qux^T k + K^T Quu k) / 2`` (their formula),
  ``Vxx = Qxx + Qux^T K + K^T Qux + K^T Quu K``; expected reduction
  ``sum(-Qu k - k Quu k / 2)``;
- **iteration**: backward pass, then always the full-step forward pass
  ``u = U + k + K (x - X)``; then stop when the expected reduction is below ``atol``.
"""

from __future__ import annotations

import numba
import numpy as np

from ..dynamics import equations as eq
from ..dynamics.integrators import rk4
from ._kernels import (
    O_ATOL,
    O_MAX_ITER,
    O_MU0,
    O_MU_DOWN,
    O_MU_MAX,
    O_MU_MIN,
    O_MU_UP,
    ST_CONVERGED,
    ST_MAX_ITER,
    ST_NONFINITE,
    ST_REG_LIMIT,
)

#: Their offset on the angle errors (rad).
ANGLE_EPS = 1e-6
_TWO_PI = 2.0 * np.pi


@numba.njit(cache=True, inline="always")
def _clip(v, lo, hi):
    """``v`` clipped into ``[lo, hi]``."""
    return lo if v < lo else (hi if v > hi else v)


@numba.njit(cache=True, inline="always")
def _error(X, i, Xr, j):
    """Their error of knot ``i`` of ``X`` to row ``j`` of ``Xr`` (4-tuple)."""
    return (np.fmod(X[i, 0], _TWO_PI) - Xr[j, 0] + ANGLE_EPS,
            np.fmod(X[i, 1] + np.pi, _TWO_PI) - np.pi - Xr[j, 1] + ANGLE_EPS,
            X[i, 2] - Xr[j, 2], X[i, 3] - Xr[j, 3])


@numba.njit(cache=True)
def active_input(pv, lo, hi):
    """Index of the one actuated input with a nonzero range, or -1 if not exactly one."""
    act0 = pv[eq.D1] != 0.0 and hi[0] > lo[0]
    act1 = pv[eq.D2] != 0.0 and hi[1] > lo[1]
    if act0 == act1:
        return -1
    return 0 if act0 else 1


@numba.njit(cache=True)
def cost(pr, X, U, a, E=None):
    """Their cost of ``(X, U)`` (N+1 knots) with the active input ``a``.

    ``scale sum_{i<N} (sum_j Q_jj e_ij^2 + R_aa du_i^2) + sum_j Qf_jj e_Nj^2``. With ``E``
    (N+1, 4), also the errors ``e`` (:func:`_error`), which :func:`_backward` reads.
    """
    Xref, Uref, Wx, Wu, n_track, scale = pr.Xref, pr.Uref, pr.Wx, pr.Wu, pr.n_track, \
        pr.scale
    N = X.shape[0] - 1
    J = 0.0
    for i in range(N):
        ph = 0 if i < n_track else 1
        e = _error(X, i, Xref, i)
        if E is not None:
            for j in range(4):
                E[i, j] = e[j]
        du = U[i, a] - Uref[i, a]
        c = Wu[ph, a, a] * du * du
        for j in range(4):
            c += Wx[ph, 0, j, j] * e[j] * e[j]
        J += c
    ph = 0 if N < n_track else 1
    e = _error(X, N, Xref, N)
    if E is not None:
        for j in range(4):
            E[N, j] = e[j]
    f = 0.0
    for j in range(4):
        f += Wx[ph, 1, j, j] * e[j] * e[j]
    return scale * J + f


@numba.njit(cache=True)
def rollout(pv, x0, dt, U, X, lo, hi):
    """Roll ``U`` out from ``x0`` into ``X``, each step with its input clipped into the box."""
    for j in range(4):
        X[0, j] = x0[j]
    for i in range(X.shape[0] - 1):
        u = (_clip(U[i, 0], lo[0], hi[0]), _clip(U[i, 1], lo[1], hi[1]))
        xn = rk4(pv, (X[i, 0], X[i, 1], X[i, 2], X[i, 3]), u, dt)
        for j in range(4):
            X[i + 1, j] = xn[j]


@numba.njit(cache=True)
def _stage(pv, y, u):
    """``(ddq1, ddq2, jacobian)`` at the stage point ``y`` (4-tuple), input ``u`` (2-tuple).

    :func:`~pendulab.dynamics.equations.acceleration_and_jacobian` inlined once here (inlined
    four times into :func:`linearize`, numba's IR checks warn).
    """
    return eq.acceleration_and_jacobian(pv, y[0], y[1], y[2], y[3], u[0], u[1])


@numba.njit(cache=True)
def _knot(pv, dt, x, u, F, i):
    """Their step Jacobian ``F[i]`` at ``(x, u)`` (4-, 2-tuples); returns the RK4 step of ``u``.

    One evaluation per RK4 stage point gives both its accelerations (the next stage's
    slope) and its Jacobian, from the same sines: the numbers of separate
    ``state_derivative`` and ``jacobian`` calls, bit for bit, in 4 evaluations, not 7;
    the returned step is :data:`~pendulab.dynamics.integrators.rk4`'s, bit for bit.
    """
    a1, a2, j1 = _stage(pv, x, u)
    k1 = (x[2], x[3], a1, a2)
    y2 = (x[0] + 0.5 * dt * k1[0], x[1] + 0.5 * dt * k1[1],
          x[2] + 0.5 * dt * k1[2], x[3] + 0.5 * dt * k1[3])
    a1, a2, j2 = _stage(pv, y2, u)
    k2 = (y2[2], y2[3], a1, a2)
    y3 = (x[0] + 0.5 * dt * k2[0], x[1] + 0.5 * dt * k2[1],
          x[2] + 0.5 * dt * k2[2], x[3] + 0.5 * dt * k2[3])
    a1, a2, j3 = _stage(pv, y3, u)
    k3 = (y3[2], y3[3], a1, a2)
    y4 = (x[0] + dt * k3[0], x[1] + dt * k3[1], x[2] + dt * k3[2], x[3] + dt * k3[3])
    a1, a2, j4 = _stage(pv, y4, u)
    k4 = (y4[2], y4[3], a1, a2)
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
    w = dt / 6.0
    return (x[0] + w * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            x[1] + w * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
            x[2] + w * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
            x[3] + w * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]))


@numba.njit(cache=True)
def linearize(pv, dt, X, U, F):
    """Their step Jacobians ``F[i] = [A | B]`` (N, 4, 6) at ``(X[i], U[i])`` (module doc)."""
    for i in range(F.shape[0]):
        _knot(pv, dt, (X[i, 0], X[i, 1], X[i, 2], X[i, 3]), (U[i, 0], U[i, 1]), F, i)


@numba.njit(cache=True)
def backward_pass(pr, ws, regu, a):
    """Their Riccati sweep with ``Quu + regu``; writes ``ws.K``, ``ws.k`` (input ``a``).

    Returns the expected cost reduction ``sum(-Qu k - k Quu k / 2)``.
    """
    E = np.empty((ws.X.shape[0], 4))
    cost(pr, ws.X, ws.U, a, E)
    return _backward(pr, ws.U, ws.F, E, ws.K, ws.k, regu, a, np.empty(_N_SCRATCH))


#: Length of :func:`_backward`'s scratch array (``Vx``, ``Vxx``, ``Qx``, ``Qux``, ``Qxx``,
#: ``P``, ``b``).
_N_SCRATCH = 4 + 16 + 4 + 4 + 16 + 16 + 4


@numba.njit(cache=True)
def _backward(pr, U, F, E, K, k, regu, a, w):
    """:func:`backward_pass` on the inputs ``U``, Jacobians ``F`` and errors ``E`` (N+1, 4).

    ``w`` (``_N_SCRATCH``) is scratch space, so the sweep allocates nothing.
    """
    Uref, Wx, Wu, n_track, scale = pr.Uref, pr.Wx, pr.Wu, pr.n_track, pr.scale
    N = E.shape[0] - 1
    Vx = w[0:4]
    Vxx = w[4:20].reshape((4, 4))
    Qx = w[20:24]
    Qux = w[24:28]
    Qxx = w[28:44].reshape((4, 4))
    P = w[44:60].reshape((4, 4))
    b = w[60:64]
    Vxx[:] = 0.0
    ph = 0 if N < n_track else 1
    e = E[N]
    for j in range(4):
        Vx[j] = 2.0 * Wx[ph, 1, j, j] * e[j]
        Vxx[j, j] = 2.0 * Wx[ph, 1, j, j]
    expected = 0.0
    for i in range(N - 1, -1, -1):
        ph = 0 if i < n_track else 1
        e = E[i]
        for r in range(4):
            b[r] = F[i, r, 4 + a]
        # P = Vxx A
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


@numba.njit(cache=True)
def forward_pass(pr, ws, a, Fn=None):
    """The full step ``u = U + k + K (x - X)`` of input ``a`` into ``Xn``, ``Un``; its cost.

    With ``Fn`` (N, 4, 6), also the trial's step Jacobians (:func:`linearize` at ``(Xn,
    Un)``, bit for bit): a knot whose input is inside the limits steps with the same RK4
    stages its Jacobian needs.
    """
    return _forward(pr, ws.X, ws.U, ws.K, ws.k, ws.Xn, ws.Un, Fn, None, a)


@numba.njit(cache=True)
def _forward(pr, X, U, K, k, Xn, Un, Fn, En, a):
    """:func:`forward_pass` from the iterate ``(X, U)`` into ``(Xn, Un)``, ``Fn``.

    With ``En`` (N+1, 4), also the trial's errors (:func:`cost`).
    """
    pv, dt, lo, hi = pr.pv, pr.dt, pr.lo, pr.hi
    for j in range(4):
        Xn[0, j] = X[0, j]
    for i in range(X.shape[0] - 1):
        v = U[i, a] + k[i, a]
        for j in range(4):
            v += K[i, a, j] * (Xn[i, j] - X[i, j])
        Un[i, a] = v
        Un[i, 1 - a] = 0.0
        x = (Xn[i, 0], Xn[i, 1], Xn[i, 2], Xn[i, 3])
        uf = (Un[i, 0], Un[i, 1])
        u = (_clip(uf[0], lo[0], hi[0]), _clip(uf[1], lo[1], hi[1]))
        if Fn is None:
            xn = rk4(pv, x, u, dt)
        elif u[0] == uf[0] and u[1] == uf[1]:
            xn = _knot(pv, dt, x, uf, Fn, i)
        else:
            _knot(pv, dt, x, uf, Fn, i)
            xn = rk4(pv, x, u, dt)
        for j in range(4):
            Xn[i + 1, j] = xn[j]
    return cost(pr, Xn, Un, a, En)


@numba.njit(cache=True)
def solve(pr, opts, ws, Fn=None):
    """Their iLQR on ``pr`` from the inputs ``ws.U`` (module doc); works in place in ``ws``.

    With a work array ``Fn`` (N, 4, 6), each forward pass writes its trial's Jacobians there
    and an accepted step takes them, so only the first iteration linearises (the same
    numbers: a rejected step leaves ``X``, ``U`` and so ``F`` as they were). An accepted
    step swaps the iterate's and the trial's arrays (``X``, ``U``, ``F``, the errors)
    rather than copying them; the iterate is copied back into ``ws`` once, at the end
    (``ws.Xn``, ``ws.Un``, ``Fn`` then hold some trial or iterate).

    Returns ``(n_iterations, status, mu)`` as :func:`~._kernels.solve` does (``ST_*``
    codes: converged when the expected reduction fell below ``atol``). ``hist[0..n]``
    holds the cost after each iteration; ``K``, ``k`` the gains of the last backward pass.
    """
    pv, lo, hi, dt = pr.pv, pr.lo, pr.hi, pr.dt
    X, U, Xn, Un, F, K, k, hist = ws.X, ws.U, ws.Xn, ws.Un, ws.F, ws.K, ws.k, ws.hist
    a = active_input(pv, lo, hi)
    N = X.shape[0] - 1
    for i in range(N):
        U[i, 1 - a] = 0.0
    E = np.empty((N + 1, 4))
    En = np.empty((N + 1, 4))
    w = np.empty(_N_SCRATCH)
    rollout(pv, pr.x0, dt, U, X, lo, hi)
    J = cost(pr, X, U, a, E)
    hist[0] = J
    regu = opts[O_MU0]
    if not np.isfinite(J):
        return 0, ST_NONFINITE, regu
    Ft = F
    if Fn is not None:
        Ft = Fn
    swapped = False
    status = ST_MAX_ITER
    it = 0
    for _ in range(int(opts[O_MAX_ITER])):
        it += 1
        if Fn is None or it == 1:
            linearize(pv, dt, X, U, F)
        expected = _backward(pr, U, F, E, K, k, regu, a, w)
        if Fn is None:
            Jn = _forward(pr, X, U, K, k, Xn, Un, None, En, a)
        else:
            Jn = _forward(pr, X, U, K, k, Xn, Un, Ft, En, a)
        if J - Jn > 0.0:
            X, Xn = Xn, X
            U, Un = Un, U
            E, En = En, E
            swapped = not swapped
            if Fn is not None:
                F, Ft = Ft, F
            J = Jn
            regu *= opts[O_MU_DOWN]
        else:
            if regu >= opts[O_MU_MAX]:
                hist[it] = J
                status = ST_REG_LIMIT
                break
            regu *= opts[O_MU_UP]
        regu = min(max(regu, opts[O_MU_MIN]), opts[O_MU_MAX])
        hist[it] = J
        if expected < opts[O_ATOL]:
            status = ST_CONVERGED
            break
    if swapped:
        ws.X[:] = X
        ws.U[:N] = U[:N]
        if Fn is not None:
            ws.F[:] = F
    return it, status, regu
