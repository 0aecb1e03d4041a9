"""The swing-up: iLQR nominal, TVLQR tracking, LQR at the top, and its animation.

The main job (`pendulab swingup`) from Python: the acrobot's nominal swing-up (computed once
by iLQR, then cached), the TVLQR that tracks it and hands over to LQR near the upright, a
10 s simulation, the leaderboard's criteria and scores, the time series against the nominal
and the animation (both links, the torque arc, the nominal's grey ghost, the tip's trail).
"""

import argparse
import os
from pathlib import Path

from pendulab import params
from pendulab.benchmark import performance_criteria, score_v2
from pendulab.control import controller_record
from pendulab.control.swingup import nominal_trajectory
from pendulab.sim import simulate
from pendulab.viz import animate, plot_result

FAST = os.environ.get("PENDULAB_EXAMPLES_FAST") == "1"  # the smoke run of CI
parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", type=Path, default=Path("out/examples/swingup"))
out = parser.parse_args().out
out.mkdir(parents=True, exist_ok=True)

plant = params.load("M2.1", robot="acrobot", torque_limit=6.0)
record = controller_record("tvlqr")
nominal = nominal_trajectory(plant)
controller = record.build(plant, trajectory=nominal)
run = simulate(plant, controller, record.x0, 10.0, record.dt)
crit = performance_criteria(run.t, run.x, run.u, plant.l1, plant.l2, 10.0)
plot_result(run, out / "swingup.png", title="TVLQR swing-up, acrobot on M2.1",
            x_des=nominal.X, t_des=nominal.t, u_des=nominal.U)
animate(plant, run.t, run.x, out / "swingup.gif", u=run.u, x_des=nominal.X, t_des=nominal.t,
        max_seconds=2.0 if FAST else None, title="TVLQR swing-up")
print(f"swing-up time {crit.swingup_time:.2f} s, energy {crit.energy:.1f} J, "
      f"v2 score {score_v2(crit):.3f}")
