"""The equations of motion of SPEC.md 2.1, written once.

Each function here works elementwise on its state arguments: called with floats it returns
floats, called with numpy arrays it broadcasts, and, through ``register_jitable``, compiled
code (numba) calls the same source. ``pv`` is :meth:`ModelParams.as_array` (layout
:data:`~pendulab.params.PARAM_VECTOR_KEYS`). All other code of the package evaluates the
dynamics through this module; nothing re-derives the equations.
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

# indices into the parameter vector
M1, M2, L1, L2, R1, R2, I1, I2, IR, GR, B1, B2, CF1, CF2, G, TL1, TL2, D1, D2 = range(19)
#: Slope of the smooth Coulomb friction ``cf atan(K_COULOMB dq)``.
K_COULOMB = 100.0


@register_jitable
def param_tuple(pv):
    """The parameter vector (19,) as a tuple, for compiled hot loops.

    Every function here accepts it in place of ``pv``. Unlike array entries, tuple entries
    cannot change when a loop writes to other arrays, so the compiler keeps them (and
    products of them) in registers: an RK4 step takes a third less time. The values, and so
    the results, are the same.
    """
    return (pv[0], pv[1], pv[2], pv[3], pv[4], pv[5], pv[6], pv[7], pv[8], pv[9], pv[10],
            pv[11], pv[12], pv[13], pv[14], pv[15], pv[16], pv[17], pv[18])


# The terms below come in two forms: of the angles (the public functions) and of their sines
# and cosines (``_..._of``). Compiled callers that need several terms evaluate each angle's
# sine and cosine side by side, which the compiler fuses into one ``sincos`` call (the same
# values as separate ``sin`` and ``cos`` calls, in a third less time).


@register_jitable
def mass(pv, q2):
    """Mass matrix entries ``(M11, M12, M22)`` (kg m^2)."""
    return _mass_of(pv, np.cos(q2))


@register_jitable
def _mass_of(pv, c2):
    a = pv[M2] * pv[L1] * pv[R2] * c2
    rotor = pv[GR] * pv[GR] * pv[IR]
    m11 = pv[I1] + pv[I2] + pv[M2] * pv[L1] * pv[L1] + 2.0 * a + rotor + pv[IR]
    m12 = pv[I2] + a - pv[GR] * pv[IR]
    m22 = pv[I2] + rotor
    return m11, m12, m22


@register_jitable
def coriolis(pv, q2, dq1, dq2):
    """Velocity product terms ``C(q, dq) dq`` (N m)."""
    return _coriolis_of(pv, np.sin(q2), dq1, dq2)


@register_jitable
def _coriolis_of(pv, s2, dq1, dq2):
    h = pv[M2] * pv[L1] * pv[R2] * s2
    return -h * (2.0 * dq1 * dq2 + dq2 * dq2), h * dq1 * dq1


@register_jitable
def gravity(pv, q1, q2):
    """Gravity torques ``G(q)`` with the sign of SPEC.md (``M ddq = ... + G``) (N m)."""
    return _gravity_of(pv, np.sin(q1), np.sin(q1 + q2))


@register_jitable
def _gravity_of(pv, s1, s12):
    g2 = -pv[M2] * pv[G] * pv[R2] * s12
    g1 = -pv[M1] * pv[G] * pv[R1] * s1 - pv[M2] * pv[G] * pv[L1] * s1 + g2
    return g1, g2


@register_jitable
def friction(pv, dq1, dq2):
    """Joint friction ``F(dq) = b dq + cf atan(100 dq)`` (N m)."""
    # skipping the arctan when cf = 0 saves a quarter of an RK4 step
    f1 = pv[B1] * dq1 + (pv[CF1] * np.arctan(K_COULOMB * dq1) if pv[CF1] != 0.0 else 0.0 * dq1)
    f2 = pv[B2] * dq2 + (pv[CF2] * np.arctan(K_COULOMB * dq2) if pv[CF2] != 0.0 else 0.0 * dq2)
    return f1, f2


@register_jitable
def friction_slope(pv, dq1, dq2):
    """The derivatives ``dF_j / d dq_j = b + 100 cf / (1 + (100 dq)^2)`` of :func:`friction`.

    A function of its own (not inlined into :func:`acceleration_and_state_jacobian`): its
    branches, inlined several times into one compiled function, trip numba's IR checks.
    """
    df1 = pv[B1] + (pv[CF1] * K_COULOMB / (1.0 + (K_COULOMB * dq1) ** 2)
                    if pv[CF1] != 0.0 else 0.0 * dq1)
    df2 = pv[B2] + (pv[CF2] * K_COULOMB / (1.0 + (K_COULOMB * dq2) ** 2)
                    if pv[CF2] != 0.0 else 0.0 * dq2)
    return df1, df2


@register_jitable
def bias(pv, q1, q2, dq1, dq2, u1, u2):
    """Right-hand side ``h = D u - C dq + G - F`` of ``M ddq = h`` (N m)."""
    return _bias_of(pv, np.sin(q1), np.sin(q2), np.sin(q1 + q2), dq1, dq2, u1, u2)


@register_jitable
def _bias_of(pv, s1, s2, s12, dq1, dq2, u1, u2):
    c1, c2 = _coriolis_of(pv, s2, dq1, dq2)
    g1, g2 = _gravity_of(pv, s1, s12)
    f1, f2 = friction(pv, dq1, dq2)
    return pv[D1] * u1 - c1 + g1 - f1, pv[D2] * u2 - c2 + g2 - f2


@register_jitable
def solve2(m11, m12, m22, h1, h2):
    """Solve the symmetric 2x2 system ``M z = h``."""
    det = m11 * m22 - m12 * m12
    return (m22 * h1 - m12 * h2) / det, (m11 * h2 - m12 * h1) / det


@register_jitable
def acceleration(pv, q1, q2, dq1, dq2, u1, u2):
    """Forward dynamics: joint accelerations ``ddq = M^-1 (D u - C dq + G - F)`` (rad/s^2)."""
    return _acceleration_of(pv, np.sin(q1), np.sin(q2), np.cos(q2), np.sin(q1 + q2), dq1, dq2,
                            u1, u2)


@register_jitable
def _acceleration_of(pv, s1, s2, c2, s12, dq1, dq2, u1, u2):
    """:func:`acceleration` of the sines ``s1, s2, s12`` of ``q1, q2, q1 + q2`` and ``c2``.

    A compiled caller that already has some of them (the gym kernel: of the observation)
    saves their libm calls; the result is the same, bit for bit.
    """
    m11, m12, m22 = _mass_of(pv, c2)
    h1, h2 = _bias_of(pv, s1, s2, s12, dq1, dq2, u1, u2)
    return solve2(m11, m12, m22, h1, h2)


@register_jitable
def joint_torque(pv, q1, q2, dq1, dq2, ddq1, ddq2):
    """Inverse dynamics: joint torques ``M ddq + C dq - G + F`` (N m), before the D matrix."""
    m11, m12, m22 = mass(pv, q2)
    h1, h2 = bias(pv, q1, q2, dq1, dq2, 0.0 * dq1, 0.0 * dq2)
    return m11 * ddq1 + m12 * ddq2 - h1, m12 * ddq1 + m22 * ddq2 - h2


@register_jitable
def kinetic(pv, q2, dq1, dq2):
    """Kinetic energy ``1/2 dq^T M dq`` including the rotors (J)."""
    m11, m12, m22 = mass(pv, q2)
    return 0.5 * (m11 * dq1 * dq1 + 2.0 * m12 * dq1 * dq2 + m22 * dq2 * dq2)


@register_jitable
def potential(pv, q1, q2):
    """Potential energy, zero at the shoulder height (J)."""
    return (-pv[M1] * pv[G] * pv[R1] * np.cos(q1)
            - pv[M2] * pv[G] * (pv[L1] * np.cos(q1) + pv[R2] * np.cos(q1 + q2)))


@register_jitable
def energy(pv, q1, q2, dq1, dq2):
    """Total energy ``T + V`` (J)."""
    return kinetic(pv, q2, dq1, dq2) + potential(pv, q1, q2)


@register_jitable
def jacobian(pv, q1, q2, dq1, dq2, u1, u2):
    """Analytic partial derivatives of ``ddq`` with respect to ``(q1, q2, dq1, dq2, u1, u2)``.

    Returns the 12 numbers ``(d ddq1 / d q1, ..., d ddq1 / d u2, d ddq2 / d q1, ...)``:
    ``dddq/dz = M^-1 (dh/dz - dM/dz ddq)``, where only ``q2`` enters M.
    """
    return acceleration_and_jacobian(pv, q1, q2, dq1, dq2, u1, u2)[2]


@register_jitable(inline="always")
def acceleration_and_jacobian(pv, q1, q2, dq1, dq2, u1, u2):
    """``(ddq1, ddq2, jacobian)``: the accelerations and :func:`jacobian` from one evaluation.

    Derivative code needs both at the same point; this is inlined into compiled callers
    (see :mod:`pendulab.trajopt.derivatives`). The numbers of
    :func:`acceleration_and_state_jacobian`, arranged as :func:`jacobian`'s 12.
    """
    a1, a2, jx, ju = acceleration_and_state_jacobian(pv, q1, q2, dq1, dq2, u1, u2)
    return a1, a2, (jx[0], jx[1], jx[2], jx[3], ju[0], ju[1],
                    jx[4], jx[5], jx[6], jx[7], ju[2], ju[3])


@register_jitable(inline="always")
def acceleration_and_state_jacobian(pv, q1, q2, dq1, dq2, u1, u2):
    """``(ddq1, ddq2, jx, ju)``: the accelerations and their derivatives, state and input apart.

    ``jx`` (8 numbers) is ``(d ddq1 / d (q1, q2, dq1, dq2), d ddq2 / d (q1, q2, dq1, dq2))``,
    ``ju`` (4) is ``(d ddq1 / d (u1, u2), d ddq2 / d (u1, u2))``: the entries of
    :func:`jacobian`, bit for bit. Inlined into compiled callers, the entries a caller
    does not use are not computed (the compiler drops them), so a caller that needs only
    the state derivatives, or one input's, takes this rather than a 12-tuple.
    """
    s1 = np.sin(q1)
    c1 = np.cos(q1)
    s2 = np.sin(q2)
    c2 = np.cos(q2)
    s12 = np.sin(q1 + q2)
    c12 = np.cos(q1 + q2)
    m11, m12, m22 = _mass_of(pv, c2)
    h1, h2 = _bias_of(pv, s1, s2, s12, dq1, dq2, u1, u2)
    a1, a2 = solve2(m11, m12, m22, h1, h2)
    a = pv[M2] * pv[L1] * pv[R2]
    g12 = pv[M2] * pv[G] * pv[R2] * c12
    # dh/dq
    h1_q1 = -pv[M1] * pv[G] * pv[R1] * c1 - pv[M2] * pv[G] * pv[L1] * c1 - g12
    h1_q2 = a * c2 * (2.0 * dq1 * dq2 + dq2 * dq2) - g12
    h2_q1 = -g12
    h2_q2 = -a * c2 * dq1 * dq1 - g12
    # dM/dq2 ddq
    dm11 = -2.0 * a * s2
    dm12 = -a * s2
    h1_q2 = h1_q2 - (dm11 * a1 + dm12 * a2)
    h2_q2 = h2_q2 - dm12 * a1
    # dh/ddq (Coriolis and friction)
    df1, df2 = friction_slope(pv, dq1, dq2)
    h1_d1 = 2.0 * a * s2 * dq2 - df1
    h1_d2 = 2.0 * a * s2 * (dq1 + dq2)
    h2_d1 = -2.0 * a * s2 * dq1
    h2_d2 = -df2
    # M^-1 once (three divisions rather than two per column)
    det = m11 * m22 - m12 * m12
    i11, i12, i22 = m22 / det, -m12 / det, m11 / det
    j_q1 = (i11 * h1_q1 + i12 * h2_q1, i12 * h1_q1 + i22 * h2_q1)
    j_q2 = (i11 * h1_q2 + i12 * h2_q2, i12 * h1_q2 + i22 * h2_q2)
    j_d1 = (i11 * h1_d1 + i12 * h2_d1, i12 * h1_d1 + i22 * h2_d1)
    j_d2 = (i11 * h1_d2 + i12 * h2_d2, i12 * h1_d2 + i22 * h2_d2)
    zero = 0.0 * q1
    j_u1 = (i11 * pv[D1] + zero, i12 * pv[D1] + zero)
    j_u2 = (i12 * pv[D2] + zero, i22 * pv[D2] + zero)
    return a1, a2, (j_q1[0], j_q2[0], j_d1[0], j_d2[0], j_q1[1], j_q2[1], j_d1[1], j_d2[1]), \
        (j_u1[0], j_u2[0], j_u1[1], j_u2[1])


@register_jitable
def regressor(pv, q1, q2, dq1, dq2, ddq1, ddq2):
    """The 2 x 10 regressor of SPEC.md 2.2, row-major (20 numbers).

    ``joint_torque = Y p`` with ``p = [m1 r1, m2 r2, m2, I1, I2, Ir, b1, b2, cf1, cf2]``;
    ``l1``, ``g`` and ``gr`` are taken from ``pv``.
    """
    l1, g, gr = pv[L1], pv[G], pv[GR]
    s1 = np.sin(q1)
    s2 = np.sin(q2)
    c2 = np.cos(q2)
    s12 = np.sin(q1 + q2)
    zero = 0.0 * q1
    return (
        g * s1,
        l1 * c2 * (2.0 * ddq1 + ddq2) - l1 * s2 * (2.0 * dq1 * dq2 + dq2 * dq2) + g * s12,
        l1 * l1 * ddq1 + g * l1 * s1,
        ddq1,
        ddq1 + ddq2,
        (gr * gr + 1.0) * ddq1 - gr * ddq2,
        dq1,
        zero,
        np.arctan(K_COULOMB * dq1),
        zero,
        zero,
        l1 * c2 * ddq1 + l1 * s2 * dq1 * dq1 + g * s12,
        zero,
        zero,
        ddq1 + ddq2,
        gr * gr * ddq2 - gr * ddq1,
        zero,
        dq2,
        zero,
        np.arctan(K_COULOMB * dq2),
    )


@register_jitable
def state_derivative(pv, q1, q2, dq1, dq2, u1, u2):
    """The vector field ``dx/dt = (dq1, dq2, ddq1, ddq2)``."""
    a1, a2 = acceleration(pv, q1, q2, dq1, dq2, u1, u2)
    return dq1, dq2, a1, a2
