"""Exact derivatives of the RK4 step and of the total energy (compiled building blocks).

The discrete dynamics is the classic RK4 step of :mod:`pendulab.sim.integrators`. Its
Jacobian ``F = d x_next / d (x, u)`` (4 x 6, ``[A | B]``) follows by the chain rule through
the four stages, with the analytic ``d ddq / d (q, dq, u)`` of
:func:`pendulab.dynamics.equations.jacobian` at each stage point:

``dk_s/dz = J(y_s) dy_s/dz + [0 | d f/du]``, ``y_s = x + c_s dt k_{s-1}``,
``F = [I | 0] + dt/6 (dk_1 + 2 dk_2 + 2 dk_3 + dk_4)``.

All functions are ``register_jitable`` and work on scalars, tuples and preallocated arrays,
so the optimiser's loops stay free of heap allocations.
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

from ..dynamics import equations as eq

__all__ = ["rk4_jacobian", "energy", "energy_gradient"]

#: Complex-step size for the exact first derivative of the kinetic energy in q2.
_CSTEP = 1e-30


@register_jitable
def _stage(pv, y, u1, u2, dy, dk):
    """One RK4 stage: returns ``k = f(y, u)`` and writes ``dk = d k / d z`` (4, 6)."""
    j = eq.jacobian(pv, y[0], y[1], y[2], y[3], u1, u2)
    k = eq.state_derivative(pv, y[0], y[1], y[2], y[3], u1, u2)
    for c in range(6):
        dk[0, c] = dy[2, c]
        dk[1, c] = dy[3, c]
        dk[2, c] = j[0] * dy[0, c] + j[1] * dy[1, c] + j[2] * dy[2, c] + j[3] * dy[3, c]
        dk[3, c] = j[6] * dy[0, c] + j[7] * dy[1, c] + j[8] * dy[2, c] + j[9] * dy[3, c]
    dk[2, 4] += j[4]
    dk[2, 5] += j[5]
    dk[3, 4] += j[10]
    dk[3, 5] += j[11]
    return k


@register_jitable
def _advance(x, dk, k, a, dy):
    """Next stage point ``y = x + a k`` and its derivative ``dy = [I | 0] + a dk``."""
    for r in range(4):
        for c in range(6):
            dy[r, c] = a * dk[r, c]
        dy[r, r] += 1.0
    return (x[0] + a * k[0], x[1] + a * k[1], x[2] + a * k[2], x[3] + a * k[3])


@register_jitable
def rk4_jacobian(pv, x, u, dt, F, work):
    """RK4 step from ``x`` (4-tuple) with ``u`` (2-tuple) held; writes ``F`` (4, 6).

    ``work`` is a scratch array of shape (2, 4, 6). Returns the next state (4-tuple), equal
    to :func:`pendulab.sim.integrators.rk4`.
    """
    dy = work[0]
    dk = work[1]
    w = dt / 6.0
    for r in range(4):
        for c in range(6):
            dy[r, c] = 0.0
        dy[r, r] = 1.0
    # F accumulates dt/6 sum(b_s dk_s) + [I | 0]
    k1 = _stage(pv, x, u[0], u[1], dy, dk)
    for r in range(4):
        for c in range(6):
            F[r, c] = w * dk[r, c]
        F[r, r] += 1.0
    y = _advance(x, dk, k1, 0.5 * dt, dy)
    k2 = _stage(pv, y, u[0], u[1], dy, dk)
    for r in range(4):
        for c in range(6):
            F[r, c] += 2.0 * w * dk[r, c]
    y = _advance(x, dk, k2, 0.5 * dt, dy)
    k3 = _stage(pv, y, u[0], u[1], dy, dk)
    for r in range(4):
        for c in range(6):
            F[r, c] += 2.0 * w * dk[r, c]
    y = _advance(x, dk, k3, dt, dy)
    k4 = _stage(pv, y, u[0], u[1], dy, dk)
    for r in range(4):
        for c in range(6):
            F[r, c] += w * dk[r, c]
    return (x[0] + w * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            x[1] + w * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
            x[2] + w * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
            x[3] + w * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]))


@register_jitable
def energy(pv, x0, x1, x2, x3):
    """Total energy ``T + V`` of one state (J)."""
    return eq.kinetic(pv, x1, x2, x3) + eq.potential(pv, x0, x1)


@register_jitable
def energy_gradient(pv, x0, x1, x2, x3):
    """``dE/dx`` (4-tuple, exact): ``dV/dq = -G(q)``, ``dT/d dq = M dq``, ``dT/dq2`` by a
    complex step of the kinetic energy (the only place ``q2`` enters ``T``)."""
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
