"""Real-time loop over the virtual CAN bus with the motor emulator (issue: hardware).

Balances the pendubot (design_C.1/model_1.0) with LQR from near the top through the whole
stack (loop, safety, CAN rig, python-can virtual bus, emulator thread) and prints, at 500 Hz
and 1 kHz: the achieved rate, the period jitter |period - 1/rate| (median, p99, max), the
compute time per cycle (read, checks, controller) and the command round trip, the overruns;
then the codec's encode/decode time per frame (medians). The emulator shares the process
(and the GIL) with the loop, and shared machines are noisy: the maxima mostly measure the
machine.

    python benchmarks/rig_loop.py [--seconds 3] [--realtime-priority 50] [--cpu 0]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from pendulab import params as P
from pendulab.control import LQRController
from pendulab.hardware import FIRMWARES, LoopOptions, MotorConfig, SafetyLimits, run
from pendulab.hardware import codec as C
from pendulab.hardware.emulator import emulated_rig


def loop_figures(rate: float, seconds: float, priority: int | None, cpu: int | None) -> dict:
    plant = P.load("design_C.1/model_1.0", robot="pendubot")
    x0 = [np.pi - 0.05, 0.05, 0.0, 0.0]
    options = LoopOptions(rate=rate, t_final=seconds, brake_time=0.1, priority=priority, cpu=cpu)
    limits = SafetyLimits.for_params(plant, watchdog=0.5, max_overruns=10_000)
    with emulated_rig(plant, (MotorConfig(1), MotorConfig(2)), x0=x0,
                      reply_timeout=min(0.003, 0.9 / rate)) as (rig, _):
        result = run(rig, LQRController(plant), limits, options, params=plant)
    stats = dict(result.stats)
    stats["stop_reason"] = result.stop_reason
    stats["missed"] = result.metadata["rig"]["counts"]["missed"]
    stats["realtime"] = result.metadata["realtime"]
    return stats


def per_call(fn, n: int = 20_000, batches: int = 7) -> float:
    """Median time of one call of ``fn()`` (s) over ``batches`` batches of ``n`` calls."""
    times = []
    for _ in range(batches):
        start = time.perf_counter()
        for _ in range(n):
            fn()
        times.append((time.perf_counter() - start) / n)
    return statistics.median(times)


def codec_figures() -> dict[str, float]:
    fw = FIRMWARES["AK80-6-V2"]
    command = C.encode_command(fw, 1.2, -3.4, 20.0, 1.0, 0.7)
    reply = C.encode_reply(fw, 1, 1.2, -3.4, 0.7)
    return {
        "encode command": per_call(lambda: C.encode_command(fw, 1.2, -3.4, 20.0, 1.0, 0.7)),
        "decode command": per_call(lambda: C.decode_command(fw, command)),
        "encode reply": per_call(lambda: C.encode_reply(fw, 1, 1.2, -3.4, 0.7)),
        "decode reply": per_call(lambda: C.decode_reply(fw, reply)),
    }


def _us(value) -> str:
    return "   n/a" if value is None else f"{value * 1e6:8.1f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0, help="run length per rate (s)")
    parser.add_argument("--realtime-priority", type=int, default=None)
    parser.add_argument("--cpu", type=int, default=None)
    args = parser.parse_args()
    print(f"real-time loop, LQR balance through the emulator, {args.seconds:g} s per rate "
          "(times in us)")
    print(f"{'rate':>6} {'achieved':>9} | {'jitter med':>10} {'p99':>8} {'max':>8} | "
          f"{'compute med':>11} {'p99':>8} {'max':>8} | {'roundtrip med':>13} {'p99':>8} | "
          f"{'overruns':>8} {'missed':>8} stop")
    for rate in (500.0, 1000.0):
        s = loop_figures(rate, args.seconds, args.realtime_priority, args.cpu)
        j, c, r = s["jitter"], s["compute"], s["roundtrip"]
        print(f"{rate:6.0f} {s['achieved_rate']:9.1f} | {_us(j['median']):>10} "
              f"{_us(j['p99'])} {_us(j['max'])} | {_us(c['median']):>11} {_us(c['p99'])} "
              f"{_us(c['max'])} | {_us(r['median']):>13} {_us(r['p99'])} | "
              f"{s['overruns']:8d} {sum(s['missed']):8d} {s['stop_reason']}")
    print(f"  real time: {s['realtime']}")
    print("codec per frame (median, us):")
    for name, seconds in codec_figures().items():
        print(f"  {name:<15} {seconds * 1e6:6.2f}")


if __name__ == "__main__":
    main()
