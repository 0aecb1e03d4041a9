"""``pendulab simulate``: one closed-loop simulation with plots and a result file."""

from __future__ import annotations

import argparse

import numpy as np

from ..control.registry import controller_record
from ..dynamics.angles import UPRIGHT, state_error
from ..io import staged
from ..sim import DEFAULT_EPS, simulate
from .common import (
    Subparsers,
    add_controller_options,
    add_effect_options,
    add_friction_options,
    add_model_options,
    compensation_from_args,
    controller_options,
    effects_from_args,
    filter_from_args,
    floats,
    load_models,
    write_run_outputs,
)


def register(sub: Subparsers) -> None:
    """Add the ``simulate`` parser to ``sub``."""
    parser = sub.add_parser("simulate", help="simulate a controller on the double pendulum",
                            description="Simulate one closed-loop run and write trajectory.csv, "
                            "timeseries.png, animation.gif and result.json to --out.")
    add_model_options(parser, default_params="M2.1")
    add_controller_options(parser)
    parser.add_argument("--x0", type=floats(4), default=None,
                        help="initial state 'q1 q2 dq1 dq2' (default the controller's start: "
                        "near the top for lqr, pd, damping, zero)")
    parser.add_argument("--t-final", type=float, default=5.0, help="run length (s)")
    parser.add_argument("--dt", type=float, default=0.001, help="integration step (s)")
    parser.add_argument("--control-dt", type=float, default=None, help="control period (s)")
    parser.add_argument("--integrator", choices=["rk4", "euler", "midpoint"], default="rk4")
    add_effect_options(parser)
    add_friction_options(parser)
    parser.add_argument("--no-animation", action="store_true", help="skip animation.gif")
    parser.add_argument("--out", required=True, help="output directory")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``pendulab simulate``: the run, its files and a one-line summary; exit code."""
    plant, model = load_models(args)
    record = controller_record(args.controller)
    design, comp = compensation_from_args(args, model, record)
    options = controller_options(args.controller_options)
    added = record.compensated_options(comp.enabled, options)  # the user's win
    controller = record.build(design, **(added | options))
    x0 = list(record.x0) if args.x0 is None else args.x0
    effects = effects_from_args(args)
    filt, filter_options = filter_from_args(args, args.control_dt or args.dt, design)
    with staged(args.out) as out:
        result = simulate(plant, controller, x0, args.t_final, args.dt,
                          integrator=args.integrator, control_dt=args.control_dt,
                          effects=effects, filter=filt, seed=args.seed, friction_comp=comp)
        err = state_error(result.final_state, UPRIGHT)
        summary = {
            "command": "simulate", "params": args.params, "robot": plant.robot,
            "controller": args.controller, "controller_options": options, "x0": x0,
            "t_final": args.t_final, "dt": args.dt, "integrator": args.integrator,
            "seed": args.seed, "effects": effects.to_dict(), "filter": args.filter,
            "filter_options": filter_options,
            "designed_on": design.name, "friction_comp": comp.to_dict(),
            "compensated_options": added,
            "final_state": result.final_state, "final_error": err, "eps": DEFAULT_EPS,
            "success": result.success(DEFAULT_EPS, "final"),
            "reached_goal": result.reached(), "time_in_goal_from": result.stays_from(),
            "wall_time": result.meta["wall_time"], "compiled": result.meta["compiled"],
        }
        summary = write_run_outputs(out, plant, result, summary,
                                    animation=not args.no_animation,
                                    title=f"{args.controller} on {args.params} ({plant.robot})")
    status = "success" if summary["success"] else "not at the goal"
    print(f"{status}: final error {np.round(err, 4).tolist()} after {args.t_final:g} s "
          f"(simulated in {summary['wall_time']:.3f} s); results in {out.path}/")
    return 0
