"""Exact derivatives of the RK4 step and of the total energy (compiled building blocks).

The discrete dynamics is the classic RK4 step of :mod:`pendulab.dynamics.integrators`. Its
Jacobian ``F = d x_next / d (x, u)`` (4 x 6, ``[A | B]``) follows by the chain rule through
the four stages, with the analytic ``d ddq / d (q, dq, u)`` of
:func:`pendulab.dynamics.equations.jacobian` at each stage point:

``dk_s/dz = J(y_s) dy_s/dz + [0 | d f/du]``, ``y_s = x + c_s dt k_{s-1}``,
``F = [I | 0] + dt/6 (dk_1 + 2 dk_2 + 2 dk_3 + dk_4)``.

All functions are ``register_jitable`` and work on scalars, tuples and preallocated arrays,
so the optimiser's loops stay free of heap allocations. :func:`rk4_jacobian` is written for
numba's compile time as much as for speed: its stages run in a loop (one copy of
:func:`~pendulab.dynamics.equations.acceleration_and_jacobian`; each stage's 12
derivatives are kept in a 4 x 12 scratch array), then the chain rule runs column by column
of ``F`` (a short loop of scalar products). The former form, every stage and row written
out as nested tuples and inlined into one function, took 30-37 s of CPU for numba to compile
(nearly all of a cold first ``pendulab swingup``); this one about 3 s, with the same
numbers bit for bit (the same operations in the same order) and a linearisation no slower
(docs/trajopt.md).
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

from ..dynamics import equations as eq

__all__ = ["rk4_jacobian", "energy_gradient"]

#: Complex-step size for the exact first derivative of the kinetic energy in q2.
_CSTEP = 1e-30


@register_jitable
def rk4_jacobian(pv, x, u, dt, F, i, J):
    """RK4 step from ``x`` (4-tuple) with ``u`` (2-tuple) held; its Jacobian into ``F[i]``.

    Parameters
    ----------
    pv : tuple of 19 floats or ndarray, shape (19,)
        Model parameter vector.
    x : tuple of 4 floats
        State (rad, rad/s).
    u : tuple of 2 floats
        Input held over the step (N m).
    dt : float
        Step (s).
    F : ndarray, shape (N, 4, 6)
        Jacobians; ``F[i] = d x_next / d (x, u)`` is written (without a row view).
    i : int
        Row of ``F`` to write.
    J : ndarray, shape (4, 12)
        Scratch: the stages' ``d ddq / d (q, dq, u)`` (allocated once by the caller, so
        the caller's loop stays free of heap allocations).

    Returns
    -------
    tuple of 4 floats
        The next state, equal to :func:`pendulab.dynamics.integrators.rk4` bit for bit.
    """
    h = 0.5 * dt
    w = dt / 6.0
    k = (0.0, 0.0, 0.0, 0.0)
    acc = k
    for s in range(4):  # the stages: vector field and its Jacobian J[s] at y_s
        if s == 0:
            y = x
        else:
            a = h if s < 3 else dt
            y = (x[0] + a * k[0], x[1] + a * k[1], x[2] + a * k[2], x[3] + a * k[3])
        a1, a2, j = eq.acceleration_and_jacobian(pv, y[0], y[1], y[2], y[3], u[0], u[1])
        k = (y[2], y[3], a1, a2)
        for m in range(12):
            J[s, m] = j[m]
        if s == 0:
            acc = k
        else:  # k1 + 2 k2 + 2 k3 + k4, summed in this order
            f = 1.0 if s == 3 else 2.0
            acc = (acc[0] + f * k[0], acc[1] + f * k[1], acc[2] + f * k[2], acc[3] + f * k[3])
    for c in range(6):  # the chain rule, one column of F at a time (they are independent)
        d1 = (1.0 if c == 2 else 0.0, 1.0 if c == 3 else 0.0, J[0, c], J[0, 6 + c])
        d = d1
        t = d1
        for s in range(1, 4):  # column c of dk_s from that of dk_{s-1}
            a = h if s < 3 else dt
            y0 = (1.0 if c == 0 else 0.0) + a * d[0]
            y1 = (1.0 if c == 1 else 0.0) + a * d[1]
            y2 = (1.0 if c == 2 else 0.0) + a * d[2]
            y3 = (1.0 if c == 3 else 0.0) + a * d[3]
            r2 = J[s, 0] * y0 + J[s, 1] * y1 + J[s, 2] * y2 + J[s, 3] * y3
            r3 = J[s, 6] * y0 + J[s, 7] * y1 + J[s, 8] * y2 + J[s, 9] * y3
            if c >= 4:
                r2 = r2 + J[s, c]
                r3 = r3 + J[s, 6 + c]
            d = (y2, y3, r2, r3)
            if s == 1:
                t = d
            elif s == 2:  # dk2 + dk3
                t = (t[0] + d[0], t[1] + d[1], t[2] + d[2], t[3] + d[3])
        for r in range(4):
            F[i, r, c] = (1.0 if r == c else 0.0) + w * (d1[r] + 2.0 * t[r] + d[r])
    return (x[0] + w * acc[0], x[1] + w * acc[1], x[2] + w * acc[2], x[3] + w * acc[3])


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
