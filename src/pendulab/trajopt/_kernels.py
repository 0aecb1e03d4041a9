"""The compiled iLQR core (numba, cached): rollout, cost, backward pass, line search.

Problem data travel as plain arrays, grouped in two named tuples (numba passes them as
it passes their fields), so that the trajectory optimiser and the MPC controllers call the
same compiled functions: a :class:`Problem` (model, start, reference, weights, bounds) and a
:class:`Workspace` (the iterate, the trial rollout, Jacobians, gains, cost history).
``opts`` holds the solver settings at the ``O_*`` indices.

Cost: ``J = scale sum_{i<N} l_i + l_f``, ``l_i = e^T Q e + du^T R du + w (E - Eref)^2``,
``l_f = e^T Qf e + wf (E - Eref)^2`` with ``e = x - xref`` (angles wrapped), ``du = u - uref``.
The energy term enters the Hessian in Gauss-Newton form ``2 w Ex Ex^T``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple

import numba
import numpy as np

from ..dynamics import equations as eq
from ..dynamics.angles import wrap_to_pi
from ..dynamics.integrators import rk4
from .derivatives import energy_gradient, rk4_jacobian

if TYPE_CHECKING:
    from .._typing import FloatArray

# indices into ``opts``
O_MAX_ITER, O_RTOL, O_ATOL, O_MU0, O_MU_MIN, O_MU_MAX, O_MU_UP, O_MU_DOWN, O_LS_STEPS, \
    O_LS_DECAY, O_LS_ACCEPT, O_SOLVER = range(12)
N_OPTS = 12
# solver codes at ``O_SOLVER``: pendulab's (:func:`solve`), the community's (``_community``)
SOLVER_PENDULAB, SOLVER_COMMUNITY = 0, 1
# solver status codes
ST_MAX_ITER, ST_CONVERGED, ST_REG_LIMIT, ST_NONFINITE = 0, 1, 2, 3


class Problem(NamedTuple):
    """An iLQR problem as the compiled core reads it.

    Attributes
    ----------
    pv : ndarray, shape (19,), or tuple of 19 floats
        Model parameter vector (:func:`~pendulab.dynamics.equations.param_tuple` gives the
        tuple :func:`solve` passes on); the actuation ``D = diag(pv[D1], pv[D2])`` tells
        which inputs are free (a passive input is held at 0).
    x0 : ndarray, shape (4,)
        Start state (rad, rad/s).
    dt : float
        Step (s).
    Xref, Uref : ndarray, shape (N+1, 4) and (N+1, 2)
        The reference per knot (row N of ``Uref`` unused).
    Wx : ndarray, shape (2, 2, 4, 4)
        State weights ``[phase, stage/final]``; knots ``i < n_track`` use phase 0, the
        others phase 1 (MPC windows running past the nominal).
    Wu : ndarray, shape (2, 2, 2)
        Input weights per phase.
    We : ndarray, shape (2, 2)
        Energy weights ``[phase, stage/final]`` (1/J).
    Eref : float
        Reference energy (J).
    n_track : int
        Number of knots in phase 0.
    scale : float
        Factor on the stage-cost sum.
    lo, hi : ndarray, shape (2,)
        Input bounds (N m).
    """

    pv: Any
    x0: FloatArray
    dt: float
    Xref: FloatArray
    Uref: FloatArray
    Wx: FloatArray
    Wu: FloatArray
    We: FloatArray
    Eref: float
    n_track: int
    scale: float
    lo: FloatArray
    hi: FloatArray


class Workspace(NamedTuple):
    """The arrays :func:`solve` works in (all written; allocate once, reuse).

    Attributes
    ----------
    X, U : ndarray, shape (N+1, 4) and (N+1, 2)
        The iterate: states, and inputs (row N unused); ``U`` holds the initial inputs on
        entry, the solution on return.
    Xn, Un : ndarray, shape (N+1, 4) and (N+1, 2)
        A line-search trial rollout.
    F : ndarray, shape (N, 4, 6)
        Step Jacobians ``d x_{i+1} / d (x_i, u_i)``.
    K, k : ndarray, shape (N+1, 2, 4) and (N+1, 2)
        Feedback and feed-forward gains (row N unused).
    hist : ndarray, shape (max_iter + 1,)
        Cost after each iteration.
    """

    X: FloatArray
    U: FloatArray
    Xn: FloatArray
    Un: FloatArray
    F: FloatArray
    K: FloatArray
    k: FloatArray
    hist: FloatArray


def workspace(n_knots: int, max_iter: int) -> Workspace:
    """A zeroed :class:`Workspace` for ``n_knots`` = N + 1 knots and ``max_iter`` iterations."""
    n = int(n_knots)
    return Workspace(np.zeros((n, 4)), np.zeros((n, 2)), np.zeros((n, 4)), np.zeros((n, 2)),
                     np.zeros((n - 1, 4, 6)), np.zeros((n, 2, 4)), np.zeros((n, 2)),
                     np.zeros(int(max_iter) + 1))


@numba.njit(cache=True)
def step_jacobian(pv, x, u, dt, F):
    """RK4 step and its Jacobian from arrays: returns ``x_next`` (4,), writes ``F`` (4, 6)."""
    xn = rk4_jacobian(pv, (x[0], x[1], x[2], x[3]), (u[0], u[1]), dt, F.reshape((1, 4, 6)), 0,
                      np.empty((4, 12)))
    return np.array(xn)


# The helpers below take whole arrays plus row indices rather than row views: in numba every
# view is a reference-counted object, and creating them per knot cost a third of the time.
# For the same reason they take the arrays themselves, not the Problem tuple: each read of an
# array field of a tuple takes a new reference, and reading them per knot made the rollout
# with cost about 2x and a line-search trial 1.1-2.5x slower (benchmarks/ilqr_kernels.py);
# the kernels unpack the tuples once per call.


@numba.njit(cache=True, inline="always")
def _wrap(a):
    """:func:`wrap_to_pi` of a float, the same value, faster.

    An angle already in (-pi, pi] (the usual error to a nearby reference) skips its
    floating-point ``mod``, which returns ``pi - a`` unchanged there.
    """
    v = np.pi - a
    if 0.0 <= v < 2.0 * np.pi:
        return np.pi - v
    return wrap_to_pi(a)


@numba.njit(cache=True, inline="always")
def _error(X, i, Xr):
    """``X[i] - Xr[i]`` with wrapped angles (4-tuple)."""
    return (_wrap(X[i, 0] - Xr[i, 0]), _wrap(X[i, 1] - Xr[i, 1]),
            X[i, 2] - Xr[i, 2], X[i, 3] - Xr[i, 3])


@numba.njit(cache=True, inline="always")
def _quad4(W, ph, f, e):
    """``e^T W[ph, f] e`` for the 4-tuple ``e``."""
    s = 0.0
    for a in range(4):
        for b in range(4):
            s += e[a] * W[ph, f, a, b] * e[b]
    return s


@numba.njit(cache=True, inline="always")
def _state_cost(pv, X, i, Xref, Wx, ph, f, We, e_ref):
    """``e^T W e + w (E - Eref)^2`` of knot ``i`` (weights ``[ph, f]``, f: 0 stage, 1 final)."""
    c = _quad4(Wx, ph, f, _error(X, i, Xref))
    w_e = We[ph, f]
    if w_e != 0.0:
        de = eq.energy(pv, X[i, 0], X[i, 1], X[i, 2], X[i, 3]) - e_ref
        c += w_e * de * de
    return c


@numba.njit(cache=True, inline="always")
def _input_cost(U, Uref, i, Wu, ph):
    """``du^T Wu[ph] du`` of knot ``i``, ``du = U[i] - Uref[i]``."""
    d1 = U[i, 0] - Uref[i, 0]
    d2 = U[i, 1] - Uref[i, 1]
    return Wu[ph, 0, 0] * d1 * d1 + 2.0 * Wu[ph, 0, 1] * d1 * d2 + Wu[ph, 1, 1] * d2 * d2


@numba.njit(cache=True, inline="always")
def _state_derivs(pv, X, i, Xref, Wx, ph, f, We, e_ref, c, gx, Hxx):
    """Add the derivatives of knot ``i``'s state cost to ``gx[:4]``, ``Hxx[:4, :4]``.

    They are ``c d/dx`` and ``c d2/dx2`` (Gauss-Newton).
    """
    e = _error(X, i, Xref)
    for a in range(4):
        s = 0.0
        for b in range(4):
            s += Wx[ph, f, a, b] * e[b]
            Hxx[a, b] += 2.0 * c * Wx[ph, f, a, b]
        gx[a] += 2.0 * c * s
    w_e = We[ph, f]
    if w_e != 0.0:
        de = eq.energy(pv, X[i, 0], X[i, 1], X[i, 2], X[i, 3]) - e_ref
        ex = energy_gradient(pv, X[i, 0], X[i, 1], X[i, 2], X[i, 3])
        for a in range(4):
            gx[a] += 2.0 * c * w_e * de * ex[a]
            for b in range(4):
                Hxx[a, b] += 2.0 * c * w_e * ex[a] * ex[b]


@numba.njit(cache=True, inline="always")
def _clip(v, lo, hi):
    """``v`` clipped into ``[lo, hi]``."""
    return lo if v < lo else (hi if v > hi else v)


# The stage cost, the RK4 step and its store are written out in the loops below: the same
# arithmetic in an inlined helper (as it was) made a line-search trial 15-25% slower per knot
# (paired runs on free- and stabilising-MPC data).


@numba.njit(cache=True, inline="always")
def _final(pv, X, Xref, Wx, We, Eref, n_track):
    """Final cost of the rollout ``X`` (N+1, 4)."""
    N = X.shape[0] - 1
    return _state_cost(pv, X, N, Xref, Wx, 0 if N < n_track else 1, 1, We, Eref)


@numba.njit(cache=True)
def rollout(pr, U, X, F=None):
    """Clip ``U`` (N, 2+) into the bounds, roll out from ``pr.x0`` into ``X`` (N+1, 4).

    Returns the cost. With ``F`` (N, 4, 6), also write the step Jacobians (as
    :func:`linearize` would after the rollout, from the same RK4 stages).
    """
    pv, x0, dt, Xref, Uref, Wx, Wu, We, Eref, n_track, scale, lo, hi = pr
    Js = np.empty((4, 12))  # rk4_jacobian's scratch
    for j in range(4):
        X[0, j] = x0[j]
    J = 0.0
    for i in range(X.shape[0] - 1):
        for j in range(2):
            U[i, j] = _clip(U[i, j], lo[j], hi[j])
        ph = 0 if i < n_track else 1
        c = _state_cost(pv, X, i, Xref, Wx, ph, 0, We, Eref)
        c += _input_cost(U, Uref, i, Wu, ph)
        x, u = (X[i, 0], X[i, 1], X[i, 2], X[i, 3]), (U[i, 0], U[i, 1])
        xn = rk4(pv, x, u, dt) if F is None else rk4_jacobian(pv, x, u, dt, F, i, Js)
        for j in range(4):
            X[i + 1, j] = xn[j]
        J += c
    return scale * J + _final(pv, X, Xref, Wx, We, Eref, n_track)


@numba.njit(cache=True)
def forward_pass(pr, ws, alpha, J_cap=np.inf, Fn=None):
    """Roll out ``u = clip(U + alpha k + K (x - X))`` into ``Xn``, ``Un``; return the cost.

    ``X``, ``U``, ``K``, ``k``, ``Xn``, ``Un`` are those of the :class:`Workspace` ``ws``.
    With ``Fn`` (N, 4, 6), also write the trial's step Jacobians (as :func:`linearize` at
    ``Xn``, ``Un`` would, from the same RK4 stages; the states are the same).

    With nonnegative costs (:func:`costs_nonnegative`), a pass whose partial cost reaches
    ``J_cap`` cannot end below it: it stops there and returns ``inf`` (``Xn``, ``Un`` then
    hold a partial rollout). Partial sums of nonnegative terms only grow, also in floating
    point, so the pass is abandoned exactly when its full cost would be ``>= J_cap``.
    """
    pv, _, dt, Xref, Uref, Wx, Wu, We, Eref, n_track, scale, lo, hi = pr
    X, U, K, k, Xn, Un = ws.X, ws.U, ws.K, ws.k, ws.Xn, ws.Un
    Js = np.empty((4, 12))  # rk4_jacobian's scratch
    for j in range(4):
        Xn[0, j] = X[0, j]
    J = 0.0
    for i in range(X.shape[0] - 1):
        for r in range(2):
            v = U[i, r] + alpha * k[i, r]
            for j in range(4):
                v += K[i, r, j] * (Xn[i, j] - X[i, j])
            Un[i, r] = _clip(v, lo[r], hi[r])
        ph = 0 if i < n_track else 1
        c = _state_cost(pv, Xn, i, Xref, Wx, ph, 0, We, Eref)
        c += _input_cost(Un, Uref, i, Wu, ph)
        x, u = (Xn[i, 0], Xn[i, 1], Xn[i, 2], Xn[i, 3]), (Un[i, 0], Un[i, 1])
        xn = rk4(pv, x, u, dt) if Fn is None else rk4_jacobian(pv, x, u, dt, Fn, i, Js)
        for j in range(4):
            Xn[i + 1, j] = xn[j]
        J += c
        if scale * J >= J_cap:
            return np.inf
    J = scale * J + _final(pv, Xn, Xref, Wx, We, Eref, n_track)
    return J if np.isfinite(J) else np.inf


@numba.njit(cache=True)
def costs_nonnegative(Wx, Wu, We):
    """Whether every stage and final cost term is ``>= 0`` in floating point.

    True for diagonal nonnegative ``Wx``, ``Wu`` and nonnegative ``We`` (sums of
    nonnegative products).
    """
    for ph in range(Wx.shape[0]):
        for f in range(2):
            if We[ph, f] < 0.0:
                return False
            for a in range(4):
                for b in range(4):
                    w = Wx[ph, f, a, b]
                    if (a == b and w < 0.0) or (a != b and w != 0.0):
                        return False
        for a in range(2):
            for b in range(2):
                w = Wu[ph, a, b]
                if (a == b and w < 0.0) or (a != b and w != 0.0):
                    return False
    return True


@numba.njit(cache=True)
def linearize(pv, dt, X, U, F):
    """Jacobians ``F[i] = d x_{i+1} / d (x_i, u_i)`` (N, 4, 6) of the RK4 step.

    They are taken at the first N knots of (X, U).
    """
    Js = np.empty((4, 12))  # rk4_jacobian's scratch
    for i in range(F.shape[0]):
        rk4_jacobian(pv, (X[i, 0], X[i, 1], X[i, 2], X[i, 3]), (U[i, 0], U[i, 1]), dt, F, i, Js)


@numba.njit(cache=True)
def _boxqp(H, g, lo, hi, act, d, free):
    """Minimise ``g^T d + d^T H d / 2`` over the box ``lo <= d <= hi`` (2 inputs, exact).

    Inactive inputs stay at 0. For two active inputs, the minimiser is the interior Newton
    point if feasible, else the best of the four faces (each a clipped 1-D problem).
    Writes ``d`` and the free set ``free``; returns False if ``H`` is not positive definite.
    """
    d[0] = 0.0
    d[1] = 0.0
    free[0] = False
    free[1] = False
    if act[0] and act[1]:
        det = H[0, 0] * H[1, 1] - H[0, 1] * H[0, 1]
        if H[0, 0] <= 0.0 or det <= 0.0:
            return False
        d0 = -(H[1, 1] * g[0] - H[0, 1] * g[1]) / det
        d1 = -(H[0, 0] * g[1] - H[0, 1] * g[0]) / det
        if lo[0] <= d0 <= hi[0] and lo[1] <= d1 <= hi[1]:
            d[0] = d0
            d[1] = d1
            free[0] = True
            free[1] = True
            return True
        best = np.inf
        for face in range(4):
            j = face // 2          # the input held at a bound
            o = 1 - j              # the input optimised on the face
            v = lo[j] if face % 2 == 0 else hi[j]
            raw = -(g[o] + H[o, j] * v) / H[o, o]
            w = _clip(raw, lo[o], hi[o])
            val = g[j] * v + g[o] * w + 0.5 * (H[j, j] * v * v + 2.0 * H[o, j] * v * w
                                               + H[o, o] * w * w)
            if val < best:
                best = val
                d[j] = v
                d[o] = w
                free[j] = False
                free[o] = w == raw
        return True
    for j in range(2):
        if act[j]:
            if H[j, j] <= 0.0:
                return False
            raw = -g[j] / H[j, j]
            d[j] = _clip(raw, lo[j], hi[j])
            free[j] = d[j] == raw
    return True


@numba.njit(cache=True)
def backward_pass(pr, ws, mu):
    """Riccati sweep with a box-constrained QP per stage (control-limited DDP, Tassa 2014).

    Regularisation is Levenberg-Marquardt style, ``Quu + mu diag(Quu)`` (dimensionless
    ``mu``) on the iterate ``ws.X``, ``ws.U`` with its Jacobians ``ws.F``. Writes ``ws.K``
    (N, 2, 4), ``ws.k`` (N, 2). Returns ``(ok, dv1, dv2)``: the expected
    cost change of a step ``alpha`` is ``alpha dv1 + alpha^2 dv2``.

    An input is free when its actuation ``D`` and its bounds' range are nonzero. With one
    free input (acrobot, pendubot) the sweep runs on the 5 columns ``[x | u_free]`` of
    ``F`` only; the passive input's gains are 0, as the full sweep gives them.
    """
    pv, lo, hi = pr.pv, pr.lo, pr.hi
    act0 = pv[eq.D1] != 0.0 and hi[0] > lo[0]
    act1 = pv[eq.D2] != 0.0 and hi[1] > lo[1]
    if act0 != act1:  # one free input: the passive one's terms are zero, skip them
        return _backward(pr, ws, mu, (0,) if act0 else (1,), act0, act1)
    return _backward(pr, ws, mu, (0, 1), act0, act1)


@numba.njit(cache=True, inline="always")
def _col(ins, c):
    """Column of ``F`` for the reduced index ``c``: the states, then the inputs ``ins``."""
    return c if c < 4 else 4 + ins[c - 4]


@numba.njit(cache=True)
def _backward(pr, ws, mu, ins, act0, act1):
    """:func:`backward_pass` over the inputs ``ins`` (a 1- or 2-tuple of input indices).

    The tuple's length is a compile-time constant, so each case compiles to its own
    unrolled loops. ``Qz``, ``Qzz``, ``H``, ... use reduced indices: states 0-3, then
    ``ins``.
    """
    pv, _, _, Xref, Uref, Wx, Wu, We, Eref, n_track, scale, lo, hi = pr
    X, U, F, K, k = ws.X, ws.U, ws.F, ws.K, ws.k
    m = len(ins)
    nz = 4 + m
    N = X.shape[0] - 1
    Vx = np.zeros(4)
    Vxx = np.zeros((4, 4))
    P = np.empty((4, 6))
    Qz = np.empty(6)
    Qzz = np.empty((6, 6))
    H = np.empty((2, 2))
    g = np.empty(2)
    blo = np.empty(2)
    bhi = np.empty(2)
    d = np.zeros(2)
    free = np.zeros(2, dtype=np.bool_)
    act = np.empty(2, dtype=np.bool_)
    act[0] = act0
    act[1] = act1
    _state_derivs(pv, X, N, Xref, Wx, 0 if N < n_track else 1, 1, We, Eref, 1.0, Vx, Vxx)
    dv1 = 0.0
    dv2 = 0.0
    for i in range(N - 1, -1, -1):
        ph = 0 if i < n_track else 1
        # Qz = F^T Vx, Qzz = F^T Vxx F (used columns)
        for r in range(4):
            for c in range(nz):
                s = 0.0
                for q in range(4):
                    s += Vxx[r, q] * F[i, q, _col(ins, c)]
                P[r, c] = s
        for a in range(nz):
            ca = _col(ins, a)
            s = 0.0
            for r in range(4):
                s += F[i, r, ca] * Vx[r]
            Qz[a] = s
            for b in range(a, nz):
                s = 0.0
                for r in range(4):
                    s += F[i, r, ca] * P[r, b]
                Qzz[a, b] = s
                Qzz[b, a] = s
        # stage cost (its state part goes into Qz[:4], Qzz[:4, :4])
        _state_derivs(pv, X, i, Xref, Wx, ph, 0, We, Eref, scale, Qz, Qzz)
        for a in range(m):
            ia = ins[a]
            Qz[4 + a] += 2.0 * scale * (Wu[ph, ia, 0] * (U[i, 0] - Uref[i, 0])
                                        + Wu[ph, ia, 1] * (U[i, 1] - Uref[i, 1]))
            for b in range(m):
                Qzz[4 + a, 4 + b] += 2.0 * scale * Wu[ph, ia, ins[b]]
        # box-constrained step
        for a in range(m):
            ia = ins[a]
            g[a] = Qz[4 + a]
            for b in range(m):
                H[a, b] = Qzz[4 + a, 4 + b]
            H[a, a] += mu * max(Qzz[4 + a, 4 + a], 1e-12)
            blo[a] = lo[ia] - U[i, ia]
            bhi[a] = hi[ia] - U[i, ia]
        if m == 2:
            if not _boxqp(H, g, blo, bhi, act, d, free):
                return False, 0.0, 0.0
        else:  # one free input: the 1-D case of _boxqp, inline (calling _boxqp made the
            # one-input sweep 1.5x slower: benchmarks/ilqr_kernels.py, alternating runs)
            if H[0, 0] <= 0.0:
                return False, 0.0, 0.0
            raw = -g[0] / H[0, 0]
            d[0] = _clip(raw, blo[0], bhi[0])
            free[0] = d[0] == raw
        for a in range(2):
            k[i, a] = 0.0
            for j in range(4):
                K[i, a, j] = 0.0
        for a in range(m):
            k[i, ins[a]] = d[a]
        if m == 2 and free[0] and free[1]:
            det = H[0, 0] * H[1, 1] - H[0, 1] * H[0, 1]
            for j in range(4):
                K[i, 0, j] = -(H[1, 1] * Qzz[4, j] - H[0, 1] * Qzz[5, j]) / det
                K[i, 1, j] = -(H[0, 0] * Qzz[5, j] - H[0, 1] * Qzz[4, j]) / det
        else:
            for a in range(m):
                if free[a]:
                    for j in range(4):
                        K[i, ins[a], j] = -Qzz[4 + a, j] / H[a, a]
        # expected change and value function (with the unregularised Quu)
        kQk = 0.0
        for a in range(m):
            dv1 += d[a] * g[a]
            for b in range(m):
                kQk += d[a] * Qzz[4 + a, 4 + b] * d[b]
        dv2 += 0.5 * kQk
        for r in range(4):
            s = Qz[r]
            for a in range(m):
                ka = K[i, ins[a], r]
                s += ka * g[a] + Qzz[4 + a, r] * d[a]
                for b in range(m):
                    s += ka * Qzz[4 + a, 4 + b] * d[b]
            Vx[r] = s
        for r in range(4):
            for c in range(r, 4):
                s = Qzz[r, c]
                for a in range(m):
                    ka = K[i, ins[a], r]
                    s += ka * Qzz[4 + a, c] + Qzz[4 + a, r] * K[i, ins[a], c]
                    for b in range(m):
                        s += ka * Qzz[4 + a, 4 + b] * K[i, ins[b], c]
                Vxx[r, c] = s
                Vxx[c, r] = s
    return True, dv1, dv2


@numba.njit(cache=True)
def solve(problem, opts, ws, final_gains=True, Ft=None):
    """Solve ``problem`` by iLQR from the initial inputs ``ws.U`` (N+1, 2; row N unused).

    Works in place in the :class:`Workspace` ``ws``: on return ``X``, ``U`` hold the
    solution and (with ``final_gains``) ``K``, ``k`` the gains of a successful backward pass
    at it (regularised more if needed; ``k`` is all ``nan`` if none succeeds up to
    ``mu_max``); ``hist[0..n]`` the cost after each iteration. Returns ``(n_iterations,
    status, mu)`` with the ``ST_*`` status codes. ``Ft`` (N, 4, 6) is work space for a
    trial's Jacobians (see below; allocated here if not given).

    With a single line-search trial per iteration (``ls_steps`` 1: the full step only, as
    the reference MPC takes it), the trial of an iteration that another may follow also
    writes its step Jacobians (into ``Ft``): accepted, they are the next iterate's, which
    then needs no :func:`linearize` pass over the same RK4 stages (the same numbers: the
    stages and their derivatives come from the same arithmetic either way). With more
    trials the full step is often rejected, and its Jacobians would cost more than they save.
    """
    q = problem
    p = eq.param_tuple(q.pv)  # constants in registers (see param_tuple)
    pr = Problem(p, q.x0, q.dt, q.Xref, q.Uref, q.Wx, q.Wu, q.We, q.Eref, q.n_track, q.scale,
                 q.lo, q.hi)
    dt, X, U, Xn, Un, F, k, hist = pr.dt, ws.X, ws.U, ws.Xn, ws.Un, ws.F, ws.k, ws.hist
    if Ft is None:
        Fj = np.empty_like(F)
    else:
        Fj = Ft
    max_iter = int(opts[O_MAX_ITER])
    ls_steps = int(opts[O_LS_STEPS])
    # the first rollout also linearises (saves a second pass over the same RK4 stages)
    J = rollout(pr, U, X, F)
    hist[0] = J
    if not np.isfinite(J):
        return 0, ST_NONFINITE, opts[O_MU0]
    mu = opts[O_MU0]
    status = ST_MAX_ITER
    abandon = costs_nonnegative(pr.Wx, pr.Wu, pr.We)  # may line-search trials stop early?
    linear = True       # is F that of the current (X, U)?
    fresh = False       # are K, k those of the current (X, U)?
    it = 0
    while it < max_iter:
        it += 1
        if not linear:
            linearize(p, dt, X, U, F)
            linear = True
        ok, dv1, dv2 = backward_pass(pr, ws, mu)
        fresh = ok  # a failed pass leaves K, k partly written
        if not ok:
            hist[it] = J
            mu *= opts[O_MU_UP]
            if mu > opts[O_MU_MAX]:
                status = ST_REG_LIMIT
                break
            continue
        if -(dv1 + dv2) <= opts[O_ATOL] + opts[O_RTOL] * abs(J):
            hist[it] = J
            status = ST_CONVERGED
            break
        alpha = 1.0
        accepted = False
        Jn = J
        # the only trial of an iteration that another may follow: take its Jacobians along
        jac = ls_steps == 1 and it < max_iter
        for _ in range(ls_steps):
            # a trial is only accepted below J, so it may stop as soon as it reaches J
            cap = J if abandon else np.inf
            if jac:
                Jn = forward_pass(pr, ws, alpha, cap, Fj)
            else:
                Jn = forward_pass(pr, ws, alpha, cap)
            expected = -(alpha * dv1 + alpha * alpha * dv2)
            if J - Jn > opts[O_LS_ACCEPT] * max(expected, 0.0) and Jn < J:
                accepted = True
                break
            alpha *= opts[O_LS_DECAY]
        if accepted:
            reduction = J - Jn
            X[:] = Xn
            U[:X.shape[0] - 1] = Un[:X.shape[0] - 1]
            if jac:
                F[:] = Fj
            J = Jn
            hist[it] = J
            fresh = False
            linear = jac
            mu = max(mu * opts[O_MU_DOWN], opts[O_MU_MIN])
            if reduction <= opts[O_ATOL] + opts[O_RTOL] * abs(J):
                status = ST_CONVERGED
                break
        else:
            hist[it] = J
            mu *= opts[O_MU_UP]
            if mu > opts[O_MU_MAX]:
                status = ST_REG_LIMIT
                break
    if final_gains and not fresh:
        if not linear:
            linearize(p, dt, X, U, F)
        mu_gains = mu
        while not backward_pass(pr, ws, mu_gains)[0]:
            mu_gains *= opts[O_MU_UP]
            if mu_gains > opts[O_MU_MAX]:
                k[:] = np.nan  # no valid gains at the solution
                break
    return it, status, mu


@numba.njit(cache=True)
def cost_gradient(pr, X, U, F, G):
    """Open-loop gradient ``G[i] = dJ / du_i`` (N, 2) by the adjoint sweep along (X, U).

    ``F`` are the step Jacobians of :func:`linearize`; the energy term's gradient is exact.
    """
    pv, _, _, Xref, Uref, Wx, Wu, We, Eref, n_track, scale, _, _ = pr
    N = X.shape[0] - 1
    lam = np.zeros(4)
    nxt = np.zeros(4)
    gx = np.zeros(4)
    Hxx = np.zeros((4, 4))
    _state_derivs(pv, X, N, Xref, Wx, 0 if N < n_track else 1, 1, We, Eref, 1.0, lam, Hxx)
    for i in range(N - 1, -1, -1):
        ph = 0 if i < n_track else 1
        for a in range(2):
            s = 2.0 * scale * (Wu[ph, a, 0] * (U[i, 0] - Uref[i, 0])
                               + Wu[ph, a, 1] * (U[i, 1] - Uref[i, 1]))
            for r in range(4):
                s += F[i, r, 4 + a] * lam[r]
            G[i, a] = s
        gx[:] = 0.0
        _state_derivs(pv, X, i, Xref, Wx, ph, 0, We, Eref, scale, gx, Hxx)
        for c in range(4):
            s = gx[c]
            for r in range(4):
                s += F[i, r, c] * lam[r]
            nxt[c] = s
        lam[:] = nxt
