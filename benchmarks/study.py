"""Wall time of robustness benchmarks (issue: benchmark).

Default: the paper benchmark of TVLQR on the pendubot, M1 (882 simulations) with 1 and
2 workers (target < 20 s with 2 workers), plus one benchmark of every other controller on
the same robot and model. ``--full`` runs the whole 20-benchmark study with 2 workers
(target < 1 hour) and prints its table. Nominal trajectories are computed before timing.
Both start with a machine reference (ns per compiled RK4 step): wall times differ
severalfold between machines.

    python benchmarks/study.py [--full] [--workers 2] [--out /tmp/pendulab-study]
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import _common  # noqa: F401  (pins BLAS threads)
from ilqr_kernels import rk4_step_ns

from pendulab.benchmark import run_benchmark, success_table, table_markdown
from pendulab.benchmark.study import prepare_nominals, run_study, study_specs
from pendulab.parallel import executor_scope


def time_benchmark(spec, workers: int) -> tuple[float, object]:
    out = Path(tempfile.mkdtemp(prefix="pendulab-bench-"))
    try:
        with executor_scope(workers) as ex:
            start = time.perf_counter()
            res = run_benchmark(spec, out, ex, progress=False)
            return time.perf_counter() - start, res
    finally:
        shutil.rmtree(out, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--full", action="store_true", help="run the full 20-benchmark study")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=None, help="study output folder (with --full)")
    args = ap.parse_args()
    print(f"machine reference: {rk4_step_ns():.0f} ns per compiled RK4 step (acrobot M1, "
          "as in ilqr_kernels.py; wall times scale with it across machines)")
    specs = study_specs()
    prepare_nominals(specs)
    if args.full:
        out = Path(args.out or tempfile.mkdtemp(prefix="pendulab-study-"))
        with executor_scope(args.workers) as ex:
            start = time.perf_counter()
            results = run_study(out, ex, specs=specs, progress=True, figures=False)
            wall = time.perf_counter() - start
        print(table_markdown(*success_table(results)))
        print(f"{'benchmark':<34}{'wall [s]':>10}{'sessions':>10}{'task time [s]':>15}")
        for r in results:
            name = f"{r.info['controller']} {r.info['robot']} {r.info['model']}"
            print(f"{name:<34}{r.info['wall_time_total']:>10.1f}{r.info['sessions']:>10}"
                  f"{r.info['task_time']:>15.1f}")
        total = sum(r.info["wall_time_total"] for r in results)
        print(f"full study (20 benchmarks, {sum(r.protocol.n_runs for r in results)} "
              f"simulations), {args.workers} workers: {total / 60:.1f} min over all sessions "
              f"({wall / 60:.1f} min in this one); target < 60 min")
        return
    tvlqr = next(s for s in specs if s.controller.name == "tvlqr" and s.robot == "pendubot"
                 and s.model == "M1")
    for workers in (1, 2):
        wall, res = time_benchmark(tvlqr, workers)
        print(f"TVLQR pendubot M1 (882 sims), {workers} worker(s): {wall:.1f} s"
              + ("; target < 20 s" if workers == 2 else ""))
    for spec in specs:
        if spec.robot == "pendubot" and spec.model == "M1" and spec.controller.name != "tvlqr":
            wall, res = time_benchmark(spec, args.workers)
            print(f"{spec.controller.name} pendubot M1 (882 sims), {args.workers} workers: "
                  f"{wall:.1f} s")


if __name__ == "__main__":
    main()
