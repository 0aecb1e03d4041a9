"""Exact derivatives of the RK4 step and of the total energy (compiled building blocks).

The discrete dynamics is the classic RK4 step of :mod:`pendulab.dynamics.integrators`. Its
Jacobian ``F = d x_next / d (x, u)`` (4 x 6, ``[A | B]``) follows by the chain rule through
the four stages, with the analytic ``d ddq / d (q, dq, u)`` of
:func:`pendulab.dynamics.equations.jacobian` at each stage point:

``dk_s/dz = J(y_s) dy_s/dz + [0 | d f/du]``, ``y_s = x + c_s dt k_{s-1}``,
``F = [I | 0] + dt/6 (dk_1 + 2 dk_2 + 2 dk_3 + dk_4)``.

All functions are ``register_jitable`` and work on scalars, tuples and preallocated arrays,
so the optimiser's loops stay free of heap allocations. The helpers of one step are inlined
into :func:`rk4_rows` (numba ``inline="always"``), and :func:`rk4_jacobian` into its
callers: as separate compiled functions, their calls passed the nested tuples through memory
and the linearisation took 1.4x as long (``benchmarks/ilqr_kernels.py``, alternating runs).
``rk4_rows`` itself stays one compiled function: inlining it too gained another 10% but made
a cold first ``pendulab swingup`` (empty cache) take 138 s instead of 56 s.
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

from ..dynamics import equations as eq

__all__ = ["rk4_rows", "rk4_jacobian", "energy_gradient"]

#: Complex-step size for the exact first derivative of the kinetic energy in q2.
_CSTEP = 1e-30


# Rows of 4 x 6 derivative matrices travel as 6-tuples (kept in registers).
_E = ((1.0, 0.0, 0.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0, 0.0, 0.0),
      (0.0, 0.0, 1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0, 0.0, 0.0))


@register_jitable(inline="always")
def _axpy6(r, a, s):
    """``r + a s`` for 6-tuples."""
    return (r[0] + a * s[0], r[1] + a * s[1], r[2] + a * s[2], r[3] + a * s[3],
            r[4] + a * s[4], r[5] + a * s[5])


@register_jitable(inline="always")
def _jrow(j, o, d0, d1, d2, d3):
    """Row ``j[o:o+4] @ dy + [0 | j[o+4:o+6]]`` of ``dk/dz``."""
    a, b, c, e = j[o], j[o + 1], j[o + 2], j[o + 3]
    return (a * d0[0] + b * d1[0] + c * d2[0] + e * d3[0],
            a * d0[1] + b * d1[1] + c * d2[1] + e * d3[1],
            a * d0[2] + b * d1[2] + c * d2[2] + e * d3[2],
            a * d0[3] + b * d1[3] + c * d2[3] + e * d3[3],
            a * d0[4] + b * d1[4] + c * d2[4] + e * d3[4] + j[o + 4],
            a * d0[5] + b * d1[5] + c * d2[5] + e * d3[5] + j[o + 5])


@register_jitable(inline="always")
def _stage(pv, x, k, a, dk, u):
    """Stage at ``y = x + a k`` with ``dy/dz = [I | 0] + a dk``: returns ``(k', dk')``."""
    y0, y1, y2, y3 = x[0] + a * k[0], x[1] + a * k[1], x[2] + a * k[2], x[3] + a * k[3]
    d0 = _axpy6(_E[0], a, dk[0])
    d1 = _axpy6(_E[1], a, dk[1])
    d2 = _axpy6(_E[2], a, dk[2])
    d3 = _axpy6(_E[3], a, dk[3])
    a1, a2, j = eq.acceleration_and_jacobian(pv, y0, y1, y2, y3, u[0], u[1])
    return (y2, y3, a1, a2), (d2, d3, _jrow(j, 0, d0, d1, d2, d3), _jrow(j, 6, d0, d1, d2, d3))


@register_jitable(inline="always")
def _frow(w, r, a, b, c, d):
    """Row ``r`` of ``F = [I | 0] + w (dk1 + 2 dk2 + 2 dk3 + dk4)`` (6-tuple)."""
    e = _E[r]
    return (e[0] + w * (a[0] + 2.0 * (b[0] + c[0]) + d[0]),
            e[1] + w * (a[1] + 2.0 * (b[1] + c[1]) + d[1]),
            e[2] + w * (a[2] + 2.0 * (b[2] + c[2]) + d[2]),
            e[3] + w * (a[3] + 2.0 * (b[3] + c[3]) + d[3]),
            e[4] + w * (a[4] + 2.0 * (b[4] + c[4]) + d[4]),
            e[5] + w * (a[5] + 2.0 * (b[5] + c[5]) + d[5]))


@register_jitable
def rk4_rows(pv, x, u, dt):
    """RK4 step from ``x`` (4-tuple) with ``u`` (2-tuple) held, and its Jacobian.

    Returns ``(x_next, rows)``: the next state (4-tuple, equal to
    :func:`pendulab.dynamics.integrators.rk4`) and the four rows (6-tuples) of ``F`` (4, 6).
    """
    a1, a2, j = eq.acceleration_and_jacobian(pv, x[0], x[1], x[2], x[3], u[0], u[1])
    k1 = (x[2], x[3], a1, a2)
    dk1 = (_E[2], _E[3], (j[0], j[1], j[2], j[3], j[4], j[5]),
           (j[6], j[7], j[8], j[9], j[10], j[11]))
    k2, dk2 = _stage(pv, x, k1, 0.5 * dt, dk1, u)
    k3, dk3 = _stage(pv, x, k2, 0.5 * dt, dk2, u)
    k4, dk4 = _stage(pv, x, k3, dt, dk3, u)
    w = dt / 6.0
    rows = (_frow(w, 0, dk1[0], dk2[0], dk3[0], dk4[0]),
            _frow(w, 1, dk1[1], dk2[1], dk3[1], dk4[1]),
            _frow(w, 2, dk1[2], dk2[2], dk3[2], dk4[2]),
            _frow(w, 3, dk1[3], dk2[3], dk3[3], dk4[3]))
    xn = (x[0] + w * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
          x[1] + w * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
          x[2] + w * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
          x[3] + w * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]))
    return xn, rows


@register_jitable(inline="always")
def rk4_jacobian(pv, x, u, dt, F, i):
    """RK4 step (see :func:`rk4_rows`) writing its Jacobian into ``F[i]`` of ``F`` (N, 4, 6).

    It writes without a row view and returns the next state (4-tuple).
    """
    xn, rows = rk4_rows(pv, x, u, dt)
    for r in range(4):
        for c in range(6):
            F[i, r, c] = rows[r][c]
    return xn


@register_jitable
def energy_gradient(pv, x0, x1, x2, x3):
    """``dE/dx`` (4-tuple, exact) of the total energy.

    ``dV/dq = -G(q)``, ``dT/d dq = M dq``, ``dT/dq2`` by a complex step of the kinetic
    energy (the only place ``q2`` enters ``T``).
    """
    g1, g2 = eq.gravity(pv, x0, x1)
    m11, m12, m22 = eq.mass(pv, x1)
    t_q2 = eq.kinetic(pv, x1 + 1j * _CSTEP, x2 + 0j, x3 + 0j).imag / _CSTEP
    return (-g1, t_q2 - g2, m11 * x2 + m12 * x3, m12 * x2 + m22 * x3)


def rk4_jacobian_np(pv: np.ndarray, x, u, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Python helper: ``(x_next (4,), F (4, 6))`` of one RK4 step (for tests and analysis)."""
    from ._kernels import step_jacobian

    F = np.empty((4, 6))
    xn = step_jacobian(pv, np.asarray(x, dtype=np.float64), np.asarray(u, dtype=np.float64),
                       float(dt), F)
    return xn, F
