"""``pendulab design``: ROA volume over link lengths (heat map) and the CMA-ES optimum."""

from __future__ import annotations

import argparse
from dataclasses import asdict
from typing import Any

from ..design import DesignStudy, length_grid, optimize, volume_map
from ..errors import OptionError
from ..io import staged, write_json
from .common import Subparsers
from .roa import add_estimator_options, estimator_options


def register(sub: Subparsers) -> None:
    """Add the ``design`` parser to ``sub``."""
    parser = sub.add_parser(
        "design", help="link lengths that maximise the LQR region of attraction",
        description="For the design model of SPEC 7 (m = 0.6 kg point masses, Q = I, R = 1, "
        "6 N m): the ROA volume over a grid of (l1, l2) in --range and the CMA-ES optimum in "
        "--box, per robot. Writes result.json, map_<robot>.json, optimum_<robot>.json and "
        "volume_map.png to --out.")
    parser.add_argument("--robot", nargs="+", choices=["acrobot", "pendubot"],
                        default=["acrobot", "pendubot"], help="robots (default both)")
    parser.add_argument("--grid", type=int, default=50,
                        help="grid points per length (default %(default)s; 0 skips the map)")
    parser.add_argument("--range", type=float, nargs=2, default=[0.1, 0.4],
                        metavar=("LOW", "HIGH"), help="heat-map lengths in m (default 0.1 0.4)")
    parser.add_argument("--box", type=float, nargs=2, default=[0.2, 0.3], metavar=("LOW", "HIGH"),
                        help="CMA-ES search box in m (default 0.2 0.3)")
    parser.add_argument("--max-evals", type=int, default=120,
                        help="CMA-ES evaluations (default %(default)s; 0 skips it)")
    add_estimator_options(parser)
    parser.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bars")
    parser.add_argument("--out", required=True, help="output directory")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``pendulab design``: maps and optima per robot, their files; exit code."""
    opts = estimator_options(args)
    runs = opts.pop("runs")
    summary: dict[str, Any] = {
        "command": "design", "method": args.method, "options": dict(opts, runs=asdict(runs)),
        "Q": args.Q, "R": args.R, "seed": args.seed, "grid": args.grid, "range": args.range,
        "box": args.box, "workers": args.workers, "robots": {}}
    with staged(args.out) as out:
        maps, optima = [], []
        for robot in args.robot:
            study = DesignStudy(robot, args.method, Q=tuple(args.Q), R=args.R, seed=args.seed,
                                options=dict(opts, runs=runs))
            entry: dict[str, Any] = {}
            if args.grid != 0:
                grid = length_grid(args.grid, *args.range)
                dmap = volume_map(study, grid, grid, args.workers, not args.no_progress)
                dmap.to_json(out.file(f"map_{robot}.json"))
                maps.append(dmap)
                try:
                    l1, l2, vol = dmap.best()
                    entry["grid_best"] = {"l1": l1, "l2": l2, "volume": vol}
                except OptionError as exc:  # keep going: the map and the optimisation count
                    entry["grid_best"] = None
                    print(f"{robot}: {exc}")
                entry["map_wall_time"] = dmap.wall_time
            if args.max_evals != 0:
                opt = optimize(study, tuple(args.box), max_evals=args.max_evals,
                               seed=args.seed, workers=args.workers,
                               progress=not args.no_progress)
                opt.to_json(out.file(f"optimum_{robot}.json"))
                optima.append(opt)
                entry["optimum"] = dict(opt.to_dict()["best"], evaluations=opt.evaluations,
                                        wall_time=opt.wall_time)
                b = opt.best
                print(f"{robot}: optimum l1 = {b.l1:.4f} m, l2 = {b.l2:.4f} m, ROA volume "
                      f"{b.volume:.4g} ({args.method}, {b.status}, {opt.evaluations} "
                      "evaluations)")
            summary["robots"][robot] = entry
        if maps:
            from ..viz.roa import plot_volume_map

            plot_volume_map(maps, optima if len(optima) == len(maps) else None,
                            path=out.file("volume_map.png"))
        else:
            out.discard("volume_map.png")
        out.discard(*(f"{kind}_{robot}.json" for kind in ("map", "optimum")
                      for robot in ("acrobot", "pendubot")))
        write_json(out.file("result.json"), summary)
    print(f"results in {out.path}/")
    return 0
