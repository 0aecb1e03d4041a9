"""``pendulab swingup``: the main job, a complete simulated swing-up and balance."""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from ..benchmark.scores import performance_criteria, score_v1, score_v2
from ..control.registry import controller_record
from ..control.swingup import nominal_path, nominal_trajectory
from ..dynamics.angles import UPRIGHT, state_error
from ..errors import OptionError
from ..io import staged
from ..params import ModelParams
from ..sim import DEFAULT_EPS, MAX_PLANT_DT, plant_step, simulate, whole_steps
from ..trajopt import Trajectory
from .common import (
    Subparsers,
    add_controller_options,
    add_effect_options,
    add_friction_options,
    compensation_from_args,
    controller_options,
    effects_from_args,
    filter_from_args,
    load_models,
    write_run_outputs,
)
from .first_run import compile_notice

#: Default run length (s); a controller whose paper timing is longer runs that long.
DEFAULT_T_FINAL = 10.0


def register(sub: Subparsers) -> None:
    """Add the ``swingup`` parser to ``sub``."""
    parser = sub.add_parser(
        "swingup", help="simulated swing-up and balance (the main job)",
        description="Optimise the swing-up (iLQR, cached), stabilise it, hand over to LQR at "
        "the upright, simulate, and write trajectory.csv, timeseries.png, animation.gif and "
        "result.json (success, swing-up time, leaderboard criteria, v1/v2 scores, timing).")
    parser.add_argument("--robot", choices=["acrobot", "pendubot"], default="acrobot")
    parser.add_argument("--params", default="M2.1",
                        help="plant parameter set or YAML (default %(default)s: M2, ideal motors)")
    parser.add_argument("--controller-params", default=None,
                        help="the controllers' model (default: the plant)")
    add_controller_options(parser, default="tvlqr")
    parser.add_argument("--torque-limit", type=float, default=6.0,
                        help="active joint limit in the simulation (N m)")
    parser.add_argument("--t-final", type=float, default=None,
                        help=f"run length (s); default {DEFAULT_T_FINAL:g}, or the "
                        "controller's paper run length if longer (pfl: 20)")
    parser.add_argument("--dt", type=float, default=None,
                        help="control step (s); default the controller's (0.002, MPCs "
                        f"0.005); the plant is integrated in whole sub-steps of at most "
                        f"{MAX_PLANT_DT:g} s, the torque held over the control step")
    add_effect_options(parser)
    add_friction_options(parser)
    parser.add_argument("--no-animation", action="store_true")
    parser.add_argument("--out", default="out/swingup")
    parser.set_defaults(func=run)


def default_design() -> ModelParams:
    """The design model of ``pendulab swingup`` with its default options (the nominal's)."""
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers())
    args = parser.parse_args(["swingup"])
    _, model = load_models(args)
    design, _ = compensation_from_args(args, model, controller_record(args.controller))
    return design


def _kernels(fresh: bool) -> list[Any]:
    """The cached numba kernels the main job compiles on a first run (for the notice).

    The closed loop's, and the linearisation's when the nominal is not in the cache yet
    (the iLQR solve needs it, and so does TVLQR's design of a nominal read from the
    package's copy; with the nominal cached, the design is too, unless the code changed,
    and then the loop's kernels are not cached either).
    """
    from ..sim.pipeline import actuate_and_advance
    from ..trajopt import _kernels as kn

    return [actuate_and_advance, kn.linearize] if fresh else [actuate_and_advance]


def run(args: argparse.Namespace) -> int:
    """Run ``pendulab swingup``: the run, its files and a one-line summary; exit code."""
    plant, model = load_models(args)
    record = controller_record(args.controller)
    design, comp = compensation_from_args(args, model, record)
    t_final = (max(DEFAULT_T_FINAL, record.timing.t_final) if args.t_final is None
               else args.t_final)
    options = controller_options(args.controller_options)
    record.check_options(options)  # before the nominal's iLQR, not after
    given_options = options
    added = record.compensated_options(comp.enabled, options)  # the user's win
    options = added | options
    x0 = record.x0
    dt = record.dt if args.dt is None else args.dt
    for name, value in (("--dt", dt), ("--t-final", t_final)):
        if not (np.isfinite(value) and value > 0):  # before the nominal's iLQR, not after
            raise OptionError(f"{name} must be a positive number of seconds, got {value}")
    whole_steps(t_final, dt, "--t-final")  # in the control steps, not the plant's
    plant_dt = plant_step(dt)
    filt, filter_options = filter_from_args(args, dt, design)
    effects = effects_from_args(args)
    with staged(args.out) as out:
        fresh = (record.nominal and options.get("trajectory") is None
                 and not nominal_path(design).is_file())
        with compile_notice("swingup", _kernels(fresh)) as cold:
            start = time.perf_counter()
            nominal = None
            if record.nominal:  # computed here (timed, and plotted) unless given as a CSV path
                given = options.get("trajectory")
                nominal = (nominal_trajectory(design) if given is None
                           else Trajectory.from_csv(given))
                options = options | {"trajectory": nominal}
            controller = record.build(design, **options)
            build_time = time.perf_counter() - start
            result = simulate(plant, controller, x0, t_final, plant_dt, control_dt=dt,
                              effects=effects, filter=filt, seed=args.seed,
                              friction_comp=comp)

        crit = performance_criteria(result.t, result.x, result.u, plant.l1, plant.l2,
                                    t_final)
        err = state_error(result.final_state, UPRIGHT)
        balanced_from = result.stays_from(DEFAULT_EPS)
        summary = {
            "command": "swingup", "robot": plant.robot, "params": args.params,
            "controller": args.controller, "controller_options": given_options, "x0": x0,
            "t_final": t_final, "dt": dt, "plant_dt": plant_dt,
            "seed": args.seed, "effects": effects.to_dict(), "filter": args.filter,
            "filter_options": filter_options,
            "designed_on": design.name, "friction_comp": comp.to_dict(),
            "compensated_options": added,
            "success": result.success(DEFAULT_EPS, "final"),
            "swingup_time": crit.swingup_time, "balanced_from": balanced_from,
            "final_state": result.final_state, "final_error": err, "eps": DEFAULT_EPS,
            "criteria": crit.to_dict(), "score_v1": score_v1(crit), "score_v2": score_v2(crit),
            "timing": {"controller_build_s": build_time,
                       "simulation_s": result.meta["wall_time"],
                       "compiled_loop": result.meta["compiled"], "cold_cache": cold},
        }
        x_des = t_des = u_des = None
        if nominal is not None:
            t_des, x_des, u_des = nominal.t, nominal.X, nominal.U
        summary = write_run_outputs(
            out, plant, result, summary, animation=not args.no_animation,
            title=f"{args.controller} swing-up, {args.robot} on {args.params}",
            x_des=x_des, t_des=t_des, u_des=u_des)
    if summary["success"]:
        print(f"success: swung up at {crit.swingup_time:.2f} s, balanced (within "
              f"{DEFAULT_EPS.tolist()}) from {balanced_from:.2f} s; v2 score "
              f"{summary['score_v2']:.3f}; results in {out.path}/")
    else:
        print(f"no success: final error {np.round(err, 3).tolist()}; results in {out.path}/")
    return 0
