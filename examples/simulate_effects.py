"""Simulate with effects: LQR balance under noise, delay, a slow motor and kicks.

The pendubot starts near the top; the same LQR balances it once ideally and once with
measurement noise on the velocities (filtered by a low-pass), a 5 ms delay, a first-order
torque response and two Gaussian torque kicks per joint. The figure shows the positions,
velocities and torques of the run with effects (measured and filtered overlays); the table
compares the two runs.
"""

import argparse
import os
from pathlib import Path

import numpy as np

from pendulab import params
from pendulab.control import LQRController
from pendulab.filters import LowPass
from pendulab.sim import GaussianPulses, simulate
from pendulab.viz import plot_result

FAST = os.environ.get("PENDULAB_EXAMPLES_FAST") == "1"  # the smoke run of CI
parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", type=Path, default=Path("out/examples/simulate_effects"))
out = parser.parse_args().out
out.mkdir(parents=True, exist_ok=True)

plant = params.load("M2.1", robot="pendubot")
x0 = [np.pi - 0.1, 0.1, 0.0, 0.0]
t_final = 2.0 if FAST else 6.0
controller = LQRController(plant)
ideal = simulate(plant, controller, x0, t_final, 0.002)
kicks = GaussianPulses.random(np.random.default_rng(1), t_final, n_per_joint=2,
                              min_dist=1.0 if FAST else 2.0, a_range=(0.2, 0.5))
real = simulate(plant, controller, x0, t_final, 0.002, meas_noise=[0, 0, 0.05, 0.05],
                delay=0.005, torque_response=0.8, perturbation=kicks,
                filter=LowPass([1.0, 1.0, 0.3, 0.3]), seed=0)
plot_result(real, out / "simulate_effects.png", title="LQR balance with effects (pendubot)")

print("| run | final error q1, q2 (rad) | max torque (N m) |")
print("| --- | --- | --- |")
for name, run in (("ideal", ideal), ("with effects", real)):
    err = run.final_state[:2] - np.array([np.pi, 0.0])
    print(f"| {name} | {err[0]:+.4f}, {err[1]:+.4f} | {np.abs(run.u).max():.2f} |")
