"""Compiled (numba) kernels of the dynamics for hot loops.

They compile the same source as the numpy path (:mod:`.equations`). States travel as
tuples ``(q1, q2, dq1, dq2)`` and torques as ``(u1, u2)``, which keeps the inner loops
free of heap allocations. ``pv`` is the parameter vector.
"""

from __future__ import annotations

import numba
import numpy as np

from . import equations as eq

__all__ = ["xdot", "xdot_array", "jacobian_array", "energy_nb", "POLICY_TYPE",
           "CONDITION_TYPE"]

_POLICY_ARGS = (numba.types.float64, numba.types.UniTuple(numba.types.float64, 4),
                numba.types.float64[::1])
#: numba's first-class function type of a compiled policy (the controller contract's
#: :class:`~pendulab.contracts.CompiledPolicy`): ``(t, x, data) -> (u1, u2)``, ``t`` float64,
#: ``x`` a 4-tuple of float64, ``data`` a C-contiguous float64 vector. Code taking a policy
#: of this type (the closed loop, the switching policy) is compiled once and cached on
#: disk, whatever the policy; only the policy itself is compiled (or loaded) for the call.
POLICY_TYPE = numba.types.FunctionType(numba.types.UniTuple(numba.types.float64, 2)(
    *_POLICY_ARGS))
#: The same for a compiled switching condition: ``(t, x, data) -> bool``.
CONDITION_TYPE = numba.types.FunctionType(numba.types.boolean(*_POLICY_ARGS))


@numba.njit(cache=True, fastmath=False)
def xdot(pv, x, u):
    """Vector field on tuples: ``(dq1, dq2, ddq1, ddq2)``."""
    return eq.state_derivative(pv, x[0], x[1], x[2], x[3], u[0], u[1])


@numba.njit(cache=True)
def xdot_array(pv, X, U, out):
    """Vector field for a batch: ``X`` (n, 4), ``U`` (n, 2) into ``out`` (n, 4)."""
    for i in range(X.shape[0]):
        d = eq.state_derivative(pv, X[i, 0], X[i, 1], X[i, 2], X[i, 3], U[i, 0], U[i, 1])
        for j in range(4):
            out[i, j] = d[j]
    return out


@numba.njit(cache=True)
def jacobian_array(pv, x, u):
    """Continuous-time ``(A, B)`` at one state (arrays (4,), (2,)) as (4, 4), (4, 2) arrays."""
    j = eq.jacobian(pv, x[0], x[1], x[2], x[3], u[0], u[1])
    A = np.zeros((4, 4))
    B = np.zeros((4, 2))
    A[0, 2] = 1.0
    A[1, 3] = 1.0
    for row in range(2):
        for col in range(4):
            A[2 + row, col] = j[6 * row + col]
        for col in range(2):
            B[2 + row, col] = j[6 * row + 4 + col]
    return A, B


@numba.njit(cache=True)
def energy_nb(pv, x):
    """Total energy of one state tuple (J)."""
    return eq.energy(pv, x[0], x[1], x[2], x[3])
