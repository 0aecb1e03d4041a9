"""ROA estimation speed (issue 4): wall time per estimate and per heat-map cell.

1. For the saturated LQR (Q = I, R = 1) of M1.1 as acrobot and as pendubot: the median wall
   time of one estimate per method and SDP solver (Najafi 100k samples, simulation 2000
   runs, SOS saturation-aware with Clarabel, CSDP, SCS), split into estimation and the
   200-run verification, with rho, volume and the verification outcome.
2. The design heat map (Najafi, SPEC 7 model) on a small grid with 1 and 2 workers: total
   wall time and time per grid cell.

    python benchmarks/roa.py [--quick] [--grid 12] [--sos-grid 0]
"""

from __future__ import annotations

import argparse
import importlib.util
import os

from _common import median_time

from pendulab.design import DesignStudy, length_grid, volume_map
from pendulab.params import load
from pendulab.roa import lqr_closed_loop, najafi, simulation

METHODS = [("najafi", {}), ("simulation", {})] + [
    ("sos", {"solver": s}) for s in ("clarabel", "csdp", "scs")]


def _estimator(method: str):
    if method == "sos":
        from pendulab.roa.sos import sos

        return sos
    return {"najafi": najafi, "simulation": simulation}[method]


def per_estimate(quick: bool) -> None:
    has_drake = importlib.util.find_spec("pydrake") is not None
    print("wall time per estimate (median; estimate + verification of 200 boundary runs)")
    for robot in ("acrobot", "pendubot"):
        loop = lqr_closed_loop(load("M1.1", robot=robot))
        for method, opts in METHODS:
            if method == "sos" and not has_drake:
                print(f"  {robot:9s} sos: pydrake missing, skipped")
                continue
            slow = method == "sos" and opts["solver"] == "scs"
            repeats = 1 if (slow or quick) else 3
            found = []

            def run(loop=loop, method=method, opts=opts, found=found):
                found.append(_estimator(method)(loop, seed=0, **opts))

            t, _ = median_time(run, repeats=repeats, warmup=0 if slow else 1)
            est = found[-1]
            name = method + (f"/{opts['solver']}" if opts else "")
            extra = (f", {len(est.info['bisection'])} SDPs" if method == "sos" else "")
            print(f"  M1.1 {robot:9s} {name:14s} {t:7.3f} s (estimate "
                  f"{est.timings['estimate']:.3f} s, verification "
                  f"{est.timings['verification']:.3f} s{extra}): rho = {est.rho:.5g}, "
                  f"volume = {est.volume:.4g}, {est.verification.n_converged}/"
                  f"{est.verification.n_samples} converge")


def heat_map(grid: int, method: str, options: dict) -> None:
    lengths = length_grid(grid)
    cells = grid * grid
    print(f"heat map {grid}x{grid} ({method}, acrobot), {os.cpu_count()} CPUs")
    study = DesignStudy("acrobot", method, options=options)
    for workers in (1, 2):
        dmap = volume_map(study, lengths, lengths, workers=workers, progress=False)
        print(f"  {workers} worker(s): {dmap.wall_time:7.2f} s total, "
              f"{dmap.wall_time / cells * 1e3:7.1f} ms per cell "
              f"(mean in-worker cell time {dmap.seconds.mean() * 1e3:.1f} ms)")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="one repeat per estimate")
    ap.add_argument("--grid", type=int, default=12, help="Najafi heat-map grid (default 12)")
    ap.add_argument("--sos-grid", type=int, default=0, help="SOS heat-map grid (default off)")
    args = ap.parse_args()
    per_estimate(args.quick)
    heat_map(args.grid, "najafi", {})
    if args.sos_grid:
        heat_map(args.sos_grid, "sos", {"solver": "clarabel"})


if __name__ == "__main__":
    main()
