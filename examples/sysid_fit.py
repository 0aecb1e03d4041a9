"""A sys-id fit on the community's real recordings (design A.0, six excitation runs).

Loads the recorded trajectories, low-pass filters them and differentiates the velocities,
fits the free inertial and friction parameters by least squares around the M1 model and
plots the measured against the predicted joint torques. Needs the shared data
(``PENDULAB_SHARED_DATA``, default ``../shared/data`` beside the checkout).
"""

import argparse
import os
from pathlib import Path

from pendulab import params, sysid
from pendulab.viz import plot_torque_fit

FAST = os.environ.get("PENDULAB_EXAMPLES_FAST") == "1"  # the smoke run of CI
parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", type=Path, default=Path("out/examples/sysid_fit"))
parser.add_argument("--data", type=Path, default=Path(os.environ.get(
    "PENDULAB_SHARED_DATA", Path(__file__).resolve().parents[2] / "shared" / "data")))
opts = parser.parse_args()
opts.out.mkdir(parents=True, exist_ok=True)

files = sorted((opts.data / "sysid" / "design_A.0").glob("trajectory_*.csv"))
if not files:
    raise SystemExit(f"no recordings under {opts.data}/sysid/design_A.0 (set --data)")
recordings = sysid.load_recordings(files[:2] if FAST else files, torque="measured")
data = sysid.preprocess(recordings, cutoff=6.0)
m1 = params.load("M1")
result = sysid.fit(data, m1)
plot_torque_fit(result, opts.out / "sysid_fit.png", title="design A.0: measured vs fitted")
print(result.summary())
print(f"RMSE of the M1 model on the same data: {sysid.evaluate(data, m1)['rmse']}")
