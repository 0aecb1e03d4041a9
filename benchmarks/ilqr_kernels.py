"""Cost per knot of the compiled iLQR building blocks (what one MPC iteration is made of).

Times the RK4 step alone, the rollout with its cost, the line-search forward pass, the
exact RK4 linearisation and the backward pass on a horizon of N = 100 knots (the
stabilising MPC's), each called from compiled code so no Python dispatch is counted.
Prints the median over 7 repeats in ns per knot.

Then, through the public API only (so the same rows run on any version of the kernels):
one iteration of a whole ``ilqr`` solve (the paper problem at N = 1500, dt = 4 ms, stopping
only at ``max_iter``), as the difference of solves of ``2 n`` and ``n`` iterations over
``n`` (the set-up and the final gains cancel), and one control step of the stabilising
MPC along an acrobot swing-up trajectory. Medians of 7.

Usage: python benchmarks/ilqr_kernels.py [--model M1] [--robot acrobot]
       [--part {all,kernels,solve}]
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
from pendulab.trajopt import ILQROptions, ilqr, paper_problem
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
def _rollout(n, pr, X, U):
    for _ in range(n):
        kn.rollout(pr, U, X)


@numba.njit
def _forward(n, pr, ws):
    for _ in range(n):
        kn.forward_pass(pr, ws, 0.5)


@numba.njit
def _linearize(n, pv, X, U, F):
    for _ in range(n):
        kn.linearize(pv, DT, X, U, F)


@numba.njit
def _backward(n, pr, ws):
    for _ in range(n):
        kn.backward_pass(pr, ws, 1.0)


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


def kernel_rows(robot: str, model: str) -> list[tuple[str, float]]:
    """Median ns per knot of each building block on random data (N = 100)."""
    params, pv, U, rng = _setup(robot, model)
    X, Xn, Un = np.zeros((N + 1, 4)), np.zeros((N + 1, 4)), U.copy()
    Xref = np.tile([np.pi, 0.0, 0.0, 0.0], (N + 1, 1))
    Uref = np.zeros((N + 1, 2))
    Wx = np.broadcast_to(np.diag([0.1, 0.1, 0.01, 0.1]), (2, 2, 4, 4)).copy()
    Wu = np.broadcast_to(0.1 * np.eye(2), (2, 2, 2)).copy()
    We = np.zeros((2, 2))
    lo, hi = -params.selection * 6.0, params.selection * 6.0
    K, k = rng.normal(0.0, 0.01, (N, 2, 4)), rng.normal(0.0, 0.01, (N, 2))
    F = np.zeros((N, 4, 6))
    pr = kn.Problem(pv, X[0].copy(), DT, Xref, Uref, Wx, Wu, We, 0.0, N + 1, 0.01, lo, hi)
    ws = kn.Workspace(X, U, Xn, Un, F, K, k, np.zeros(1))
    kn.rollout(pr, U, X)
    return [("RK4 step only", ns_per_knot(_rk4_only, pv, X, U, Xn)),
            ("rollout with cost", ns_per_knot(_rollout, pr, X, U)),
            ("forward pass (line search)", ns_per_knot(_forward, pr, ws)),
            ("RK4 linearisation (exact)", ns_per_knot(_linearize, pv, X, U, F)),
            ("backward pass (box QP)", ns_per_knot(_backward, pr, ws))]


def solve_ms_per_iteration(robot: str, n: int = 10) -> float:
    """Median ms per iteration of a whole ``ilqr`` solve: ``(t(2 n) - t(n)) / n``."""
    problem = paper_problem(robot, "M1", N=1500, dt=0.004)

    def timed(iters: int) -> float:
        options = ILQROptions(max_iter=iters, rtol=0.0, atol=0.0)
        start = time.perf_counter()
        traj = ilqr(problem, options=options)
        assert traj.metadata["iterations"] == iters, traj.metadata["status"]
        return time.perf_counter() - start

    timed(1)  # compile or load
    diffs = [(timed(2 * n) - timed(n)) / n * 1e3 for _ in range(7)]
    return statistics.median(diffs)


def mpc_us_per_step(steps: int = 200) -> float:
    """Median us per control step of the acrobot's stabilising MPC along its nominal."""
    from pendulab.control.ilqr_mpc import stabilizing_mpc

    nominal = ilqr(paper_problem("acrobot", "M1", N=1500, dt=0.004),
                   options=ILQROptions(max_iter=200))
    ctrl = stabilizing_mpc(P.load("M1", robot="acrobot", variant=1, torque_limit=5.0), nominal)
    X = nominal.X
    ctrl(0.0, X[0])  # compile or load
    times = []
    for _ in range(7):
        ctrl.reset()
        start = time.perf_counter()
        for i in range(steps):
            ctrl(i * 0.002, X[min(i // 2, len(X) - 1)])
        times.append((time.perf_counter() - start) / steps * 1e6)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="M1")
    parser.add_argument("--robot", default="acrobot", choices=["acrobot", "pendubot"])
    parser.add_argument("--part", default="all", choices=["all", "kernels", "solve"])
    args = parser.parse_args()
    if args.part in ("all", "kernels"):
        rows = kernel_rows(args.robot, args.model)
        print(f"iLQR building blocks, {args.robot} {args.model}, N = {N}: median ns per knot")
        for name, ns in rows:
            print(f"  {name:<28}{ns:8.0f}")
        per_iter = (rows[3][1] + rows[4][1] + rows[2][1]) * N / 1e3
        print(f"  one iteration (linearise + backward + one forward pass): {per_iter:.0f} us")
    if args.part in ("all", "solve"):
        print("whole solves (public API), medians of 7:")
        for robot in ("acrobot", "pendubot"):
            print(f"  ilqr iteration, paper problem N = 1500, {robot:<9}"
                  f"{solve_ms_per_iteration(robot):8.3f} ms")
        print(f"  stabilising MPC control step (acrobot, N = 100)  {mpc_us_per_step():8.1f} us")


if __name__ == "__main__":
    main()
