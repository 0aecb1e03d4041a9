"""Fixed-step integrators: functions that turn a vector field into a discrete step.

Explicit schemes are built from a vector field ``f(pv, x, u) -> xdot`` (a
``register_jitable`` function, state ``x`` a 4-tuple, ``u`` a 2-tuple) by a factory
(:func:`make_euler`, :func:`make_rk4`). The steps work on floats or numpy arrays (batched
integration) in Python and compile, inlined, into numba loops (which then stay cacheable).

=================  =====  =========================================================
name               order  notes
=================  =====  =========================================================
``euler``            1    explicit Euler
``rk4``              4    classic Runge-Kutta (the paper's integrator)
``midpoint``         2    implicit midpoint in canonical coordinates ``(q, p = M dq)``:
                          symplectic, so energy error stays bounded over long runs
                          without friction and torque (pendulum-specific)
=================  =====  =========================================================
"""

from __future__ import annotations

import numba
import numpy as np
from numba.extending import register_jitable

from ..errors import OptionError
from . import equations as eq

__all__ = ["make_euler", "make_rk4", "make_rk4_from", "make_rk4_offset", "pendulum_xdot",
           "euler", "rk4", "rk4_from", "midpoint", "INTEGRATORS", "ORDER", "step", "method_id",
           "step_by_id"]

#: Integrator names and their convergence order.
ORDER = {"euler": 1, "rk4": 4, "midpoint": 2}
INTEGRATORS = tuple(ORDER)


@register_jitable
def _axpy(x, a, k):
    return (x[0] + a * k[0], x[1] + a * k[1], x[2] + a * k[2], x[3] + a * k[3])


def make_euler(f):
    """Explicit Euler step ``(pv, x, u, dt) -> x_next`` for the vector field ``f``."""

    @register_jitable
    def euler_step(pv, x, u, dt):
        return _axpy(x, dt, f(pv, x, u))

    return euler_step


def make_rk4(f):
    """Classic RK4 step ``(pv, x, u, dt) -> x_next`` (input held over the step) for ``f``.

    The step is inlined into compiled callers: called as a function, it made the iLQR
    line-search trial 1.4x slower (``benchmarks/ilqr_kernels.py``).
    """
    step_from = make_rk4_from(f)

    @register_jitable(inline="always")
    def rk4_step(pv, x, u, dt):
        return step_from(pv, x, f(pv, x, u), u, dt)

    return rk4_step


def make_rk4_from(f):
    """The RK4 step of :func:`make_rk4` given its first stage: ``(pv, x, k1, u, dt)``.

    ``k1`` must be ``f(pv, x, u)``; a caller that evaluates it more cheaply (from sines it
    already has) gets the same step, bit for bit.
    """

    @register_jitable(inline="always")
    def xdot_at(pv, x, a, k, u):
        return f(pv, _axpy(x, a, k), u)

    return make_rk4_offset(xdot_at)


def make_rk4_offset(g):
    """RK4 given its first stage, of a field evaluated at offsets: ``(pv, x, k1, u, dt)``.

    ``g(pv, x, a, k, u)`` must be the vector field at ``x + a k`` (``k`` a 4-tuple, ``a``
    a float; ``x`` may carry more entries than the 4 of the state, such as their sines,
    which ``g`` may use); the step returns the 4-tuple of the next state. With ``g`` of
    :func:`make_rk4_from` it is the classic step of :func:`make_rk4`, bit for bit.
    """

    @register_jitable(inline="always")
    def rk4_step_offset(pv, x, k1, u, dt):
        k2 = g(pv, x, 0.5 * dt, k1, u)
        k3 = g(pv, x, 0.5 * dt, k2, u)
        k4 = g(pv, x, dt, k3, u)
        w = dt / 6.0
        return (x[0] + w * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
                x[1] + w * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
                x[2] + w * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
                x[3] + w * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]))

    return rk4_step_offset


@register_jitable
def pendulum_xdot(pv, x, u):
    """The pendulum's vector field on tuples."""
    return eq.state_derivative(pv, x[0], x[1], x[2], x[3], u[0], u[1])


#: Pendulum steps ``(pv, x, u, dt) -> x_next`` on tuples (floats or arrays).
euler = make_euler(pendulum_xdot)
rk4 = make_rk4(pendulum_xdot)
#: :data:`rk4` given its first stage ``pendulum_xdot(pv, x, u)``: ``(pv, x, k1, u, dt)``.
rk4_from = make_rk4_from(pendulum_xdot)


@register_jitable
def _momentum_rate(pv, q1, q2, dq1, dq2, u1, u2):
    """``dp/dt = -dH/dq + D u - F`` of the pendulum in canonical coordinates."""
    g1, g2 = eq.gravity(pv, q1, q2)
    f1, f2 = eq.friction(pv, dq1, dq2)
    a = pv[eq.M2] * pv[eq.L1] * pv[eq.R2] * np.sin(q2)
    return (g1 + pv[eq.D1] * u1 - f1,
            g2 - a * (dq1 * dq1 + dq1 * dq2) + pv[eq.D2] * u2 - f2)


@register_jitable
def midpoint(pv, x, u, dt):
    """One implicit-midpoint step of the Hamiltonian form (symplectic, order 2).

    Solves ``z1 = z0 + dt f((z0 + z1) / 2)`` for ``z = (q, p)`` by fixed-point iteration
    (to about machine precision; contraction is ``O(dt)``), on scalars.
    """
    q1, q2, dq1, dq2 = x
    m11, m12, m22 = eq.mass(pv, q2)
    p1 = m11 * dq1 + m12 * dq2
    p2 = m12 * dq1 + m22 * dq2
    # explicit Euler guess
    r1, r2 = _momentum_rate(pv, q1, q2, dq1, dq2, u[0], u[1])
    n1, n2, np1, np2 = q1 + dt * dq1, q2 + dt * dq2, p1 + dt * r1, p2 + dt * r2
    for _ in range(100):
        qm1, qm2 = 0.5 * (q1 + n1), 0.5 * (q2 + n2)
        mm11, mm12, mm22 = eq.mass(pv, qm2)
        vm1, vm2 = eq.solve2(mm11, mm12, mm22, 0.5 * (p1 + np1), 0.5 * (p2 + np2))
        r1, r2 = _momentum_rate(pv, qm1, qm2, vm1, vm2, u[0], u[1])
        c1, c2, c3, c4 = q1 + dt * vm1, q2 + dt * vm2, p1 + dt * r1, p2 + dt * r2
        change = max(abs(c1 - n1), abs(c2 - n2), abs(c3 - np1), abs(c4 - np2))
        n1, n2, np1, np2 = c1, c2, c3, c4
        if change <= 1e-15 * (1.0 + abs(n1) + abs(n2) + abs(np1) + abs(np2)):
            break
    e11, e12, e22 = eq.mass(pv, n2)
    v1, v2 = eq.solve2(e11, e12, e22, np1, np2)
    return (n1, n2, v1, v2)


def method_id(name: str) -> int:
    """Integer id of an integrator name (for compiled loops)."""
    try:
        return INTEGRATORS.index(name)
    except ValueError:
        raise OptionError(f"unknown integrator {name!r}; expected one of "
                          f"{', '.join(INTEGRATORS)}") from None


@numba.njit(cache=True)
def step_by_id(method, pv, x, u, dt):
    """One pendulum step with integrator ``method`` (0 euler, 1 rk4, 2 midpoint), on tuples."""
    if method == 0:
        return euler(pv, x, u, dt)
    if method == 1:
        return rk4(pv, x, u, dt)
    return midpoint(pv, x, u, dt)


def step(method: str, pv: np.ndarray, x, u, dt: float) -> np.ndarray:
    """One step of the pendulum from Python: ``x`` (4,), ``u`` (2,) -> (4,)."""
    x = np.asarray(x, dtype=np.float64)
    u = np.asarray(u, dtype=np.float64)
    out = step_by_id(method_id(method), pv, (x[0], x[1], x[2], x[3]), (u[0], u[1]), float(dt))
    return np.array(out)
