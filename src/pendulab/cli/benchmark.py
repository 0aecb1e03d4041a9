"""``pendulab benchmark``, ``pendulab score`` and ``pendulab study``.

``benchmark`` runs one robustness benchmark, ``score`` a leaderboard entry or recorded runs
(:mod:`.score_recordings`), ``study`` the paper's full robustness study.
"""

from __future__ import annotations

import argparse

from .. import params as P
from ..benchmark import PROTOCOLS, BenchmarkSpec, ControllerSpec, load_protocol, run_benchmark
from ..benchmark.lock import folder_lock
from ..benchmark.performance import (
    PERFORMANCE_PROTOCOLS,
    load_performance_protocol,
    run_performance,
    run_v3,
    task_controller,
)
from ..benchmark.report import write_benchmark_outputs
from ..control.registry import controller_record
from ..control.swingup import SWINGUP_CONTROLLERS
from ..errors import OptionError
from ..io import staged, write_json
from ..parallel import executor_scope
from .common import Subparsers, add_controller_options, controller_options, floats, seed
from .score_recordings import RECORDING_OPTIONS, add_recording_options, run_recordings

_PROTOCOL_HELP = (f"robustness protocol: {', '.join(PROTOCOLS)} or a YAML file in the layout of "
                  "Protocol.to_yaml (default %(default)s)")


def register(sub: Subparsers) -> None:
    """Add the ``benchmark``, ``score`` and ``study`` parsers to ``sub``."""
    b = sub.add_parser("benchmark", help="robustness benchmark of one controller",
                       description="Run the paper's (or a leaderboard's) robustness protocol: "
                       "every simulation is an independent seeded task, checkpointed in --out.")
    b.add_argument("--robot", choices=["acrobot", "pendubot"], required=True)
    b.add_argument("--params", default=None, help="nominal model of --protocol paper "
                   "(default M1; the protocol uses its .1 variant); the leaderboards fix "
                   "design_C.1/model_1.0")
    add_controller_options(b, default=None)
    b.add_argument("--family", default=None, help="run with the paper-protocol timing of this "
                   "controller (default: the controller's own)")
    b.add_argument("--x0", type=floats(4), default=None,
                   help="initial state (default the controller's start: hanging; PFL 0.1 0 0 0)")
    b.add_argument("--protocol", default="paper", help=_PROTOCOL_HELP)
    b.add_argument("--workers", type=int, default=1)
    b.add_argument("--scheduler", default=None, help="Dask scheduler address tcp://HOST:PORT")
    b.add_argument("--seed", type=seed, default=0)
    b.add_argument("--fresh", action="store_true",
                   help="start over (the old checkpoint is kept as tasks.jsonl.bak)")
    b.add_argument("--no-figures", action="store_true")
    b.add_argument("--out", required=True)
    b.set_defaults(func=run_benchmark_command)

    s = sub.add_parser("score", help="leaderboard score of a controller or of recorded runs",
                       description="With --controller: run the leaderboard's performance task "
                       "(v1/v2: 10 s swing-up; v3: 60 s with random resets) and print the "
                       "score. With --recording: score recorded runs by the community's rules "
                       "(see 'Scoring a recording' in docs/benchmark.md).")
    s.add_argument("--robot", choices=["acrobot", "pendubot"], default=None,
                   help="required with --controller; with --recording inferred per file")
    add_controller_options(s, default=None, required=False)
    s.add_argument("--protocol", choices=list(PERFORMANCE_PROTOCOLS), default="v2",
                   help="the score: the community's v1, v2, v3 or pendulab's stricter "
                   "v1-strict, v2-strict, v3-pd (docs/benchmark.md; default %(default)s; "
                   "recordings: v1 or v2)")
    s.add_argument("--seed", type=seed, default=None, help="seed of the simulated task (0)")
    add_recording_options(s)
    s.add_argument("--out", default=None,
                   help="output directory (required with --controller)")
    s.set_defaults(func=run_score_command)
    register_study(sub)


def run_benchmark_command(args: argparse.Namespace) -> int:
    """Run ``pendulab benchmark``: the benchmark, its outputs, a one-line summary; exit code."""
    protocol = load_protocol(args.protocol)
    if protocol.model and args.params is not None:
        raise OptionError(f"--params does not apply to --protocol {args.protocol}: its "
                          f"nominal model is fixed ({protocol.model})")
    params = args.params or "M1"
    P.load(params)  # fail early on a bad name
    record = controller_record(args.controller)
    options = controller_options(args.controller_options)
    record.check_options(options)
    x0 = record.x0 if args.x0 is None else tuple(args.x0)
    controller = ControllerSpec(args.controller, options, args.family, x0)
    spec = BenchmarkSpec(protocol, args.robot, params, controller, args.seed)
    protocol.settings_for(spec.controller.timing_family)
    # the lock covers the outputs too (run_benchmark takes it again)
    with staged(args.out) as out, folder_lock(out.path):
        with executor_scope(args.workers, args.scheduler) as ex:
            result = run_benchmark(spec, out.path, ex, fresh=args.fresh)
        files = write_benchmark_outputs(result, out.path, figures=not args.no_figures)
    info = result.info
    sessions = (f" ({info['wall_time_total']:.1f} s over {info['sessions']} sessions)"
                if info["sessions"] > 1 else "")
    print(f"{args.controller} {args.robot} {info['model']}: score {result.score:.3f} "
          f"({sum(result.to_dict()['counts'].values())} counted) in "
          f"{info['wall_time']:.1f} s{sessions}; {files['table_md']}")
    return 0


def run_score_command(args: argparse.Namespace) -> int:
    """Run ``pendulab score``: a simulated leaderboard task or recorded runs; exit code."""
    if args.recording is not None:
        return run_recordings(args)
    for name in RECORDING_OPTIONS:
        if getattr(args, name) is not None:
            raise OptionError(f"--{name.replace('_', '-')} applies only with --recording")
    missing = [f"--{n}" for n in ("controller", "robot", "out") if getattr(args, n) is None]
    if missing:
        raise OptionError(f"score needs --recording FILE..., or {', '.join(missing)} "
                          "for the simulated task")
    args.seed = 0 if args.seed is None else args.seed
    protocol = load_performance_protocol(args.protocol)
    options = controller_options(args.controller_options)
    ctrl = task_controller(args.controller, args.robot, options, protocol)
    with staged(args.out) as out:
        if protocol.score == "v3":
            entry = run_v3(ctrl, args.robot, seed=args.seed, protocol=protocol)
        else:
            entry = run_performance(ctrl, args.robot, protocol, seed=args.seed)
        run = entry.pop("result")
        run.to_csv(out.file("trajectory.csv"))
        entry["protocol_version"] = entry.pop("protocol")
        write_json(out.file("result.json"), {
            "protocol": args.protocol, "robot": args.robot, "controller": args.controller,
            "controller_options": options, "seed": args.seed, **entry,
            "protocol_spec": protocol.to_dict()})
    failed = f" (the run ended early: {entry['failed']})" if entry.get("failed") else ""
    print(f"{args.protocol} score of {args.controller} ({args.robot}): {entry['score']:.3f}"
          f"{failed}")
    return 0


def register_study(sub: Subparsers) -> None:
    """Add the ``study`` parser to ``sub``."""
    s = sub.add_parser("study", help="the paper's full robustness study (20 benchmarks)",
                       description="5 controllers x 2 robots x 2 models under the paper's "
                       "protocol; each benchmark resumes from its checkpoint in --out.")
    s.add_argument("--controllers", default=",".join(SWINGUP_CONTROLLERS),
                   help="comma-separated controllers: names or plug-ins (default the paper's "
                   "five)")
    s.add_argument("--robots", default="acrobot,pendubot")
    s.add_argument("--models", default="M1,M2")
    s.add_argument("--protocol", default="paper", help=_PROTOCOL_HELP)
    s.add_argument("--workers", type=int, default=1)
    s.add_argument("--scheduler", default=None)
    s.add_argument("--seed", type=seed, default=0)
    s.add_argument("--out", required=True)
    s.set_defaults(func=run_study_command)


def run_study_command(args: argparse.Namespace) -> int:
    """Run ``pendulab study`` and print its success table; exit code."""
    from ..benchmark.result import success_table, table_markdown
    from ..benchmark.study import run_study, study_specs

    names = [n for n in args.controllers.split(",") if n]
    if not names:
        raise OptionError("--controllers names no controller")
    for name in names:  # unknown names and broken plug-ins fail here, before any work
        controller_record(name)
    specs = study_specs(args.protocol, names, args.robots.split(","), args.models.split(","),
                        args.seed)
    with staged(args.out) as out, executor_scope(args.workers, args.scheduler) as ex:
        results = run_study(out.path, ex, specs=specs)
    print(table_markdown(*success_table(results)))
    return 0
