"""The compiled step of the environments: every copy of a batch in one call.

:func:`step_batch` (serial) and :func:`step_batch_parallel` (numba threads over the copies)
run the same body, :func:`_step_copy`: the action through the action convention, one RK4
step of the plant, the reward, the truncation flag, the "up" flag and the observation. The
plain environment calls the serial kernel with one copy, so that one code serves both.

The RK4 step is the classic one (:func:`~pendulab.dynamics.integrators.make_rk4_offset`)
with the sines evaluated differently from :data:`~pendulab.dynamics.integrators.rk4`: the
state's ``cos``, ``sin`` of ``q1``, ``q2`` are libm's (kept from the last observation), each
stage's are those rotated by the stage's small shift
(:func:`~pendulab.dynamics.angles.shifted_sincos`: a series, libm beyond 0.125 rad) and
``sin(q1 + q2)`` is ``s1 c2 + c1 s2``. Two ``sincos`` calls a copy-step instead of about
twelve; the step agrees with ``integrators.rk4`` to 1e-12 (``tests/gym``), not bit for bit.

The task's scalars travel in one float array ``cfg`` (layout :data:`CFG_KEYS`): fewer
arguments make the call from Python cheaper, which is most of a small batch's step.
"""

from __future__ import annotations

import os

# numba's OpenMP threads spin while they wait for work by default; on a machine whose cores
# are shared (CI, a lab server) a spinning thread keeps its core from the thread that has
# the work: 1024 copies stepped at 0.07 M env-steps/s with spinning and 3.3 M with passive
# waiting (2 cores, load 14; benchmarks/gym_vector.py). libgomp reads this when numba
# starts its threads (at the first parallel step); a value set by the user wins.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numba  # noqa: E402
import numpy as np  # noqa: E402
from numba.extending import register_jitable  # noqa: E402

from ..dynamics import equations as eq  # noqa: E402
from ..dynamics.angles import mod_two_pi, shifted_sincos  # noqa: E402
from ..dynamics.integrators import make_rk4_offset  # noqa: E402
from .mapping import action_torque, observe  # noqa: E402

__all__ = ["step_batch", "step_batch_parallel", "all_finite", "CFG_KEYS", "TRIG_COLUMNS"]

#: Layout of ``cfg``: action code, dt (s), steps per episode, R, up bonus, up height (m),
#: observation code, max velocity (rad/s).
CFG_KEYS = ("action", "dt", "n_steps", "R", "up_bonus", "up_height", "observation",
            "max_velocity")
#: Columns of ``trig``: the angles of a copy's last observed state, their cosines and sines.
TRIG_COLUMNS = ("q1", "q2", "cos q1", "sin q1", "cos q2", "sin q2")


@register_jitable
def _same(a, b):
    """Whether the floats ``a`` and ``b`` are the same number (``0.0`` is not ``-0.0``)."""
    return a == b and (a != 0.0 or np.signbit(a) == np.signbit(b))


@register_jitable(inline="always")
def _xdot_shifted(pt, x, a, k, u):
    """The plant's vector field at ``x + a k`` for :func:`make_rk4_offset`.

    ``x`` is ``(q1, q2, dq1, dq2, cos q1, sin q1, cos q2, sin q2)``: the stage's sines come
    from the state's (:func:`~pendulab.dynamics.angles.shifted_sincos`, no libm call for
    a small shift) and ``sin(q1 + q2)`` by the angle-sum identity.
    """
    c1, s1 = shifted_sincos(x[4], x[5], x[0], a * k[0])
    c2, s2 = shifted_sincos(x[6], x[7], x[1], a * k[1])
    return _xdot_of(pt, x[2] + a * k[2], x[3] + a * k[3], u, c1, s1, c2, s2)


@register_jitable(inline="always")
def _xdot_of(pt, v1, v2, u, c1, s1, c2, s2):
    """The vector field at the angles of ``c1, s1, c2, s2`` and the velocities ``v1, v2``."""
    a1, a2 = eq._acceleration_of(pt, s1, s2, c2, s1 * c2 + c1 * s2, v1, v2, u[0], u[1])
    return (v1, v2, a1, a2)


#: RK4 from a state with its sines: ``(pt, x8, k1, u, dt) -> x_next`` (4-tuple).
_rk4_shifted = make_rk4_offset(_xdot_shifted)


@register_jitable(inline="always")
def _step_copy(i, pt, X, A, skip, steps, trig, active, limits, Q, cfg, obs, rew, trunc, up):
    act_code, dt, n_steps = int(cfg[0]), cfg[1], int(cfg[2])
    R, up_bonus, up_height = cfg[3], cfg[4], cfg[5]
    obs_code, vmax = int(cfg[6]), cfg[7]
    x = (X[i, 0], X[i, 1], X[i, 2], X[i, 3])
    # the sines of the state: the last call's (trig row: q1, q2, cos q1, sin q1, cos q2,
    # sin q2) while the state's angles are still those (the caller may set the state)
    if _same(x[0], trig[i, 0]) and _same(x[1], trig[i, 1]):
        c1, s1, c2, s2 = trig[i, 2], trig[i, 3], trig[i, 4], trig[i, 5]
    else:
        c1, s1, c2, s2 = np.cos(x[0]), np.sin(x[0]), np.cos(x[1]), np.sin(x[1])
    reward = 0.0
    done = False
    if not skip[i]:
        u1 = 0.0
        u2 = 0.0
        cost_u = 0.0
        for j in range(active.shape[0]):
            t = action_torque(A[i, j], act_code, limits[j])
            cost_u += t * t
            if active[j] == 0:
                u1 = t
            else:
                u2 = t
        u = (u1, u2)
        x8 = (x[0], x[1], x[2], x[3], c1, s1, c2, s2)
        x = _rk4_shifted(pt, x8, _xdot_of(pt, x[2], x[3], u, c1, s1, c2, s2), u, dt)
        X[i, 0] = x[0]
        X[i, 1] = x[1]
        X[i, 2] = x[2]
        X[i, 3] = x[3]
        steps[i] += 1
        # the wrapped error to the goal [pi, 0, 0, 0] (dynamics.angles.state_error)
        e0 = np.pi - mod_two_pi(np.pi - (x[0] - np.pi))
        e1 = np.pi - mod_two_pi(np.pi - x[1])
        e2, e3 = x[2], x[3]
        # e^T Q e written out (a loop indexing the tuple e doubled the step's time)
        cost_x = (e0 * (e0 * Q[0, 0] + e1 * Q[1, 0] + e2 * Q[2, 0] + e3 * Q[3, 0])
                  + e1 * (e0 * Q[0, 1] + e1 * Q[1, 1] + e2 * Q[2, 1] + e3 * Q[3, 1])
                  + e2 * (e0 * Q[0, 2] + e1 * Q[1, 2] + e2 * Q[2, 2] + e3 * Q[3, 2])
                  + e3 * (e0 * Q[0, 3] + e1 * Q[1, 3] + e2 * Q[2, 3] + e3 * Q[3, 3]))
        reward = -cost_x - R * cost_u
        done = steps[i] >= n_steps
        c1, s1, c2, s2 = np.cos(x[0]), np.sin(x[0]), np.cos(x[1]), np.sin(x[1])
    trig[i, 0] = x[0]
    trig[i, 1] = x[1]
    trig[i, 2] = c1
    trig[i, 3] = s1
    trig[i, 4] = c2
    trig[i, 5] = s2
    height = -pt[eq.L1] * c1 - pt[eq.L2] * (c1 * c2 - s1 * s2)  # the tip's y (m)
    is_up = height > up_height
    up[i] = is_up
    if not skip[i]:
        reward += up_bonus if is_up else 0.0
        reward *= dt
    rew[i] = reward
    trunc[i] = done
    o0, o1, o2, o3, o4, o5 = observe(obs_code, vmax, x[0], x[1], x[2], x[3], c1, s1, c2, s2)
    obs[i, 0] = o0
    obs[i, 1] = o1
    obs[i, 2] = o2
    obs[i, 3] = o3
    if obs.shape[1] == 6:
        obs[i, 4] = o4
        obs[i, 5] = o5


@numba.njit(cache=True)
def step_batch(pv, X, A, skip, steps, trig, active, limits, Q, cfg, obs, rew, trunc, up):
    """Step every copy ``i`` with ``skip[i]`` False (in place); write all outputs.

    ``pv`` (19,) the plant; ``X`` (n, 4) states; ``A`` (n, m) actions (float64, in the
    action convention of ``cfg``); ``steps`` (n,) int64 step counters; ``trig`` (n, 6) the
    sines of the last observed states (:data:`TRIG_COLUMNS`; written here, reused when
    ``X`` still holds those angles; start it as ``nan``); ``active`` (m,), ``limits`` (m,)
    the driven joints and their limits (N m); ``Q`` (4, 4); ``cfg`` (:data:`CFG_KEYS`);
    outputs ``obs`` (n, d) float32, ``rew`` (n,), ``trunc`` (n,) bool, ``up`` (n,) bool. A
    skipped copy (being reset) gets its observation, reward 0, no flag.
    """
    pt = eq.param_tuple(pv)
    for i in range(X.shape[0]):
        _step_copy(i, pt, X, A, skip, steps, trig, active, limits, Q, cfg, obs, rew, trunc, up)


@numba.njit(cache=True, parallel=True)
def step_batch_parallel(pv, X, A, skip, steps, trig, active, limits, Q, cfg, obs, rew, trunc,
                        up, n_threads):
    """:func:`step_batch` with the copies in ``n_threads`` contiguous blocks, one a thread.

    The blocks are the iterations of a ``prange``, so at most ``n_threads`` of numba's
    threads work (``numba.set_num_threads`` inside the kernel would keep numba from caching
    it), each on copies of its own.
    """
    pt = eq.param_tuple(pv)
    n = X.shape[0]
    for b in numba.prange(n_threads):
        for i in range(b * n // n_threads, (b + 1) * n // n_threads):
            _step_copy(i, pt, X, A, skip, steps, trig, active, limits, Q, cfg, obs, rew,
                       trunc, up)


@numba.njit(cache=True)
def all_finite(a):
    """Whether every entry of the 2-d array ``a`` is finite (no temporary array)."""
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            if not np.isfinite(a[i, j]):
                return False
    return True
