"""Cost per knot of the compiled iLQR building blocks (what one MPC iteration is made of).

Times the RK4 step alone, the rollout with its cost, the line-search forward pass, the
exact RK4 linearisation and the backward pass on a horizon of N = 100 knots (the
stabilising MPC's), each called from compiled code so no Python dispatch is counted.
Prints the median over 7 repeats in ns per knot.

Usage: python benchmarks/ilqr_kernels.py [--model M1] [--robot acrobot]
"""

from __future__ import annotations

import argparse
import statistics
import time

import _common  # noqa: F401  (pins BLAS threads)
import numba
import numpy as np

from pendulab import params as P
from pendulab.dynamics.integrators import rk4
from pendulab.trajopt import _kernels as kn

N, DT, CALLS = 100, 0.005, 2000


@numba.njit
def _rk4_only(n, pv, X, U, Xn):
    for _ in range(n):
        for i in range(X.shape[0] - 1):
            xn = rk4(pv, (X[i, 0], X[i, 1], X[i, 2], X[i, 3]), (U[i, 0], U[i, 1]), DT)
            for j in range(4):
                Xn[i + 1, j] = xn[j]


@numba.njit
def _rollout(n, pv, X, U, Xref, Uref, Wx, Wu, We, lo, hi):
    for _ in range(n):
        kn.rollout(pv, X[0].copy(), DT, U, X, Xref, Uref, Wx, Wu, We, 0.0, N + 1, 0.01, lo, hi)


@numba.njit
def _forward(n, pv, X, U, K, k, Xn, Un, Xref, Uref, Wx, Wu, We, lo, hi):
    for _ in range(n):
        kn.forward_pass(pv, DT, X, U, K, k, 0.5, Xn, Un, Xref, Uref, Wx, Wu, We, 0.0, N + 1,
                        0.01, lo, hi)


@numba.njit
def _linearize(n, pv, X, U, F):
    for _ in range(n):
        kn.linearize(pv, DT, X, U, F)


@numba.njit
def _backward(n, pv, X, U, F, K, k, Xref, Uref, Wx, Wu, We, lo, hi):
    for _ in range(n):
        kn.backward_pass(pv, X, U, F, K, k, Xref, Uref, Wx, Wu, We, 0.0, N + 1, 0.01, 1.0, lo,
                         hi)


def ns_per_knot(fn, *args) -> float:
    fn(1, *args)  # compile
    times = []
    for _ in range(7):
        start = time.perf_counter()
        fn(CALLS, *args)
        times.append((time.perf_counter() - start) / CALLS / N * 1e9)
    return statistics.median(times)


def _setup(robot: str, model: str):
    """Model (as a tuple, as kn.solve passes it) and a random input sequence (N+1, 2)."""
    params = P.load(model, robot=robot, variant=1, torque_limit=6.0)
    rng = np.random.default_rng(0)
    U = rng.normal(0.0, 1.0, (N + 1, 2)) * params.selection
    return params, tuple(params.as_array()), U, rng


def rk4_step_ns(robot: str = "acrobot", model: str = "M1") -> float:
    """Median ns per compiled RK4 step (this script's first figure): the machine
    reference that ``study.py`` prints, so wall times compare across machines."""
    _, pv, U, _ = _setup(robot, model)
    return ns_per_knot(_rk4_only, pv, np.zeros((N + 1, 4)), U, np.zeros((N + 1, 4)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="M1")
    parser.add_argument("--robot", default="acrobot", choices=["acrobot", "pendubot"])
    args = parser.parse_args()
    params, pv, U, rng = _setup(args.robot, args.model)
    X, Xn, Un = np.zeros((N + 1, 4)), np.zeros((N + 1, 4)), U.copy()
    Xref = np.tile([np.pi, 0.0, 0.0, 0.0], (N + 1, 1))
    Uref = np.zeros((N + 1, 2))
    Wx = np.broadcast_to(np.diag([0.1, 0.1, 0.01, 0.1]), (2, 2, 4, 4)).copy()
    Wu = np.broadcast_to(0.1 * np.eye(2), (2, 2, 2)).copy()
    We = np.zeros((2, 2))
    lo, hi = -params.selection * 6.0, params.selection * 6.0
    K, k = rng.normal(0.0, 0.01, (N, 2, 4)), rng.normal(0.0, 0.01, (N, 2))
    F = np.zeros((N, 4, 6))
    kn.rollout(pv, X[0].copy(), DT, U, X, Xref, Uref, Wx, Wu, We, 0.0, N + 1, 0.01, lo, hi)
    rows = [("RK4 step only", ns_per_knot(_rk4_only, pv, X, U, Xn)),
            ("rollout with cost", ns_per_knot(_rollout, pv, X, U, Xref, Uref, Wx, Wu, We, lo,
                                              hi)),
            ("forward pass (line search)", ns_per_knot(_forward, pv, X, U, K, k, Xn, Un, Xref,
                                                       Uref, Wx, Wu, We, lo, hi)),
            ("RK4 linearisation (exact)", ns_per_knot(_linearize, pv, X, U, F)),
            ("backward pass (box QP)", ns_per_knot(_backward, pv, X, U, F, K, k, Xref, Uref, Wx,
                                                   Wu, We, lo, hi))]
    print(f"iLQR building blocks, {args.robot} {args.model}, N = {N}: median ns per knot")
    for name, ns in rows:
        print(f"  {name:<28}{ns:8.0f}")
    per_iter = (rows[3][1] + rows[4][1] + rows[2][1]) * N / 1e3
    print(f"  one iteration (linearise + backward + one forward pass): {per_iter:.0f} us")


if __name__ == "__main__":
    main()
