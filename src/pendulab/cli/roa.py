"""``pendulab roa``: estimate the LQR region of attraction and check it by simulation."""

from __future__ import annotations

import argparse
from typing import Any

from ..errors import OptionError
from ..io import staged, write_json
from ..roa import FORMS, METHODS, SOLVERS, RunSettings, estimate, lqr_closed_loop
from .common import ArgumentTarget, Subparsers, add_model_options, floats, load_models, seed

#: Options of the sos method only: flag, choices, default, help.
_SOS_OPTIONS = (("--solver", SOLVERS, "clarabel", "SDP solver"),
                ("--form", FORMS, "saturation", "SOS program: plain, or split by saturation"),
                ("--multiplier-degree", (2, 4), 2, "degree of the SOS multipliers"))


def add_estimator_options(parser: ArgumentTarget) -> None:
    """Options of the ROA estimators (shared with ``pendulab design``)."""
    parser.add_argument("--method", choices=METHODS, default="najafi",
                        help="ROA estimator (default %(default)s)")
    for flag, choices, default, text in _SOS_OPTIONS:
        parser.add_argument(flag, choices=choices, type=type(default), default=None,
                            help=f"{text} (--method sos; default {default})")
    parser.add_argument("--n-samples", type=int, default=None,
                        help="samples of najafi (default 100000) or simulation (default 2000)")
    parser.add_argument("--n-verify", type=int, default=200,
                        help="boundary runs of the verification (default %(default)s)")
    parser.add_argument("--t-final", type=float, default=5.0,
                        help="length of each closed-loop run in s (default %(default)s)")
    parser.add_argument("--dt", type=float, default=None,
                        help="RK4 step in s (default: 0.01 or smaller for stiff loops)")
    parser.add_argument("--Q", type=floats(4), default=[1.0, 1.0, 1.0, 1.0],
                        help="LQR state weights 'q1 q2 dq1 dq2' (default 1 1 1 1)")
    parser.add_argument("--R", type=float, default=1.0, help="LQR input weight (default 1)")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the sampling (default 0)")


def estimator_options(args: argparse.Namespace) -> dict[str, Any]:
    """Keyword options of :func:`pendulab.roa.estimate` from the parsed arguments."""
    opts: dict[str, Any] = {"n_verify": args.n_verify, "runs": RunSettings(args.t_final, args.dt)}
    if args.n_samples is not None:
        if args.method == "sos":
            raise OptionError("--n-samples does not apply to --method sos")
        opts["n_samples"] = args.n_samples
    for flag, _, default, _ in _SOS_OPTIONS:
        name = flag[2:].replace("-", "_")
        value = getattr(args, name)
        if args.method == "sos":
            opts[name] = default if value is None else value
        elif value is not None:
            raise OptionError(f"{flag} applies to --method sos only")
    return opts


def register(sub: Subparsers) -> None:
    """Add the ``roa`` parser to ``sub``."""
    parser = sub.add_parser(
        "roa", help="estimate the region of attraction of the upright LQR",
        description="Estimate the ROA {(x - x*)^T S (x - x*) <= rho} of the saturated LQR at "
        "the upright, verify it by simulating from its boundary, and write result.json and "
        "slices.png to --out. The sos method needs pydrake (pip install \"pendulab[sos]\").")
    add_model_options(parser, default_params="M1.1")
    add_estimator_options(parser)
    parser.add_argument("--no-plot", action="store_true", help="skip slices.png")
    parser.add_argument("--out", required=True, help="output directory")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``pendulab roa``: estimate, verify, write the files; exit code."""
    plant, design = load_models(args)
    loop = lqr_closed_loop(plant, Q=args.Q, R=args.R, design=design)
    options = estimator_options(args)
    with staged(args.out) as out:
        est = estimate(loop, args.method, seed=args.seed, **options)
        files = {"result": out.final(out.file("result.json"))}
        if not args.no_plot:
            from ..viz.roa import plot_roa_slices

            # the background runs are judged as the estimate's (same length and step)
            plot_roa_slices(loop, [est], runs=options["runs"], seed=args.seed,
                            path=out.file("slices.png"))
            files["slices"] = out.final(out.file("slices.png"))
        else:
            out.discard("slices.png")
        summary = {"command": "roa", "params": args.params, "robot": plant.robot,
                   "controller_params": args.controller_params, "Q": args.Q, "R": args.R,
                   "K": loop.K, "u_max": loop.u_max, "rho": est.rho, "volume": est.volume,
                   "status": est.status, "estimate": est.to_dict(), "files": files}
        write_json(out.file("result.json"), summary)
    print(est.summary())
    print(f"results in {out.path}/")
    return 0
