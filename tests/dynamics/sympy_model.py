"""An independent derivation of the equations of motion with sympy (tests only).

From the Lagrangian: link kinetic energies (link 2 through its centre of mass with the
inertia about the COM, ``I2 - m2 r2^2``), the rotor energies of SPEC.md 2.1 and the
potential energy; Euler-Lagrange gives ``M(q) ddq + n(q, dq) = D u - F(dq)``.
"""

from __future__ import annotations

import functools

import numpy as np
import sympy as sp

SYMS = sp.symbols("m1 m2 l1 l2 r1 r2 I1 I2 Ir gr b1 b2 cf1 cf2 g")


@functools.lru_cache(maxsize=1)
def derive():
    m1, m2, l1, l2, r1, r2, I1, I2, Ir, gr, b1, b2, cf1, cf2, g = SYMS
    q1, q2, dq1, dq2, u1, u2, d1, d2 = sp.symbols("q1 q2 dq1 dq2 u1 u2 d1 d2")
    q, dq = sp.Matrix([q1, q2]), sp.Matrix([dq1, dq2])
    # centre of mass of link 2 and its velocity
    c2 = sp.Matrix([l1 * sp.sin(q1) + r2 * sp.sin(q1 + q2),
                    -l1 * sp.cos(q1) - r2 * sp.cos(q1 + q2)])
    v2 = c2.jacobian(q) * dq
    T = (sp.Rational(1, 2) * I1 * dq1 ** 2
         + sp.Rational(1, 2) * m2 * (v2.T * v2)[0]
         + sp.Rational(1, 2) * (I2 - m2 * r2 ** 2) * (dq1 + dq2) ** 2
         + sp.Rational(1, 2) * Ir * (gr * dq1) ** 2
         + sp.Rational(1, 2) * Ir * (dq1 - gr * dq2) ** 2)
    V = -m1 * g * r1 * sp.cos(q1) - m2 * g * (l1 * sp.cos(q1) + r2 * sp.cos(q1 + q2))
    L = T - V
    M = sp.hessian(T, dq)
    dLdq = sp.Matrix([sp.diff(L, qi) for qi in q])
    dLddq = sp.Matrix([sp.diff(L, vi) for vi in dq])
    # d/dt dL/ddq = M ddq + (d dLddq / dq) dq
    rest = dLddq.jacobian(q) * dq - dLdq
    F = sp.Matrix([b1 * dq1 + cf1 * sp.atan(100 * dq1), b2 * dq2 + cf2 * sp.atan(100 * dq2)])
    Du = sp.Matrix([d1 * u1, d2 * u2])
    ddq = M.LUsolve(Du - F - rest)
    args = (*SYMS, q1, q2, dq1, dq2, u1, u2, d1, d2)
    energy = T + V
    return (sp.lambdify(args, list(ddq), "numpy"), sp.lambdify(args, list(M), "numpy"),
            sp.lambdify(args, energy, "numpy"))


def forward_dynamics(pv, x, u):
    """ddq (2,) from the sympy derivation; ``pv`` the 19-vector of ModelParams.as_array()."""
    f, _, _ = derive()
    return np.array(f(*pv[:15], *x, *u, pv[17], pv[18]), dtype=float)


def mass_matrix(pv, x):
    _, f, _ = derive()
    return np.array(f(*pv[:15], *x, 0.0, 0.0, pv[17], pv[18]), dtype=float).reshape(2, 2)


def energy(pv, x):
    _, _, f = derive()
    return float(f(*pv[:15], *x, 0.0, 0.0, pv[17], pv[18]))
