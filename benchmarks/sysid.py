"""System identification speed (issue 6): the fit of one hour of 1 kHz data.

Synthesises one hour of model M1 moving along a designed Fourier excitation at 1 kHz
(3.6 million samples, velocity noise 0.05 rad/s, torque noise 0.05 N m, AK80-6 V2
quantisation), preprocesses it once, then prints the median wall time of
``sysid.fit`` (9 free parameters, robust standard errors, regressor filtering) over a few
runs, and the preprocessing time.

    python benchmarks/sysid.py [--quick]
"""

from __future__ import annotations

import argparse
import time

from _common import median_time

from pendulab import params as P
from pendulab import sysid


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="6 minutes of data, fewer repeats")
    args = ap.parse_args()
    duration, fs = (360.0 if args.quick else 3600.0), 1000.0
    model = P.load("M1")
    design = sysid.design_excitation(model, period=10.0, harmonics=5, seed=0)
    rec = sysid.synthetic_recording(model, design.trajectory, duration, fs, seed=1)
    start = time.perf_counter()
    data = sysid.preprocess(rec)
    t_pre = time.perf_counter() - start
    results = []
    t_fit, times = median_time(lambda: results.append(sysid.fit(data, model)),
                               repeats=2 if args.quick else 3)
    fit = results[-1]
    print(f"{len(data) / 1e6:.2f} M samples ({duration / 60:.0f} min at {fs:.0f} Hz): "
          f"fit {t_fit:.2f} s (median of {len(times)}: "
          f"{', '.join(f'{t:.2f}' for t in times)} s), preprocessing {t_pre:.2f} s")
    worst = max(abs(fit.compare(model)[k]["difference"]) for k in ("m1r1", "m2r2", "I1", "I2"))
    print(f"RMSE {fit.rmse[0]:.4f}, {fit.rmse[1]:.4f} N m; largest error of m1r1, m2r2, I1, "
          f"I2: {worst:.3%}")


if __name__ == "__main__":
    main()
