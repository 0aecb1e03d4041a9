"""``pendulab tune``: CMA-ES tuning of a controller's parameters on a simulation loss."""

from __future__ import annotations

import argparse
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

from ..control.combinators import load_preset
from ..control.registry import controller_record
from ..control.swingup import TRAJOPT_TORQUE_LIMIT as PFL_TORQUE_LIMIT
from ..errors import OptionError
from ..io import staged, write_json
from ..tune import LOSSES, SPACES, SimulationLoss, tune_controller
from ..tune.leaderboard import OBJECTIVES, TUNE_START, ScoreLoss, tune_fast_tvlqr, tune_start
from .common import Subparsers, add_model_options, floats, load_models, seed

if TYPE_CHECKING:
    from ..params import ModelParams
    from ..tune import TuneResult

#: The objectives of the controllers tuned on a leaderboard's score.
_OBJECTIVE_OF = {"fast-tvlqr": tuple(OBJECTIVES), "library-rti": ("v3",)}
#: Per family: the loss, and where the tuning task differs from the controller's record
#: (start state, run length in s; the step is the record's).
_DEFAULTS: dict[str, dict[str, Any]] = {
    "pfl": {"loss": "swingup"},
    "lqr": {"x0": (np.pi - 0.2, 0.2, 0.0, 0.0), "t_final": 5.0, "loss": "final"},
}


def register(sub: Subparsers) -> None:
    """Add the ``tune`` parser to ``sub``."""
    parser = sub.add_parser(
        "tune", help="tune controller parameters with CMA-ES on a simulation loss",
        description="CMA-ES (log10 parameter space) over PFL gains and LQR cut (pfl) or LQR "
        "weights (lqr); writes result.json and tuned.yml to --out.")
    parser.add_argument("--controller", choices=sorted(SPACES) + sorted(_OBJECTIVE_OF),
                        default="pfl",
                        help="pfl, lqr: on --loss; fast-tvlqr: its iLQR weights and horizon on "
                        "--objective sim-v2 or robustness-v2; library-rti: its lookup and "
                        "catch settings on --objective v3 (default %(default)s)")
    parser.add_argument("--objective", choices=sorted(OBJECTIVES) + ["v3"], default=None,
                        help="a leaderboard's score as the loss (fast-tvlqr: sim-v2, "
                        "robustness-v2; library-rti: v3; on the board's own plant and run, "
                        "--params and --variant do not apply; robustness-v2 also tunes the "
                        "LQR's and the TVLQR's input weights and the LQR's velocity weights, "
                        "from the shipped fast-tvlqr entry)")
    parser.add_argument("--seeds", type=seed, nargs="+", default=None,
                        help="--objective v3: the v3 runs' seeds, the loss is minus their mean "
                        "score (default 1 2 3)")
    parser.add_argument("--keep-nominal", action="store_true",
                        help="--objective robustness-v2: keep the fast-tvlqr entry's swing-up "
                        "and tune the LQR, TVLQR and estimator alone")
    parser.add_argument("--predictor", type=float, default=None, metavar="SECONDS",
                        help="--objective robustness-v2: the start's delay predictor (the "
                        "largest delay identified online, s; kept, not searched; default "
                        "none, as the shipped robust-tvlqr weights were tuned)")
    parser.add_argument("--floor", type=float, default=None,
                        help="--objective robustness-v2: penalise entries whose sim-v2 score "
                        "falls below this")
    parser.add_argument("--held-back", type=seed, nargs="+", default=None,
                        help="seeds the tuned entry is scored on afterwards, against overfitting "
                        "(--objective; default 1 2 3 4 5, for v3 0 4 5)")
    add_model_options(parser, default_params="M1",
                      torque_limit_default=f"{PFL_TORQUE_LIMIT:g} for pfl, else the set's")
    parser.add_argument("--variant", type=int, choices=[0, 1, 2], default=1,
                        help="parameter variant of the plant and --controller-params (1: ideal, "
                        "Ir = b = cf = 0; default %(default)s)")
    parser.add_argument("--loss", choices=LOSSES, default=None,
                        help="run score (default: swingup for pfl, final for lqr)")
    parser.add_argument("--x0", type=floats(4), default=None, help="initial state 'q1 q2 dq1 dq2'")
    parser.add_argument("--t-final", type=float, default=None, help="run length (s)")
    parser.add_argument("--dt", type=float, default=None,
                        help="integration step (s; default the controller's, 0.002)")
    parser.add_argument("--perturbations", type=int, default=0,
                        help="extra runs with random torque pulses per evaluation")
    parser.add_argument("--start", type=floats(), default=None,
                        help="start values in the order " + "; ".join(
                            f"{k}: {' '.join(s.names)}" for k, s in SPACES.items()))
    parser.add_argument("--sigma0", type=float, default=0.3, help="initial step (decades)")
    parser.add_argument("--budget", type=int, default=200, help="number of simulations")
    parser.add_argument("--popsize", type=int, default=None, help="CMA-ES population size")
    parser.add_argument("--workers", type=int, default=1, help="parallel processes")
    parser.add_argument("--seed", type=seed, default=0, help="seed of CMA-ES and perturbations")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--out", required=True, help="output directory")
    parser.set_defaults(func=run)


def _start(args: argparse.Namespace, names: tuple[str, ...]) -> dict[str, float] | None:
    if args.start is not None:
        if len(args.start) != len(names):
            raise OptionError(f"--start needs {len(names)} values ({' '.join(names)}), "
                              f"got {len(args.start)}")
        return dict(zip(names, args.start, strict=True))
    if args.controller == "pfl" and args.robot in ("acrobot", "pendubot"):
        from ..control.pfl import pfl_preset

        try:
            preset = pfl_preset(args.robot, args.params)
        except OptionError:  # no preset for this model: use the space's defaults
            return None
        return {k: preset[k] for k in names}
    return None


def _preset_entry(args: argparse.Namespace, robot: str, values: dict[str, float]
                  ) -> dict[str, Any]:
    """The tuned values in the layout of the shipped preset files (to paste into them)."""
    if args.controller == "pfl":
        entry = dict(values) | {"source": f"pendulab tune, seed {args.seed}"}
        return {robot: {"models": {f"{args.params}/collocated": entry}}}
    return {robot: {"Q": [values[k] for k in ("q1", "q2", "q3", "q4")], "R": values["r"]}}


def _check_objective(args: argparse.Namespace) -> None:
    """One clear error for an ``--objective`` that does not go with ``--controller``."""
    objectives = _OBJECTIVE_OF.get(args.controller)
    if objectives is None and args.objective is not None:
        raise OptionError(f"--objective applies to --controller fast-tvlqr (sim-v2, "
                          f"robustness-v2) or library-rti (v3), not {args.controller} (which "
                          "tunes on --loss)")
    if objectives is not None and args.objective is None:
        raise OptionError(f"--objective tunes --controller {args.controller}, which needs one "
                          f"(e.g. --objective {objectives[0]})")
    if objectives is not None and args.objective not in objectives:
        raise OptionError(f"--objective {args.objective} does not tune --controller "
                          f"{args.controller}: its objectives are {', '.join(objectives)}")
    robust_only = args.floor is not None or args.keep_nominal or args.predictor is not None
    if robust_only and args.objective != "robustness-v2":
        raise OptionError("--floor, --keep-nominal and --predictor apply to --objective "
                          "robustness-v2")
    if args.seeds is not None and args.objective != "v3":
        raise OptionError("--seeds applies to --objective v3 (the other objectives run the "
                          "board on --seed)")


def run(args: argparse.Namespace) -> int:
    """Run ``pendulab tune``: CMA-ES, ``result.json`` and ``tuned.yml``; exit code."""
    _check_objective(args)
    if args.objective == "v3":
        return _run_v3(args)
    if args.objective is not None:
        return _run_objective(args)
    if args.t_final is not None and not args.t_final > 0:
        raise OptionError(f"--t-final must be positive, got {args.t_final}")
    limit = args.torque_limit
    if limit is None and args.controller == "pfl":
        limit = PFL_TORQUE_LIMIT
    plant, design = load_models(args, torque_limit=limit)
    record = controller_record(args.controller)
    defaults: dict[str, Any] = ({"x0": record.x0, "t_final": record.timing.t_final}
                                | _DEFAULTS[args.controller])
    fixed: dict[str, Any] = {}
    if args.controller == "pfl":
        from ..control.combinators import load_preset

        fixed = {k: load_preset("pfl", plant.robot)[k] for k in ("Q", "R")}
    loss = SimulationLoss(args.controller, plant, design=design, fixed=fixed,
                          x0=tuple(args.x0 or defaults["x0"]),
                          t_final=defaults["t_final"] if args.t_final is None else args.t_final,
                          dt=record.timing.dt if args.dt is None else args.dt,
                          kind=args.loss or defaults["loss"], perturbations=args.perturbations,
                          seed=args.seed)
    start = _start(args, loss.space.names)
    with staged(args.out) as out:
        result = tune_controller(loss, start, sigma0=args.sigma0, budget=args.budget,
                                 popsize=args.popsize, workers=args.workers, seed=args.seed,
                                 progress=not args.quiet)
        write_json(out.file("result.json"), _summary(args, plant, loss, result))
        out.file("tuned.yml").write_text(
            yaml.safe_dump(_preset_entry(args, plant.robot, result.values), sort_keys=False))
    print(f"loss {result.loss0:.4g} -> {result.loss_best:.4g} after {result.evaluations} "
          f"simulations ({result.wall_time:.1f} s): "
          + ", ".join(f"{k} = {v:.6g}" for k, v in result.values.items())
          + f"; results in {out.path}/")
    return 0


def _objective_command(args: argparse.Namespace, own: str = "") -> str:
    """The ``pendulab tune`` command line that reproduces an objective run's result.

    ``own``: the objective's own options, after ``--robot``.
    """
    extra = (f" --popsize {args.popsize}" if args.popsize is not None else "") + (
        " --start " + " ".join(f"{v:g}" for v in args.start) if args.start is not None else "") + (
        f" --floor {args.floor:g}" if args.floor is not None else "") + (
        " --keep-nominal" if args.keep_nominal else "") + (
        f" --predictor {args.predictor:g}" if args.predictor is not None else "")
    return (f"pendulab tune --controller {args.controller} --objective {args.objective} "
            f"--robot {args.robot}{own} --budget {args.budget} --sigma0 {args.sigma0:g}{extra} "
            f"--seed {args.seed}")


def _run_objective(args: argparse.Namespace) -> int:
    """``--controller fast-tvlqr --objective ...``: CMA-ES on the board's score."""
    if args.robot not in TUNE_START:
        raise OptionError(f"fast-tvlqr is for the acrobot or the pendubot, not {args.robot!r}")
    base = tune_start(args.robot, args.objective)
    if args.predictor is not None:
        base = replace(base, predictor=args.predictor)
    loss = ScoreLoss(args.robot, base, args.objective, (args.seed,), floor=args.floor,
                     keep_nominal=args.keep_nominal)
    start = None
    if args.start is not None:
        if len(args.start) != len(loss.names):
            raise OptionError(f"--start needs {len(loss.names)} values for fast-tvlqr on "
                              f"{args.objective}: {' '.join(loss.names)} (the horizon in s, "
                              "then log10 of the weights)")
        start = loss.decode(args.start)
    held_back = tuple(args.held_back or (1, 2, 3, 4, 5))
    with staged(args.out) as out:
        result, best, check = tune_fast_tvlqr(
            loss, start, sigma0=args.sigma0, budget=args.budget, popsize=args.popsize,
            workers=args.workers, seed=args.seed, held_back=held_back,
            progress=not args.quiet)
        entry = best.to_dict() | {"source": _objective_command(args)}
        _write_objective(args, out, result, check, best.to_dict(),
                         yaml.safe_dump({args.robot: entry}, sort_keys=False,
                                        default_flow_style=None),
                         floor=args.floor, keep_nominal=args.keep_nominal,
                         predictor=args.predictor)
    _report(args, result, check, held_back, out.path)
    return 0


def _write_objective(args: argparse.Namespace, out: Any, result: TuneResult, check: dict,
                     best: dict[str, Any], tuned: str, **extra: Any) -> None:
    """An objective run's ``result.json`` and ``tuned.yml`` (the text ``tuned``).

    ``best``: the best entry's settings; ``extra``: the objective's own fields.
    """
    summary = {"command": "tune", "controller": args.controller, "objective": args.objective,
               "robot": args.robot, "budget": args.budget, "sigma0": args.sigma0, **extra,
               "popsize": args.popsize, "start": args.start, "workers": args.workers,
               "seed": args.seed, "score_start": -result.loss0,
               "score_best": -result.loss_best, "best": best, "check": check,
               "evaluations": result.evaluations, "generations": result.generations,
               "history": result.history, "wall_time": result.wall_time}
    write_json(out.file("result.json"), summary)
    out.file("tuned.yml").write_text(tuned)


def _report(args: argparse.Namespace, result: TuneResult, check: dict,
            held_back: tuple[int, ...], path: Any) -> None:
    """Print an objective run's outcome: the score, the held-back seeds' mean, where."""
    print(f"{args.objective} score {-result.loss0:.4f} -> {-result.loss_best:.4f} after "
          f"{result.evaluations} runs ({result.wall_time:.1f} s); held-back seeds "
          f"{' '.join(map(str, held_back))}: {check['held_back_mean']:.4f} (gap "
          f"{check['gap']:+.4f}); results in {path}/")


def _run_v3(args: argparse.Namespace) -> int:
    """``--controller library-rti --objective v3``: CMA-ES on the v3 board's score."""
    from ..tune.v3 import V3_NAMES, V3Loss, tune_library_rti

    loss = V3Loss(args.robot, tuple(args.seeds or (1, 2, 3)))
    start = None
    if args.start is not None:
        if len(args.start) != len(V3_NAMES):
            raise OptionError(f"--start needs {len(V3_NAMES)} values for library-rti on v3: "
                              f"{' '.join(V3_NAMES)} (decades)")
        start = loss.decode(args.start)
    held_back = tuple(args.held_back or (0, 4, 5))
    with staged(args.out) as out:
        result, best, check = tune_library_rti(
            loss, start, sigma0=args.sigma0, budget=args.budget, popsize=args.popsize,
            workers=args.workers, seed=args.seed, held_back=held_back,
            progress=not args.quiet)
        source = _objective_command(args, f" --seeds {' '.join(map(str, loss.seeds))} "
                                    f"--held-back {' '.join(map(str, held_back))}")
        preset = load_preset("library_rti", args.robot) | best
        _write_objective(args, out, result, check, best,
                         f"# {source}\n" + yaml.safe_dump({args.robot: preset},
                                                          sort_keys=False,
                                                          default_flow_style=None),
                         seeds=list(loss.seeds))
    _report(args, result, check, held_back, out.path)
    return 0


def _summary(args: argparse.Namespace, plant: ModelParams, loss: SimulationLoss,
             result: TuneResult) -> dict[str, Any]:
    """The ``result.json`` of a tuning run."""
    return {"command": "tune", "controller": args.controller, "params": args.params,
            "variant": args.variant, "robot": plant.robot,
            "torque_limit": plant.torque_limit, "budget": args.budget,
            "workers": args.workers, "seed": args.seed, "loss": loss.kind,
            "loss_start": result.loss0, "loss_best": result.loss_best,
            "best": result.values, "start": result.meta["start"],
            "evaluations": result.evaluations, "generations": result.generations,
            "history": result.history, "wall_time": result.wall_time, "meta": result.meta}
