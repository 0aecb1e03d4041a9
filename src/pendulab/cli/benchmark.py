"""``pendulab benchmark`` (one robustness benchmark) and ``pendulab score`` (leaderboard entry)."""

from __future__ import annotations

import json

from .. import params as P
from ..benchmark import PROTOCOLS, BenchmarkSpec, ControllerSpec, load_protocol, run_benchmark
from ..benchmark.performance import PerformanceTask, run_performance, run_v3
from ..benchmark.protocol import start_state
from ..benchmark.report import write_benchmark_outputs
from ..control.registry import available_controllers, make_controller
from ..control.swingup import SWINGUP_CONTROLLERS
from ..errors import OptionError
from ..io import write_json
from ..parallel import executor_scope
from .common import floats, out_dir


def _controller_options(text: str | None) -> dict:
    if not text:
        return {}
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise OptionError(f"--controller-options must be a JSON object: {exc}") from None
    if not isinstance(value, dict):
        raise OptionError("--controller-options must be a JSON object")
    return value


_PROTOCOL_HELP = (f"robustness protocol: {', '.join(PROTOCOLS)} or a YAML file in the layout of "
                  "Protocol.to_yaml (default %(default)s)")


def register(sub) -> None:
    b = sub.add_parser("benchmark", help="robustness benchmark of one controller",
                       description="Run the paper's (or a leaderboard's) robustness protocol: "
                       "every simulation is an independent seeded task, checkpointed in --out.")
    b.add_argument("--robot", choices=["acrobot", "pendubot"], required=True)
    b.add_argument("--params", default=None, help="nominal model of --protocol paper "
                   "(default M1; the protocol uses its .1 variant); the leaderboards fix "
                   "design_C.1/model_1.0")
    b.add_argument("--controller", required=True,
                   help=f"one of: {', '.join(available_controllers())}")
    b.add_argument("--controller-options", default=None, help="JSON options of the controller")
    b.add_argument("--family", default=None, help="timing family (default: the controller name)")
    b.add_argument("--x0", type=floats(4), default=None,
                   help="initial state (default 0 0 0 0; PFL 0.1 0 0 0)")
    b.add_argument("--protocol", default="paper", help=_PROTOCOL_HELP)
    b.add_argument("--workers", type=int, default=1)
    b.add_argument("--scheduler", default=None, help="Dask scheduler address tcp://HOST:PORT")
    b.add_argument("--seed", type=int, default=0)
    b.add_argument("--fresh", action="store_true",
                   help="start over (the old checkpoint is kept as tasks.jsonl.bak)")
    b.add_argument("--no-figures", action="store_true")
    b.add_argument("--out", required=True)
    b.set_defaults(func=run_benchmark_command)

    s = sub.add_parser("score", help="leaderboard performance score of a controller",
                       description="Run the leaderboard's performance task (v1/v2: 10 s swing-up; "
                       "v3: 60 s with random resets) and print the score.")
    s.add_argument("--robot", choices=["acrobot", "pendubot"], required=True)
    s.add_argument("--controller", required=True)
    s.add_argument("--controller-options", default=None)
    s.add_argument("--protocol", choices=["v1", "v2", "v3"], default="v2")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--out", required=True)
    s.set_defaults(func=run_score_command)
    register_study(sub)


def run_benchmark_command(args) -> int:
    protocol = load_protocol(args.protocol)
    if protocol.model and args.params is not None:
        raise OptionError(f"--params does not apply to --protocol {args.protocol}: its "
                          f"nominal model is fixed ({protocol.model})")
    params = args.params or "M1"
    P.load(params)  # fail early on a bad name
    x0 = start_state(args.controller) if args.x0 is None else tuple(args.x0)
    controller = ControllerSpec(args.controller, _controller_options(args.controller_options),
                                args.family, x0)
    spec = BenchmarkSpec(protocol, args.robot, params, controller, args.seed)
    protocol.settings_for(spec.controller.timing_family)
    out = out_dir(args.out)
    with executor_scope(args.workers, args.scheduler) as ex:
        result = run_benchmark(spec, out, ex, fresh=args.fresh)
    files = write_benchmark_outputs(result, out, figures=not args.no_figures)
    info = result.info
    sessions = (f" ({info['wall_time_total']:.1f} s over {info['sessions']} sessions)"
                if info["sessions"] > 1 else "")
    print(f"{args.controller} {args.robot} {info['model']}: score {result.score:.3f} "
          f"({sum(result.to_dict()['counts'].values())} counted) in "
          f"{info['wall_time']:.1f} s{sessions}; {files['table_md']}")
    return 0


def run_score_command(args) -> int:
    task = PerformanceTask()
    design = P.load(task.model, robot=args.robot, variant=1, torque_limit=task.torque_limit)
    options = _controller_options(args.controller_options)
    ctrl = make_controller(args.controller, design, **options)
    out = out_dir(args.out)
    if args.protocol == "v3":
        entry = run_v3(ctrl, args.robot, seed=args.seed)
        score = entry["score_v3"]
    else:
        entry = run_performance(ctrl, args.robot, task, seed=args.seed)
        score = entry[f"score_{args.protocol}"]
    run = entry.pop("result")
    run.to_csv(out / "trajectory.csv")
    write_json(out / "result.json", {"protocol": args.protocol, "robot": args.robot,
                                     "controller": args.controller,
                                     "controller_options": options, "seed": args.seed,
                                     "score": score, **entry})
    print(f"{args.protocol} score of {args.controller} ({args.robot}): {score:.3f}")
    return 0


def register_study(sub) -> None:
    s = sub.add_parser("study", help="the paper's full robustness study (20 benchmarks)",
                       description="5 controllers x 2 robots x 2 models under the paper's "
                       "protocol; each benchmark resumes from its checkpoint in --out.")
    s.add_argument("--controllers", default=",".join(SWINGUP_CONTROLLERS))
    s.add_argument("--robots", default="acrobot,pendubot")
    s.add_argument("--models", default="M1,M2")
    s.add_argument("--protocol", default="paper", help=_PROTOCOL_HELP)
    s.add_argument("--workers", type=int, default=1)
    s.add_argument("--scheduler", default=None)
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--out", required=True)
    s.set_defaults(func=run_study_command)


def run_study_command(args) -> int:
    from ..benchmark.result import success_table, table_markdown
    from ..benchmark.study import run_study, study_specs

    names = [n for n in args.controllers.split(",") if n]
    unknown = sorted(set(names) - set(SWINGUP_CONTROLLERS))
    if unknown:
        raise OptionError(f"unknown controllers {unknown}; expected {SWINGUP_CONTROLLERS}")
    specs = study_specs(args.protocol, names, args.robots.split(","), args.models.split(","),
                        args.seed)
    out = out_dir(args.out)
    with executor_scope(args.workers, args.scheduler) as ex:
        results = run_study(out, ex, specs=specs)
    print(table_markdown(*success_table(results)))
    return 0
