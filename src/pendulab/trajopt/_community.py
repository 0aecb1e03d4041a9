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
from numba.extending import register_jitable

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
    Problem,
)

#: Their offset on the angle errors (rad).
ANGLE_EPS = 1e-6
_TWO_PI = 2.0 * np.pi


@numba.njit(cache=True, inline="always")
def _clip(v, lo, hi):
    """``v`` clipped into ``[lo, hi]``."""
    return lo if v < lo else (hi if v > hi else v)


@numba.njit(cache=True, inline="always")
def _fmod_2pi(v):
    """C's ``fmod(v, 2 pi)``, bit for bit, without the library call inside ``(-2 pi, 2 pi)``.

    There ``fmod`` returns ``v`` itself (exactly ``v - 0 * 2 pi``, the sign of a zero kept).
    """
    return v if abs(v) < _TWO_PI else np.fmod(v, _TWO_PI)


@numba.njit(cache=True, inline="always")
def _error(X, i, Xr, j):
    """Their error of knot ``i`` of ``X`` to row ``j`` of ``Xr`` (4-tuple)."""
    return (_fmod_2pi(X[i, 0]) - Xr[j, 0] + ANGLE_EPS,
            _fmod_2pi(X[i, 1] + np.pi) - np.pi - Xr[j, 1] + ANGLE_EPS,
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
def rollout(pv, x0, dt, U, X, lo, hi, F=None):
    """Roll ``U`` out from ``x0`` into ``X``, each step with its input clipped into the box.

    With ``F`` (N, 4, 6), also the step Jacobians at ``(X[i], U[i])`` (:func:`linearize`'s,
    bit for bit) from the RK4 stages the rollout steps with (a knot inside the limits).
    """
    for j in range(4):
        X[0, j] = x0[j]
    for i in range(X.shape[0] - 1):
        x = (X[i, 0], X[i, 1], X[i, 2], X[i, 3])
        uf = (U[i, 0], U[i, 1])
        u = (_clip(uf[0], lo[0], hi[0]), _clip(uf[1], lo[1], hi[1]))
        if F is None:
            xn = rk4(pv, x, u, dt)
        else:
            xn = _step_and_knot(pv, dt, x, uf, u, F, i)
        for j in range(4):
            X[i + 1, j] = xn[j]


@register_jitable(inline="always")
def _knot_numbers(pv, dt, x, u):
    """The RK4 step of ``u`` from ``x`` (4-, 2-tuples) and the numbers of its Jacobian.

    Returns ``(xn, A2, A3, B2, B3)``: the step (:data:`~pendulab.dynamics.integrators.rk4`'s,
    bit for bit), rows 2 and 3 of ``A`` (4-tuples; rows 0 and 1 are ``I + dt``'s) and of
    ``B`` (2-tuples, both inputs). One evaluation per RK4 stage point gives both its
    accelerations (the next stage's slope) and its state Jacobian, from the same sines;
    the input columns are taken at the first stage only (``B = dt M(x)^-1 D``), so the
    other stages' are not computed.
    """
    a1, a2, j1, ju = eq.acceleration_and_state_jacobian(pv, x[0], x[1], x[2], x[3], u[0], u[1])
    k1 = (x[2], x[3], a1, a2)
    y2 = (x[0] + 0.5 * dt * k1[0], x[1] + 0.5 * dt * k1[1],
          x[2] + 0.5 * dt * k1[2], x[3] + 0.5 * dt * k1[3])
    a1, a2, j2, _ = eq.acceleration_and_state_jacobian(pv, y2[0], y2[1], y2[2], y2[3], u[0],
                                                       u[1])
    k2 = (y2[2], y2[3], a1, a2)
    y3 = (x[0] + 0.5 * dt * k2[0], x[1] + 0.5 * dt * k2[1],
          x[2] + 0.5 * dt * k2[2], x[3] + 0.5 * dt * k2[3])
    a1, a2, j3, _ = eq.acceleration_and_state_jacobian(pv, y3[0], y3[1], y3[2], y3[3], u[0],
                                                       u[1])
    k3 = (y3[2], y3[3], a1, a2)
    y4 = (x[0] + dt * k3[0], x[1] + dt * k3[1], x[2] + dt * k3[2], x[3] + dt * k3[3])
    a1, a2, j4, _ = eq.acceleration_and_state_jacobian(pv, y4[0], y4[1], y4[2], y4[3], u[0],
                                                       u[1])
    k4 = (y4[2], y4[3], a1, a2)
    w = dt / 6.0
    xn = (x[0] + w * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
          x[1] + w * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
          x[2] + w * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
          x[3] + w * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]))
    # F[2 + r, c] = I[2 + r, c] + dt (J1 + 2 J2 + 2 J3 + J4)[r, c] / 6, as written into F
    A2 = (0.0 + dt * (j1[0] + 2.0 * j2[0] + 2.0 * j3[0] + j4[0]) / 6.0,
          0.0 + dt * (j1[1] + 2.0 * j2[1] + 2.0 * j3[1] + j4[1]) / 6.0,
          1.0 + dt * (j1[2] + 2.0 * j2[2] + 2.0 * j3[2] + j4[2]) / 6.0,
          0.0 + dt * (j1[3] + 2.0 * j2[3] + 2.0 * j3[3] + j4[3]) / 6.0)
    A3 = (0.0 + dt * (j1[4] + 2.0 * j2[4] + 2.0 * j3[4] + j4[4]) / 6.0,
          0.0 + dt * (j1[5] + 2.0 * j2[5] + 2.0 * j3[5] + j4[5]) / 6.0,
          0.0 + dt * (j1[6] + 2.0 * j2[6] + 2.0 * j3[6] + j4[6]) / 6.0,
          1.0 + dt * (j1[7] + 2.0 * j2[7] + 2.0 * j3[7] + j4[7]) / 6.0)
    return xn, A2, A3, (dt * ju[0], dt * ju[1]), (dt * ju[2], dt * ju[3])


@register_jitable(inline="always")
def _write_knot(F, i, dt, A2, A3, B2, B3):
    """Write the step Jacobian ``F[i] = [A | B]`` from :func:`_knot_numbers`' rows."""
    for r in range(2):
        for c in range(6):
            F[i, r, c] = 0.0
        F[i, r, r] = 1.0
        F[i, r, 2 + r] = dt
    for c in range(4):
        F[i, 2, c] = A2[c]
        F[i, 3, c] = A3[c]
    for c in range(2):
        F[i, 2, 4 + c] = B2[c]
        F[i, 3, 4 + c] = B3[c]


@numba.njit(cache=True)
def _knot(pv, dt, x, u, F, i):
    """Their step Jacobian ``F[i]`` at ``(x, u)`` (4-, 2-tuples); returns the RK4 step of ``u``.

    The numbers of separate ``state_derivative`` and ``jacobian`` calls, bit for bit
    (:func:`_knot_numbers`); the returned step is
    :data:`~pendulab.dynamics.integrators.rk4`'s, bit for bit.
    """
    xn, A2, A3, B2, B3 = _knot_numbers(pv, dt, x, u)
    _write_knot(F, i, dt, A2, A3, B2, B3)
    return xn


@register_jitable(inline="always")
def _step_and_knot(pv, dt, x, uf, u, F, i):
    """The RK4 step of the clipped input ``u`` from ``x``; ``F[i]`` at the unclipped ``uf``.

    Inside the limits (``u == uf``) one pass over the RK4 stages gives both, inlined; a
    clipped knot takes :func:`_knot` and a separate step.
    """
    if u[0] == uf[0] and u[1] == uf[1]:
        xn, A2, A3, B2, B3 = _knot_numbers(pv, dt, x, uf)
        _write_knot(F, i, dt, A2, A3, B2, B3)
        return xn
    _knot(pv, dt, x, uf, F, i)
    return rk4(pv, x, u, dt)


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
    return _backward(pr, ws.U, ws.F, E, ws.K, ws.k, regu, a)


@register_jitable(inline="always")
def _times_a(v, s, A2, A3):
    """``(v A)[c]`` for a row ``v`` (4-tuple) and ``A`` of :func:`_knot_numbers`.

    ``A``'s rows 0 and 1 are ``(1, 0, dt, 0)``, ``(0, 1, 0, dt)`` (``s = (1, dt)``); their
    zero entries' terms are left out of the sums, which then give the numbers of the full
    4-term sums from 0 in the same order, bit for bit (for finite ``v``: adding a product
    ``+-0`` to a sum that started at ``+0`` changes nothing, and such a sum is never
    ``-0``).
    """
    return (((0.0 + v[0] * s[0]) + v[2] * A2[0]) + v[3] * A3[0],
            ((0.0 + v[1] * s[0]) + v[2] * A2[1]) + v[3] * A3[1],
            ((0.0 + v[0] * s[1]) + v[2] * A2[2]) + v[3] * A3[2],
            ((0.0 + v[1] * s[1]) + v[2] * A2[3]) + v[3] * A3[3])


@register_jitable(inline="always")
def _at_row(sc, Pq, a2, a3, P2, P3):
    """A row ``c`` of ``A^T P`` (4-tuple), as :func:`_times_a` leaves out ``A``'s zeros.

    ``A``'s column ``c`` is ``(sc, 0, a2, a3)`` (``c`` even; ``Pq = P0``) or ``(0, sc, a2,
    a3)`` (``c`` odd; ``Pq = P1``), with ``sc`` 1 or ``dt``; ``P2``, ``P3`` are ``P``'s rows.
    """
    return (((0.0 + sc * Pq[0]) + a2 * P2[0]) + a3 * P3[0],
            ((0.0 + sc * Pq[1]) + a2 * P2[1]) + a3 * P3[1],
            ((0.0 + sc * Pq[2]) + a2 * P2[2]) + a3 * P3[2],
            ((0.0 + sc * Pq[3]) + a2 * P2[3]) + a3 * P3[3])


@register_jitable(inline="always")
def _value_row(c, Qxx_c, Qux, Kc, K4, Quu):
    """Row ``c`` of their ``Vxx = Qxx + Qux^T K + K^T Qux + K^T Quu K`` (4-tuple)."""
    return (Qxx_c[0] + Qux[c] * K4[0] + Kc * Qux[0] + Kc * Quu * K4[0],
            Qxx_c[1] + Qux[c] * K4[1] + Kc * Qux[1] + Kc * Quu * K4[1],
            Qxx_c[2] + Qux[c] * K4[2] + Kc * Qux[2] + Kc * Quu * K4[2],
            Qxx_c[3] + Qux[c] * K4[3] + Kc * Qux[3] + Kc * Quu * K4[3])


@numba.njit(cache=True)
def _backward(pr, U, F, E, K, k, regu, a):
    """:func:`backward_pass` on the inputs ``U``, Jacobians ``F`` and errors ``E`` (N+1, 4).

    The value function's rows are 4-tuples carried through the sweep (registers, no
    scratch memory), and the products with ``A`` and ``b`` leave out the terms of their
    known zeros (``A``'s rows 0, 1, ``b``'s entries 0, 1; see :func:`_times_a`); sums whose
    first term may be ``-0`` (``Qu``, ``Quu``, ``Qx``) keep every term. The numbers are those
    of the full 4 x 4 products, bit for bit.
    """
    Uref, Wx, Wu, n_track, scale, dt = pr.Uref, pr.Wx, pr.Wu, pr.n_track, pr.scale, pr.dt
    N = E.shape[0] - 1
    s = (1.0, dt)
    ph = 0 if N < n_track else 1
    e = E[N]
    w0, w1, w2, w3 = (2.0 * Wx[ph, 1, 0, 0], 2.0 * Wx[ph, 1, 1, 1], 2.0 * Wx[ph, 1, 2, 2],
                      2.0 * Wx[ph, 1, 3, 3])
    Vx = (w0 * e[0], w1 * e[1], w2 * e[2], w3 * e[3])
    V0 = (w0, 0.0, 0.0, 0.0)
    V1 = (0.0, w1, 0.0, 0.0)
    V2 = (0.0, 0.0, w2, 0.0)
    V3 = (0.0, 0.0, 0.0, w3)
    expected = 0.0
    for i in range(N - 1, -1, -1):
        ph = 0 if i < n_track else 1
        e = E[i]
        A2 = (F[i, 2, 0], F[i, 2, 1], F[i, 2, 2], F[i, 2, 3])
        A3 = (F[i, 3, 0], F[i, 3, 1], F[i, 3, 2], F[i, 3, 3])
        b2 = F[i, 2, 4 + a]
        b3 = F[i, 3, 4 + a]
        # P = Vxx A
        P0 = _times_a(V0, s, A2, A3)
        P1 = _times_a(V1, s, A2, A3)
        P2 = _times_a(V2, s, A2, A3)
        P3 = _times_a(V3, s, A2, A3)
        r2 = 2.0 * scale * Wu[ph, a, a]
        Qu = r2 * (U[i, a] - Uref[i, a])
        Qu += 0.0 * Vx[0]
        Qu += 0.0 * Vx[1]
        Qu += b2 * Vx[2]
        Qu += b3 * Vx[3]
        Quu = 2.0 * scale * Wu[ph, a, a]
        Quu += 0.0 * ((0.0 + V0[2] * b2) + V0[3] * b3)
        Quu += 0.0 * ((0.0 + V1[2] * b2) + V1[3] * b3)
        Quu += b2 * ((0.0 + V2[2] * b2) + V2[3] * b3)
        Quu += b3 * ((0.0 + V3[2] * b2) + V3[3] * b3)
        q0, q1, q2, q3 = (2.0 * scale * Wx[ph, 0, 0, 0], 2.0 * scale * Wx[ph, 0, 1, 1],
                          2.0 * scale * Wx[ph, 0, 2, 2], 2.0 * scale * Wx[ph, 0, 3, 3])
        # Qx = q e + A^T Vx, every term (A's rows 0, 1: (1, 0, dt, 0), (0, 1, 0, dt))
        Qx = (q0 * e[0] + 1.0 * Vx[0] + 0.0 * Vx[1] + A2[0] * Vx[2] + A3[0] * Vx[3],
              q1 * e[1] + 0.0 * Vx[0] + 1.0 * Vx[1] + A2[1] * Vx[2] + A3[1] * Vx[3],
              q2 * e[2] + dt * Vx[0] + 0.0 * Vx[1] + A2[2] * Vx[2] + A3[2] * Vx[3],
              q3 * e[3] + 0.0 * Vx[0] + dt * Vx[1] + A2[3] * Vx[2] + A3[3] * Vx[3])
        Qux = ((0.0 + b2 * P2[0]) + b3 * P3[0], (0.0 + b2 * P2[1]) + b3 * P3[1],
               (0.0 + b2 * P2[2]) + b3 * P3[2], (0.0 + b2 * P2[3]) + b3 * P3[3])
        Qxx0 = _at_row(1.0, P0, A2[0], A3[0], P2, P3)
        Qxx1 = _at_row(1.0, P1, A2[1], A3[1], P2, P3)
        Qxx2 = _at_row(dt, P0, A2[2], A3[2], P2, P3)
        Qxx3 = _at_row(dt, P1, A2[3], A3[3], P2, P3)
        Qxx0 = (Qxx0[0] + q0, Qxx0[1], Qxx0[2], Qxx0[3])
        Qxx1 = (Qxx1[0], Qxx1[1] + q1, Qxx1[2], Qxx1[3])
        Qxx2 = (Qxx2[0], Qxx2[1], Qxx2[2] + q2, Qxx2[3])
        Qxx3 = (Qxx3[0], Qxx3[1], Qxx3[2], Qxx3[3] + q3)
        inv = 1.0 / (Quu + regu)
        kk = -inv * Qu
        k[i, 0] = 0.0
        k[i, 1] = 0.0
        k[i, a] = kk
        K4 = (-inv * Qux[0], -inv * Qux[1], -inv * Qux[2], -inv * Qux[3])
        for c in range(4):
            K[i, 1 - a, c] = 0.0
            K[i, a, c] = K4[c]
        Vx = (Qx[0] + K4[0] * Qu + 0.5 * (Qux[0] * kk + K4[0] * Quu * kk),
              Qx[1] + K4[1] * Qu + 0.5 * (Qux[1] * kk + K4[1] * Quu * kk),
              Qx[2] + K4[2] * Qu + 0.5 * (Qux[2] * kk + K4[2] * Quu * kk),
              Qx[3] + K4[3] * Qu + 0.5 * (Qux[3] * kk + K4[3] * Quu * kk))
        V0 = _value_row(0, Qxx0, Qux, K4[0], K4, Quu)
        V1 = _value_row(1, Qxx1, Qux, K4[1], K4, Quu)
        V2 = _value_row(2, Qxx2, Qux, K4[2], K4, Quu)
        V3 = _value_row(3, Qxx3, Qux, K4[3], K4, Quu)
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
        else:
            xn = _step_and_knot(pv, dt, x, uf, u, Fn, i)
        for j in range(4):
            Xn[i + 1, j] = xn[j]
    return cost(pr, Xn, Un, a, En)


@numba.njit(cache=True)
def solve(pr, opts, ws, Fn=None):
    """Their iLQR on ``pr`` from the inputs ``ws.U`` (module doc); works in place in ``ws``.

    With a work array ``Fn`` (N, 4, 6), the first rollout also linearises and each forward
    pass writes its trial's Jacobians there, which an accepted step takes, so no iteration
    linearises (the same numbers: a rejected step leaves ``X``, ``U`` and so ``F`` as they
    were); the trial of the last iteration (``max_iter``, or an expected reduction below
    ``atol``) takes none, as nothing follows it (``ws.F`` then holds the last linearised
    iterate's). An accepted step swaps the iterate's and the trial's arrays (``X``, ``U``,
    ``F``, the errors) rather than copying them; the iterate is copied back into ``ws``
    once, at the end (``ws.Xn``, ``ws.Un``, ``Fn`` then hold some trial or iterate).

    Returns ``(n_iterations, status, mu)`` as :func:`~._kernels.solve` does (``ST_*``
    codes: converged when the expected reduction fell below ``atol``). ``hist[0..n]``
    holds the cost after each iteration; ``K``, ``k`` the gains of the last backward pass.
    """
    q = pr
    pv = eq.param_tuple(q.pv)  # constants in registers (see param_tuple)
    pr = Problem(pv, q.x0, q.dt, q.Xref, q.Uref, q.Wx, q.Wu, q.We, q.Eref, q.n_track, q.scale,
                 q.lo, q.hi)
    lo, hi, dt = pr.lo, pr.hi, pr.dt
    X, U, Xn, Un, F, K, k, hist = ws.X, ws.U, ws.Xn, ws.Un, ws.F, ws.K, ws.k, ws.hist
    a = active_input(q.pv, lo, hi)
    N = X.shape[0] - 1
    for i in range(N):
        U[i, 1 - a] = 0.0
    E = np.empty((N + 1, 4))
    En = np.empty((N + 1, 4))
    if Fn is None:
        rollout(pv, pr.x0, dt, U, X, lo, hi)
    else:  # the first rollout also linearises (the same stages)
        rollout(pv, pr.x0, dt, U, X, lo, hi, F)
    J = cost(pr, X, U, a, E)
    hist[0] = J
    regu = opts[O_MU0]
    if not np.isfinite(J):
        return 0, ST_NONFINITE, regu
    Ft = F
    if Fn is not None:
        Ft = Fn
    swapped = fswapped = False
    status = ST_MAX_ITER
    it = 0
    max_iter = int(opts[O_MAX_ITER])
    for _ in range(max_iter):
        it += 1
        if Fn is None:
            linearize(pv, dt, X, U, F)
        expected = _backward(pr, U, F, E, K, k, regu, a)
        # the trial of the last iteration (the limit or the stop below) needs no Jacobians
        linear = Fn is not None and it < max_iter and not expected < opts[O_ATOL]
        if linear:
            Jn = _forward(pr, X, U, K, k, Xn, Un, Ft, En, a)
        else:
            Jn = _forward(pr, X, U, K, k, Xn, Un, None, En, a)
        if J - Jn > 0.0:
            X, Xn = Xn, X
            U, Un = Un, U
            E, En = En, E
            swapped = not swapped
            if linear:
                F, Ft = Ft, F
                fswapped = not fswapped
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
    if fswapped:
        ws.F[:] = F
    return it, status, regu
