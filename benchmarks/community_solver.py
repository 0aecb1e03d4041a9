"""Where one solve of the community MPC goes: its parts timed alone on a real MPC window.

Runs the ``ilqr-mpc-community`` entry on a perturbed robustness-v2 task (``--task``, default
24: m2r2 at 0.8, a failing task whose steps use all 10 iterations) for ``--steps`` control
steps, then times from compiled loops, on that step's buffer (CPU time of this process, the
minimum over repeats: the machine is shared): one whole MPC step (``mpc_policy``, its
buffer restored before each call), and the solver's parts: the rollout, the rollout that
also linearises, the cost, the linearisation, the backward pass, the forward pass with and
without the trial's Jacobians. Run it on two versions of the code for the solver-only ratio.

Usage: python benchmarks/community_solver.py [--robot acrobot] [--task 24] [--steps 1500]
"""

from __future__ import annotations

import argparse
import inspect
import time

import _common  # noqa: F401  (pins BLAS threads)
import numba
import numpy as np

from pendulab.control import ilqr_mpc as im
from pendulab.dynamics import equations as eq
from pendulab.dynamics.integrators import step
from pendulab.trajopt import _community as cm
from pendulab.trajopt import _kernels as kn

#: The backward pass's signature before its scratch array went (for older versions).
_SCRATCH = "w" in inspect.signature(cm._backward.py_func).parameters
_ROLLOUT_F = "F" in inspect.signature(cm.rollout.py_func).parameters
PARTS = ("rollout", "rollout + Jacobians", "cost", "linearize", "backward", "forward",
         "forward + Jacobians")


def mpc_buffer(robot: str, index: int, steps: int) -> tuple[np.ndarray, float, tuple]:
    """The entry's buffer after ``steps`` closed-loop steps of task ``index``; t, state."""
    from mpc import task_setup

    settings, plant, ctrl = task_setup(robot, index)
    pv = plant.as_array()
    ctrl.reset()
    x = np.zeros(4)
    for i in range(steps):
        x = step("rk4", pv, x, ctrl(i * settings.dt, x), settings.dt)
    return ctrl.primary._data.copy(), steps * settings.dt, (x[0], x[1], x[2], x[3])


@numba.njit
def _restore(d, d0):
    for j in range(d.shape[0]):
        d[j] = d0[j]


@numba.njit
def _policy(n, t, x, d, d0, call):
    for _ in range(n):
        _restore(d, d0)
        if call:
            im.mpc_policy(t, x, d)


@numba.njit
def _backward(pr, U, F, E, K, k, regu, a, w):
    if _SCRATCH:
        return cm._backward(pr, U, F, E, K, k, regu, a, w)
    return cm._backward(pr, U, F, E, K, k, regu, a)


@numba.njit
def _rollout_jac(pt, x0, dt, U, X, lo, hi, F):
    if _ROLLOUT_F:
        cm.rollout(pt, x0, dt, U, X, lo, hi, F)
    else:
        cm.rollout(pt, x0, dt, U, X, lo, hi)
        cm.linearize(pt, dt, X, U, F)


@numba.njit
def _part(n, which, d):
    """``n`` calls of part ``which`` (index into PARTS) on the solved buffer ``d``."""
    b = im._views(d)
    X, U, F, K, k = b.X, b.U, b.F, b.K, b.k
    pv, lo, hi, dt = b.pv, b.lo, b.hi, d[1]
    x0 = X[0].copy()
    a = cm.active_input(pv, lo, hi)
    pt = eq.param_tuple(pv)  # as the solver passes them
    pr = kn.Problem(pt, x0, dt, b.Xref, b.Uref, b.Wx, b.Wu, b.We, d[2], X.shape[0], d[3], lo,
                    hi)
    E = np.empty((X.shape[0], 4))
    w = np.empty(64)
    Xn, Un, Ft = b.Xn.copy(), U.copy(), F.copy()
    cm.cost(pr, X, U, a, E)
    s = 0.0
    for _ in range(n):
        if which == 0:
            cm.rollout(pt, x0, dt, U, Xn, lo, hi)
        elif which == 1:
            _rollout_jac(pt, x0, dt, U, Xn, lo, hi, Ft)
        elif which == 2:
            s += cm.cost(pr, X, U, a, E)
        elif which == 3:
            cm.linearize(pt, dt, X, U, Ft)
        elif which == 4:
            s += _backward(pr, U, F, E, K, k, 1.0, a, w)
        elif which == 5:
            s += cm._forward(pr, X, U, K, k, Xn, Un, None, E, a)
        else:
            s += cm._forward(pr, X, U, K, k, Xn, Un, Ft, E, a)
    return s


def cpu_us(fn, *args, n: int, repeats: int = 11) -> float:
    """Minimum CPU time per call (us) of ``fn(n, *args)`` over ``repeats``."""
    fn(1, *args)
    best = np.inf
    for _ in range(repeats):
        start = time.process_time()
        fn(n, *args)
        best = min(best, (time.process_time() - start) / n * 1e6)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="acrobot", choices=["acrobot", "pendubot"])
    parser.add_argument("--task", type=int, default=24)
    parser.add_argument("--steps", type=int, default=1500)
    args = parser.parse_args()
    d0, t, x = mpc_buffer(args.robot, args.task, args.steps)
    d = d0.copy()
    step_us = cpu_us(_policy, t, x, d, d0, True, n=300) - cpu_us(_policy, t, x, d, d0, False,
                                                                 n=300)
    _restore(d, d0)
    im.mpc_policy(t, x, d)
    iters = int(im._views(d).st[3])
    print(f"ilqr-mpc-community {args.robot}, v2 task {args.task}, step {args.steps}: "
          f"{iters} iterations, {step_us:.1f} us CPU per MPC step")
    for which, name in enumerate(PARTS):
        print(f"  {name:<22}{cpu_us(_part, which, d.copy(), n=2000):8.2f} us")


if __name__ == "__main__":
    main()
