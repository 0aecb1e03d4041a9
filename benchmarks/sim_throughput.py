"""Simulation throughput (issue: foundation).

Prints RK4 steps per second for
(a) the compiled closed loop with LQR (target >= 2 million steps/s),
(b) simulate() with a plain Python controller and the full noise/delay/filter pipeline
    (target >= 50 000 steps/s),
(c) batched numpy dynamics evaluations (target >= 5 million state evaluations/s).
Medians of several runs (machines are shared and noisy).

    python benchmarks/sim_throughput.py [--quick]
"""

from __future__ import annotations

import argparse

import numpy as np
from _common import median_time

from pendulab import params as P
from pendulab.control import LQRController
from pendulab.dynamics import state_derivative
from pendulab.filters import LowPass
from pendulab.sim import GaussianPulses, simulate


class PythonLQR:
    """A plain Python controller (no compiled form)."""

    def __init__(self, inner):
        self.inner = inner

    def reset(self):
        pass

    def __call__(self, t, x):
        return self.inner(t, x)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer steps and repeats")
    args = ap.parse_args()
    scale = 0.1 if args.quick else 1.0
    plant = P.load("M2.1", robot="pendubot")
    lqr = LQRController(plant)
    x0 = [np.pi - 0.05, 0.05, 0.0, 0.0]
    dt = 1e-3

    n_a = int(200_000 * scale)
    walls = []

    def run_a():
        walls.append(simulate(plant, lqr, x0, n_a * dt, dt).meta["wall_time"])

    t_a, _ = median_time(run_a, repeats=7)
    loop_only = float(np.median(walls[1:]))
    print(f"(a) compiled closed loop, LQR, RK4: {n_a / t_a / 1e6:.2f} M steps/s "
          f"(simulate() call), {n_a / loop_only / 1e6:.2f} M steps/s (loop only); target 2")

    n_b = int(50_000 * scale)
    effects = dict(meas_noise=[0.001, 0.001, 0.05, 0.05], torque_noise=[0.05, 0.05],
                   delay=0.004, torque_response=0.8, process_noise=[0, 0, 1e-5, 1e-5],
                   perturbation=GaussianPulses([0, 1], [10.0, 20.0], [0.05, 0.05], [1.0, 1.0]))
    py = PythonLQR(lqr)
    t_b, _ = median_time(lambda: simulate(plant, py, x0, n_b * dt, dt, seed=1,
                                          filter=LowPass([1, 1, 0.3, 0.3]), **effects),
                         repeats=5)
    print(f"(b) simulate(), Python controller, noise+delay+filter+response+perturbation: "
          f"{n_b / t_b / 1e3:.0f} k steps/s; target 50")

    n_c = 200_000
    rng = np.random.default_rng(0)
    X = rng.uniform(-3, 3, (n_c, 4))
    U = rng.uniform(-6, 6, (n_c, 2))
    t_c, _ = median_time(lambda: state_derivative(plant, X, U), repeats=7)
    print(f"(c) batched numpy dynamics: {n_c / t_c / 1e6:.1f} M state evaluations/s; target 5")


if __name__ == "__main__":
    main()
