"""Helpers shared by the benchmark scripts: BLAS pinning and robust timing."""

from __future__ import annotations

import os
import statistics
import time

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


def median_time(fn, repeats: int = 5, warmup: int = 1) -> tuple[float, list[float]]:
    """Median wall time of ``fn()`` over ``repeats`` runs (after ``warmup`` runs), and all times."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), times


def machine_reference(steps: int = 100_000, repeats: int = 7) -> float:
    """Median ns per compiled RK4 step of the acrobot (M1): a yardstick for comparing wall
    times measured on different machines (the MPC benchmarks scale with it)."""
    import numba
    import numpy as np

    from pendulab import params as P
    from pendulab.sim.integrators import rk4

    @numba.njit
    def run(n, pv, x):
        s = 0.0
        for i in range(n):
            y = rk4(pv, (x[0] + 1e-6 * (i % 1000), x[1], x[2], x[3]), (0.0, 0.5), 0.005)
            s += y[0]
        return s

    pv = tuple(P.load("M1", robot="acrobot", variant=1).as_array())
    x = np.array([0.3, -0.2, 1.0, -0.5])
    run(10, pv, x)
    best, _ = median_time(lambda: run(steps, pv, x), repeats=repeats, warmup=0)
    return best / steps * 1e9
