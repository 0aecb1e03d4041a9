"""The affine filter step in compiled code.

Shared by the simulation's filter stage (:mod:`pendulab.sim.pipeline`) and a compiled
:class:`~pendulab.control.Filtered`.
"""

from __future__ import annotations

from numba.extending import register_jitable

from ..dynamics.angles import turn_shift

__all__ = ["filter_step"]


@register_jitable
def _affine(M, N, e, z, nz, w0, w1, w2, w3, u_prev, out, offset, n):
    """``out[offset + i] = e_i + N_i [w, u_prev] + M_i z`` for ``i < n`` (one summation order)."""
    for i in range(n):
        acc = e[i] + N[i, 4] * u_prev[0] + N[i, 5] * u_prev[1]
        for j in range(nz):
            acc += M[i, j] * z[j]
        acc += N[i, 0] * w0
        acc += N[i, 1] * w1
        acc += N[i, 2] * w2
        acc += N[i, 3] * w3
        out[offset + i] = acc


@register_jitable
def filter_step(k, FA, FB, FC, FD, Fez, Fey, Fc, z, Xm, u_prev, Xe):
    """Affine filter step: ``Xe[k] = C z + D w + e_y``, ``z <- A z + B w + e_z``.

    ``w = [xm, u_prev]``, in the frame of the centre ``Fc`` (see
    :mod:`pendulab.filters.online`). ``z`` has length ``2 nz``: the state, then a work area
    (no allocation per step).
    """
    nz = z.shape[0] // 2  # z holds the filter state and a work area of the same size
    w0, w1, w2, w3 = Xm[k, 0], Xm[k, 1], Xm[k, 2], Xm[k, 3]
    s0, s1 = turn_shift(w0, Fc[0]), turn_shift(w1, Fc[1])
    moved = s0 != 0.0 or s1 != 0.0  # only a centred filter, whose state is the estimate
    if moved:
        w0, w1 = w0 - s0, w1 - s1
        z[0] -= s0
        z[1] -= s1
    _affine(FC, FD, Fey, z, nz, w0, w1, w2, w3, u_prev, Xe[k], 0, 4)
    _affine(FA, FB, Fez, z, nz, w0, w1, w2, w3, u_prev, z, nz, nz)
    for i in range(nz):
        z[i] = z[nz + i]
    if moved:
        Xe[k, 0] += s0
        Xe[k, 1] += s1
        z[0] += s0
        z[1] += s1
