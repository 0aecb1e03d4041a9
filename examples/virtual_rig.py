"""A virtual-rig run: the real-time loop and safety on the CAN motor emulator.

The same stack that drives the real rig (the 500 Hz loop, the safety checks, the CAN motor
driver over python-can's virtual bus) runs the pendubot's LQR from near the top against the
motor emulator; at 2 s the elbow motor falls silent and the safety stops the run with the
damping brake. The figure shows the recorded angles and torques and the loop's timing.
"""

import argparse
import os
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from pendulab import params
from pendulab.control import LQRController
from pendulab.hardware import Fault, LoopOptions, MotorConfig, SafetyLimits, emulated_rig, run

FAST = os.environ.get("PENDULAB_EXAMPLES_FAST") == "1"  # the smoke run of CI
parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", type=Path, default=Path("out/examples/virtual_rig"))
out = parser.parse_args().out
out.mkdir(parents=True, exist_ok=True)

plant = params.load("design_C.1/model_1.0", robot="pendubot")
motors = (MotorConfig(1, "AK80-6-V2"), MotorConfig(2, "AK80-6-V2"))
t_fault = 1.0 if FAST else 2.0
faults = [Fault("drop", motor_id=2, start=t_fault)]
with emulated_rig(plant, motors, x0=[3.09, 0.05, 0, 0], emulator={"faults": faults}) as (rig, _):
    result = run(rig, LQRController(plant), SafetyLimits.for_params(plant),
                 LoopOptions(rate=500, t_final=2 * t_fault), params=plant, out=out / "run")

rec = result.recording
cols, timing = rec.columns(), rec.timing()
fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 6.5))
axes[0].plot(cols["time"], cols["x"][:, 0] - np.pi, label="q1 - pi")
axes[0].plot(cols["time"], cols["x"][:, 1], label="q2")
axes[0].set_ylabel("rad")
axes[1].plot(cols["time"], cols["u"][:, 0], label="u1 sent")
axes[1].plot(cols["time"], cols["tau_meas"][:, 0], ":", label="u1 measured")
axes[1].set_ylabel("N m")
axes[2].plot(timing["time"], 1e3 * timing["compute"], lw=0.8, label="compute")
axes[2].plot(timing["time"][1:], 1e3 * timing["period"][1:], lw=0.8, label="period")
axes[2].set_ylabel("ms")
axes[2].set_xlabel("time (s)")
for ax in axes:
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
axes[0].set_title(f"virtual rig: the elbow motor falls silent, stopped by "
                  f"{result.stop_reason} at {cols['time'][-1]:.2f} s")
fig.tight_layout()
fig.savefig(out / "virtual_rig.png", dpi=110)
print(f"stop: {result.stop_reason}: {result.message}")
print(f"{rec.n} cycles, median compute {1e3 * np.median(timing['compute']):.3f} ms")
