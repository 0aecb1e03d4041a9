"""Compute time of one control step of leaderboard controllers, as the rig's loop calls them.

Builds each controller for the simulation v2 task (design_C.1/model_1.1, 6 N m), runs the
board's 10 s swing-up once (compiled) for its states, then calls the controller from Python,
``controller(t, x)`` at each of the run's 5000 steps in order (the hardware loop's call,
after ``reset()``), several passes; prints the median and p99 of the per-call time against
the rig's budget at 500 Hz (median < 0.5 ms, p99 < 1 ms), the share of calls over 1 ms, and
the run's sim-v2 score, swing-up time and max torque. ``--board v3`` replays the v3 run of
seed 0 instead (60 s, 15 resets: the calls jump in time at each reset, as the rig's loop would
resume) and prints its score.
``--clock cpu`` times each call by the thread's CPU time instead of the wall clock: on a
loaded machine a call that the scheduler preempts takes milliseconds of wall time, more
often the longer the call.

    python benchmarks/controller_step.py [--controllers fast-tvlqr tvlqr-community]
        [--robots acrobot pendubot] [--passes 5] [--board v2|v3] [--clock wall|cpu]
"""

from __future__ import annotations

import argparse
import time

import _common  # noqa: F401  (pins BLAS threads)
import numpy as np

from pendulab.benchmark.performance import run_performance, run_v3, task_controller


def step_times(ctrl, t: np.ndarray, x: np.ndarray, passes: int,
               clock=time.perf_counter) -> np.ndarray:
    """Per-call times (s) of ``ctrl(t_k, x_k)`` over ``passes`` passes of the run."""
    times = []
    for _ in range(passes):
        ctrl.reset()
        for tk, xk in zip(t, x):
            start = clock()
            ctrl(tk, xk)
            times.append(clock() - start)
    return np.array(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controllers", nargs="+", default=["fast-tvlqr", "tvlqr-community"])
    parser.add_argument("--robots", nargs="+", default=["acrobot", "pendubot"])
    parser.add_argument("--passes", type=int, default=5)
    parser.add_argument("--board", choices=("v2", "v3"), default="v2")
    parser.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                        help="wall: perf_counter; cpu: the thread's CPU time (leaves out the "
                        "time the shared machine's scheduler takes the process off the CPU)")
    args = parser.parse_args()
    clock = time.perf_counter if args.clock == "wall" else time.thread_time
    print(f"{'controller':<24} {'robot':<9} {args.board:>6} {'t_up s':>7} {'max u':>6} "
          f"{'median ms':>10} {'p99 ms':>8} {'max ms':>8} {'> 1 ms':>7}")
    for name in args.controllers:
        for robot in args.robots:
            ctrl = task_controller(name, robot, protocol=args.board)
            out = (run_v3(ctrl, robot, seed=0) if args.board == "v3"
                   else run_performance(ctrl, robot, "v2", seed=0))
            run, crit = out["result"], out["criteria"]
            step_times(ctrl, run.t[:200], run.x_meas[:200], 1)  # warm-up (compiles)
            ms = step_times(ctrl, run.t, run.x_meas, args.passes, clock) * 1e3
            t_up = crit["swingup_time"]
            print(f"{name:<24} {robot:<9} {out['score']:6.3f} "
                  f"{(t_up if t_up is not None else float('nan')):7.3f} "
                  f"{crit['max_torque']:6.2f} {np.median(ms):10.4f} "
                  f"{np.percentile(ms, 99):8.4f} {ms.max():8.3f} {np.mean(ms > 1.0):7.2%}")


if __name__ == "__main__":
    main()
