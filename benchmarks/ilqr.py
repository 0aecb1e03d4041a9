"""iLQR on the paper's four swing-up problems (SPEC.md 4.2): wall time, iterations, cost.

Usage: python benchmarks/ilqr.py [--repeat 3] [--rtol 1e-4]
Wall time excludes compilation (one warm-up solve on a short horizon first).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pendulab.dynamics.angles import state_error
from pendulab.trajopt import ILQROptions, ilqr, paper_problem

PROBLEMS = [("acrobot", "M1"), ("acrobot", "M2"), ("pendubot", "M1"), ("pendubot", "M2")]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="solves per problem")
    parser.add_argument("--rtol", type=float, default=ILQROptions().rtol,
                        help="relative cost-reduction tolerance")
    args = parser.parse_args()
    options = ILQROptions(rtol=args.rtol, max_iter=2000)
    ilqr(paper_problem("acrobot", "M1", N=50), options=options)  # compile / load the cache
    print(f"iLQR, N = 6000, dt = 0.001, 5 N m, rtol = {args.rtol:g}, {args.repeat} runs")
    print(f"{'problem':<14}{'wall [s]':>10}{'iterations':>12}{'final cost':>12}"
          f"{'status':>12}  final error")
    for robot, model in PROBLEMS:
        problem = paper_problem(robot, model)
        times = []
        for _ in range(args.repeat):
            start = time.perf_counter()
            traj = ilqr(problem, options=options)
            times.append(time.perf_counter() - start)
        err = np.round(state_error(traj.X[-1], problem.goal), 3)
        print(f"{robot + ' ' + model:<14}{np.median(times):>10.2f}"
              f"{traj.metadata['iterations']:>12d}{traj.cost:>12.2f}"
              f"{traj.metadata['status']:>12}  {err}")


if __name__ == "__main__":
    main()
