"""``pendulab score --recording FILE...``: recorded runs scored by the community's rules."""

from __future__ import annotations

import argparse
import math

from ..benchmark.judge import Judgement
from ..benchmark.recordings import PROTOCOLS, score_recordings
from ..errors import OptionError
from ..io import staged, write_json
from .common import ArgumentTarget

__all__ = ["RECORDING_OPTIONS", "add_recording_options", "run_recordings"]

#: Options of the recording mode only (attribute names; their default is None).
RECORDING_OPTIONS = ("normalisers", "params", "t_final")


def add_recording_options(parser: ArgumentTarget) -> None:
    """Add ``--recording FILE...`` and the options of the recording mode."""
    g = parser.add_argument_group("recorded runs")
    g.add_argument("--recording", nargs="+", default=None, metavar="FILE",
                   help="recording CSV file(s) in the community layout (time, pos_meas*, "
                   "vel_meas*, tau_con*; pendulab's experiment.csv too), e.g. the ten runs "
                   "of one entry: each is scored, then the best and the average")
    g.add_argument("--normalisers", choices=["real", "simulation"], default=None,
                   help="v2 normalisers (default real, the real-hardware board's)")
    g.add_argument("--params", default=None,
                   help="parameter set of the link lengths (default design_C.1/model_1.0)")
    g.add_argument("--t-final", type=float, default=None,
                   help="planned length of each run for pendulab's strict verdict "
                   "(s, default 10)")


def run_recordings(args: argparse.Namespace) -> int:
    """Score ``args.recording``; print each file and, for several, the best and average."""
    for name in ("controller", "controller_options", "seed"):
        if getattr(args, name) is not None:
            raise OptionError(f"--{name.replace('_', '-')} does not apply with --recording")
    if args.protocol not in PROTOCOLS:
        raise OptionError(f"--protocol {args.protocol} does not apply to recordings; use "
                          f"{' or '.join(sorted(PROTOCOLS))}")
    t_final = 10.0 if args.t_final is None else args.t_final
    if not (math.isfinite(t_final) and t_final > 0):
        raise OptionError(f"--t-final must be a positive number of seconds, got {t_final}")
    normalisers = args.normalisers or "real"
    board = score_recordings(args.recording, protocol=args.protocol, robot=args.robot,
                             params=args.params or "design_C.1/model_1.0", t_planned=t_final,
                             normalisers=normalisers)
    key = PROTOCOLS[args.protocol]
    norm = f" ({normalisers} normalisers)" if args.protocol == "v2" else ""
    for r in board["runs"]:
        judgement = r["judgement"]
        comm, c = judgement["community"], judgement["criteria"]
        verdict = "success" if comm["success"] else "no success (not up at the end)"
        print(f"{r['name']}: {r['robot']} ({r['robot_source']}); the community's rule: "
              f"{verdict}, swing-up {comm['swingup_time']:.3f} s; {args.protocol} score "
              f"{comm[key]:.3f}{norm}")
        print(f"  criteria: energy {c['energy']:.2f} J, max torque {c['max_torque']:.2f} N m, "
              f"integrated torque {c['integrated_torque']:.2f} N m s, torque cost "
              f"{c['torque_cost']:.2f} N^2 m^2 s, smoothness {c['torque_smoothness']:.4f} N m, "
              f"velocity cost {c['velocity_cost']:.2f} rad^2/s, uptime {c['uptime']:.2f} s "
              f"of {c['duration']:.2f} s")
        print(f"  pendulab's strict rule: {Judgement(**judgement).describe(community=False)}")
    if board["count"] > 1:
        print(f"best {board['best']['score']:.3f} ({board['best']['file']}), average "
              f"{board['average']:.3f}, successes {board['successes']}/{board['count']} "
              f"({args.protocol}{norm})")
    if args.out is not None:
        with staged(args.out) as out:
            write_json(out.file("result.json"), dict(board, command="score --recording"))
        print(f"result.json in {out.path}")
    return 0
