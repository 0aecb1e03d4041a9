"""Per-step compute time of iLQR-MPC over a whole swing-up (SPEC.md 4.3 paper settings).

Stabilising (N = 100, up to 10 iterations) along the iLQR nominal, and free (N = 200,
2 iterations), each run 10 s from the hanging state at the MPC's own step (5 ms), on the
ideal model. Prints the median and 99th percentile of the controller call time.

Usage: python benchmarks/mpc.py [--robot acrobot] [--model M1]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pendulab.control.ilqr_mpc import free_mpc, stabilizing_mpc
from pendulab.dynamics.angles import state_error
from pendulab.dynamics.integrators import step
from pendulab.trajopt import ilqr, paper_problem


def run(params, ctrl, t_final: float, dt_sim: float = 0.001) -> tuple[np.ndarray, np.ndarray]:
    """Closed loop with RK4; returns the call times (s) and the final state."""
    pv = params.as_array()
    sub = int(round(ctrl.dt / dt_sim))
    x, times = np.zeros(4), []
    ctrl.reset()
    for i in range(int(round(t_final / ctrl.dt))):
        start = time.perf_counter()
        u = ctrl(i * ctrl.dt, x)
        times.append(time.perf_counter() - start)
        for _ in range(sub):
            x = step("rk4", pv, x, u, dt_sim)
    return np.array(times), x


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="acrobot", choices=["acrobot", "pendubot"])
    parser.add_argument("--model", default="M1")
    parser.add_argument("--t-final", type=float, default=10.0)
    args = parser.parse_args()
    problem = paper_problem(args.robot, args.model)
    traj = ilqr(problem)
    ctrls = {"stabilising": stabilizing_mpc(problem.params, traj),
             "free": free_mpc(problem.params)}
    print(f"iLQR-MPC per-step compute, {args.robot} {args.model}, {args.t_final:g} s, "
          "control every 5 ms")
    print(f"{'controller':<13}{'N':>5}{'iter':>6}{'median [ms]':>13}{'p99 [ms]':>10}"
          f"{'max [ms]':>10}  final error")
    for name, ctrl in ctrls.items():
        run(problem.params, ctrl, 0.05)  # compile / load the cache
        times, x = run(problem.params, ctrl, args.t_final)
        ms = times * 1e3
        err = np.round(state_error(x), 3)
        print(f"{name:<13}{ctrl.N:>5}{ctrl.options.max_iter:>6}{np.median(ms):>13.3f}"
              f"{np.percentile(ms, 99):>10.3f}{ms.max():>10.3f}  {err}")


if __name__ == "__main__":
    main()
