"""Env-steps per second of the compiled vector environment against Gymnasium's SyncVectorEnv.

For 1, 64 and 1024 copies of the pendubot swing-up (dt = 2 ms, random actions drawn before
timing): median env-steps/s (copies x vector steps / wall time; in brackets by the
process's CPU time, all its threads, which on a shared machine says what the code costs) of
``DoublePendulumVectorEnv`` (serial kernel below 256 copies, numba threads from 256 on:
``num_threads`` is numba's count, which ``--threads`` sets; the row ``1024 serial`` is the
serial kernel on 1024 copies) and of ``SyncVectorEnv`` over the plain ``DoublePendulumEnv``,
and their ratio; then the time of one ``rgb_array`` frame. The load average printed first
says how shared the cores were (wall time with threads needs free cores).

    python benchmarks/gym_vector.py [--repeats 5] [--threads 2]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import _common  # noqa: F401  (pins BLAS threads)
import numba
import numpy as np
from _common import median_time
from gymnasium.vector import AutoresetMode, SyncVectorEnv

from pendulab.gym import DoublePendulumEnv, DoublePendulumVectorEnv


def rate(env, n: int, steps: int, repeats: int) -> tuple[float, float]:
    """Median env-steps/s by wall time and by this process's CPU time."""
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-6, 6, (steps, n, 1)).astype(np.float32)

    def run() -> None:
        for a in actions:
            env.step(a)

    t, _ = median_time(run, repeats=repeats)
    cpu = []
    for _ in range(repeats):
        start = time.process_time()
        run()
        cpu.append(time.process_time() - start)
    return n * steps / t, n * steps / statistics.median(cpu)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--threads", type=int, default=numba.config.NUMBA_NUM_THREADS)
    args = parser.parse_args()
    numba.set_num_threads(args.threads)
    print(f"numba threads: {numba.get_num_threads()}; medians of {args.repeats} repeats")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; env-steps/s by "
          "wall time (by CPU time of this process, all its threads)")
    print(f"{'copies':>11} {'vector':>22} {'SyncVectorEnv':>22} {'ratio (wall)':>12}")
    n_max = 10**6  # parallel_from above any batch here: the serial kernel
    for n, label, parallel_from in ((1, "1", 256), (64, "64", 256), (1024, "1024", 256),
                                    (1024, "1024 serial", n_max)):
        vec = DoublePendulumVectorEnv(n, "pendubot", parallel_from=parallel_from)
        sync = SyncVectorEnv([lambda: DoublePendulumEnv("pendubot") for _ in range(n)],
                             autoreset_mode=AutoresetMode.NEXT_STEP)
        steps = max(20, 200_000 // n)
        v, vc = rate(vec, n, steps, args.repeats)
        s, sc = rate(sync, n, max(3, 3000 // n), args.repeats)
        print(f"{label:>11} {v:>10,.0f} ({vc:>9,.0f}) {s:>10,.0f} ({sc:>9,.0f}) {v / s:>11.0f}x")
    env = DoublePendulumEnv("pendubot", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    wall, cpu = [], []
    for _ in range(args.repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        for _ in range(20):
            env.step(np.ones(1))
            env.render()
        wall.append((time.perf_counter() - start) / 20)
        cpu.append((time.process_time() - start_cpu) / 20)
    print(f"rgb_array frame {frame.shape} (with a step): {statistics.median(wall) * 1e3:.1f} "
          f"ms median ({statistics.median(cpu) * 1e3:.1f} ms CPU)")

if __name__ == "__main__":
    main()
