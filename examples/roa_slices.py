"""ROA slices: two estimates of the LQR's region of attraction, drawn over simulated runs.

The acrobot's saturated LQR at the upright; Najafi's sampling (the Lyapunov derivative) and
the simulation-based estimate give ellipsoids ``(x - x*)^T S (x - x*) <= rho``. The figure
shows their slices through the goal over simulated runs (green: converged, red: failed);
the table their rho, volume and verification.
"""

import argparse
import os
from pathlib import Path

from pendulab import params
from pendulab.roa import lqr_closed_loop, najafi, simulation
from pendulab.viz import plot_roa_slices

FAST = os.environ.get("PENDULAB_EXAMPLES_FAST") == "1"  # the smoke run of CI
parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", type=Path, default=Path("out/examples/roa_slices"))
out = parser.parse_args().out
out.mkdir(parents=True, exist_ok=True)

loop = lqr_closed_loop(params.load("M2.1", robot="acrobot"), Q=(1, 1, 1, 1), R=1.0)
n = 20 if FAST else 200  # verification runs on the boundary
estimates = [najafi(loop, n_samples=20_000 if FAST else 100_000, seed=0, n_verify=n),
             simulation(loop, n_samples=200 if FAST else 2_000, seed=0, n_verify=n)]
plot_roa_slices(loop, estimates, n_background=100 if FAST else 400,
                path=out / "roa_slices.png")
for estimate in estimates:
    print(estimate.summary())
