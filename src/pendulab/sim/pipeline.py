"""The simulation step pipeline of SPEC.md 3, as compiled kernels.

The stages are written once (``register_jitable``) and used by two drivers: a fully
compiled closed loop for controllers with a numba form (:func:`run_compiled`), and the
two per-control-step kernels the Python loop calls around a plain Python controller
(:func:`sense_and_filter`, :func:`actuate_and_advance`).

Arrays: ``X`` (N+1, 4) true states; ``Xm``/``Xe`` (N+1, 4) measured and estimated states;
``Ucon`` (N+1, 2) controller outputs; ``Ufric`` (N+1, 2) friction compensation; ``U``
(N+1, 2) actuator outputs (without the perturbation). Noise arrays have zero rows when the
effect is off; ``comp`` (:meth:`~pendulab.dynamics.compensation.FrictionCompensation.vector`)
and ``Ufric`` have zero length without compensation.
"""

from __future__ import annotations

import functools

import numba
import numpy as np
from numba import types
from numba.core.errors import NumbaError
from numba.extending import register_jitable

from ..dynamics.compensation import LIMIT, ON, compensation_torque
from ..dynamics.integrators import step_by_id
from ..dynamics.kernels import POLICY_TYPE
from ..filters.kernels import filter_step as _filter


@register_jitable
def _sense(k, X, delay_steps, vel_only, meas_noise, Xm):
    """Write the (delayed, noisy) measurement of step k into ``Xm[k]``."""
    kd = k - delay_steps
    if kd < 0:
        kd = 0
    for j in range(4):
        src = kd if (j >= 2 or not vel_only) else k
        Xm[k, j] = X[src, j]
    if meas_noise.shape[0] > 0:
        for j in range(4):
            Xm[k, j] += meas_noise[k, j]


@register_jitable
def _actuate(k, u_des1, u_des2, u_prev, k_resp, tau_noise, limit, sel, comp, f1, f2):
    """Torque response, torque noise, clipping and the D matrix; updates ``u_prev``.

    With compensation (``comp`` not empty) an active joint's motor gets ``u_des + f``, a
    compensated passive joint's motor ``f`` alone, within its compensation bound.
    """
    for j in range(2):
        ud = u_des1 if j == 0 else u_des2
        lim, s = limit[j], sel[j]
        if comp.shape[0] > 0:
            f = f1 if j == 0 else f2
            if s != 0.0:
                ud = ud + f
            elif comp[ON + j] != 0.0:
                ud, lim, s = f, comp[LIMIT + j], 1.0
        u = u_prev[j] + k_resp * (ud - u_prev[j])
        if tau_noise.shape[0] > 0:
            u += tau_noise[k, j]
        u = min(max(u, -lim), lim) * s
        u_prev[j] = u


@register_jitable
def _advance(k, X, U, pert, proc_noise, pv, method, dt):
    """Integrate from step k to k+1 with the applied torque ``U[k] + pert[k]``.

    Returns False when the new state is not finite (the simulation diverged).
    """
    u1 = U[k, 0]
    u2 = U[k, 1]
    if pert.shape[0] > 0:
        u1 += pert[k, 0]
        u2 += pert[k, 1]
    xn = step_by_id(method, pv, (X[k, 0], X[k, 1], X[k, 2], X[k, 3]), (u1, u2), dt)
    ok = True
    for j in range(4):
        X[k + 1, j] = xn[j]
        if proc_noise.shape[0] > 0:
            X[k + 1, j] += proc_noise[k, j]
        if not np.isfinite(X[k + 1, j]):
            ok = False
    return ok


@numba.njit(cache=True)
def sense_and_filter(k, X, delay_steps, vel_only, meas_noise, Xm,
                     FA, FB, FC, FD, Fez, Fey, Fc, z, u_prev, Xe):
    """Measurement and filter of control step ``k`` (for the Python loop)."""
    _sense(k, X, delay_steps, vel_only, meas_noise, Xm)
    _filter(k, FA, FB, FC, FD, Fez, Fey, Fc, z, Xm, u_prev, Xe)


@numba.njit(cache=True)
def actuate_and_advance(k, n_hold, u_des, u_prev, k_resp, tau_noise, limit, sel, comp,
                        X, Xm, Xe, Ucon, Ufric, U, pert, proc_noise, pv, method, dt):
    """Actuate ``u_des`` (2,) at step ``k`` and integrate ``n_hold`` steps holding it.

    The friction compensation, if any, is evaluated at the estimated velocity ``Xe[k]``.
    Returns the index of the last state written, or ``-(index)`` - 1 on divergence.
    """
    n = X.shape[0] - 1
    f1 = f2 = 0.0
    if comp.shape[0] > 0:
        f1, f2 = compensation_torque(comp, Xe[k, 2], Xe[k, 3])
    _actuate(k, u_des[0], u_des[1], u_prev, k_resp, tau_noise, limit, sel, comp, f1, f2)
    last = k
    for i in range(k, min(k + n_hold, n + 1)):
        Ucon[i, 0] = u_des[0]
        Ucon[i, 1] = u_des[1]
        if comp.shape[0] > 0:
            Ufric[i, 0] = f1
            Ufric[i, 1] = f2
        U[i, 0] = u_prev[0]
        U[i, 1] = u_prev[1]
        if i > k:  # between control updates the controller's view is held
            for j in range(4):
                Xm[i, j] = Xm[k, j]
                Xe[i, j] = Xe[k, j]
        if i < n:
            if not _advance(i, X, U, pert, proc_noise, pv, method, dt):
                return -(i + 1) - 1
            last = i + 1
    return last


def _closed_loop(policy, pdata, t0, dt, n_ctrl, X, Xm, Xe, Ucon, Ufric, U, delay_steps,
                 vel_only, meas_noise, FA, FB, FC, FD, Fez, Fey, Fc, z, k_resp, tau_noise, limit,
                 sel, comp, pert, proc_noise, pv, method):
    """The whole closed loop in compiled code, for a numba ``policy(t, x, data) -> (u1, u2)``.

    Returns the last state index written (N on success), or ``-k - 1`` with ``k`` the first
    index not to keep: the non-finite state, or the step whose torque was non-finite.
    """
    n = X.shape[0] - 1
    u_prev = np.zeros(2)
    u_des = np.zeros(2)
    # an int64 from the start: a literal 0 made numba compile actuate_and_advance twice
    # (for the literal, then for int64), about 1 s of a cold first run
    k = np.int64(0)
    while k <= n:
        _sense(k, X, delay_steps, vel_only, meas_noise, Xm)
        _filter(k, FA, FB, FC, FD, Fez, Fey, Fc, z, Xm, u_prev, Xe)
        xe = (Xe[k, 0], Xe[k, 1], Xe[k, 2], Xe[k, 3])
        u = policy(t0 + k * dt, xe, pdata)
        u_des[0] = u[0]
        u_des[1] = u[1]
        if not (np.isfinite(u_des[0]) and np.isfinite(u_des[1])):
            return -k - 1
        last = actuate_and_advance(k, n_ctrl, u_des, u_prev, k_resp, tau_noise, limit, sel,
                                   comp, X, Xm, Xe, Ucon, Ufric, U, pert, proc_noise, pv,
                                   method, dt)
        if last < 0:
            return last
        k += n_ctrl
    return n


#: The loop specialised on each policy (numba cannot cache a function taking a dispatcher).
_generic_loop = numba.njit(_closed_loop)
#: Steps a policy runs in the cached loop of :data:`POLICY_TYPE` before the loop specialised
#: on it is compiled: the cached loop costs no compile (seconds) but more per call (the
#: argument types: about 0.3 ms) and per step (an indirect call: about 0.2 us), so a
#: process that runs a policy for millions of steps (a benchmark, the study) specialises.
SPECIALISE_AFTER = 1_000_000
_steps_run: dict[int, int] = {}  # id(policy) -> steps it ran in the cached loop


@functools.cache
def _typed_loop(sig: tuple) -> numba.core.dispatcher.Dispatcher:
    """The loop compiled (or loaded from the disk cache) for the argument types ``sig``."""
    return numba.njit(sig, cache=True)(_closed_loop)


def run_compiled(policy, pdata, t0, dt, n_ctrl, X, *args):
    """Run the closed loop of :func:`_closed_loop` (same arguments, same result).

    The first :data:`SPECIALISE_AFTER` steps of a policy in a process run in the loop that
    takes the policy as a first-class function (:data:`~pendulab.dynamics.kernels.POLICY_TYPE`):
    compiled once per set of argument types and cached on disk, so a single run (``pendulab
    swingup``) compiles only the policy, or loads it. Later runs, and a policy that does
    not fit that type (``data`` not a C-contiguous float64 vector, a return value not two
    floats), run in the loop specialised on the policy (compiled in each process, the
    bit-identical result).
    """
    args = (t0, dt, n_ctrl, X, *args)
    done = _steps_run.get(id(policy), 0)
    if done < SPECIALISE_AFTER and numba.typeof(pdata) == types.float64[::1]:
        _steps_run[id(policy)] = done + X.shape[0]
        sig = (POLICY_TYPE, types.float64[::1]) + tuple(numba.typeof(a) for a in args)
        try:
            return _typed_loop(sig)(policy, pdata, *args)
        except NumbaError:  # the policy does not fit POLICY_TYPE: specialise the loop on it
            _steps_run[id(policy)] = SPECIALISE_AFTER
    return _generic_loop(policy, pdata, *args)
