"""``pendulab leaderboard``: controllers through the boards, boards from recordings, a site."""

from __future__ import annotations

import argparse

from ..errors import OptionError
from .common import Subparsers, seed

_BOARD_HELP = ("boards to run: sim-v1, sim-v2, robustness-v1, robustness-v2, v3 "
               "(default sim-v2 robustness-v2 v3 with --controllers)")


def register(sub: Subparsers) -> None:
    """Add the ``leaderboard`` parser to ``sub``."""
    p = sub.add_parser("leaderboard", help="leaderboards of several controllers, and a site",
                       description="Run controllers through the leaderboards (each run and "
                       "benchmark resumes from its checkpoint in --out/runs), add real-hardware "
                       "boards from recorded runs, and write leaderboard.md, leaderboard.csv, "
                       "result.json and a static HTML site (index.html) in --out.")
    p.add_argument("--controllers", default=None,
                   help="comma-separated controllers: names, presets or plug-ins "
                   "('package.module:factory', 'path/to/file.py:factory')")
    p.add_argument("--boards", nargs="+", default=None, metavar="BOARD", help=_BOARD_HELP)
    p.add_argument("--robot", nargs="+", default=["acrobot", "pendubot"], metavar="ROBOT",
                   help="acrobot and/or pendubot (default both)")
    p.add_argument("--recordings", default=None, metavar="DIR",
                   help="real-hardware board from recorded runs: one sub-folder of CSV runs "
                   "per entry (or the CSV runs of one entry); best and average v2 score")
    p.add_argument("--criteria", default=None,
                   help="comma-separated criteria columns to show (default all)")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--scheduler", default=None, help="Dask scheduler address tcp://HOST:PORT")
    p.add_argument("--seed", type=seed, default=0)
    p.add_argument("--no-figures", action="store_true", help="a site without images")
    p.add_argument("--no-animation", action="store_true", help="no animations (GIF)")
    p.add_argument("--out", required=True)
    p.set_defaults(func=run_leaderboard_command)


def _names(text: str | None, what: str) -> tuple[str, ...] | None:
    if text is None:
        return None
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise OptionError(f"--{what} names no {what[:-1] if what != 'criteria' else 'criterion'}")
    return names


def run_leaderboard_command(args: argparse.Namespace) -> int:
    """Run ``pendulab leaderboard``: the boards, the site, a line per table; exit code."""
    from ..benchmark.leaderboard import LeaderboardSpec, run_leaderboard
    from ..benchmark.lock import folder_lock
    from ..benchmark.site import write_leaderboard
    from ..io import staged
    from ..parallel import executor_scope

    controllers = _names(args.controllers, "controllers") or ()
    boards = args.boards
    if boards is None:
        boards = ["sim-v2", "robustness-v2", "v3"] if controllers else []
    spec = LeaderboardSpec(tuple(boards), tuple(args.robot), controllers, args.recordings,
                           _names(args.criteria, "criteria"), args.seed)
    spec.check()  # misspelt boards, robots, controllers and criteria: before any run
    with staged(args.out) as out, folder_lock(out.path):
        with executor_scope(args.workers, args.scheduler) as ex:
            board = run_leaderboard(spec, out.path, ex)
            # local workers draw the entries' figures too (a cluster's cannot write here)
            files = write_leaderboard(board, out, figures=not args.no_figures,
                                      animation=not args.no_animation,
                                      executor=None if args.scheduler else ex)
    for table in board.tables:
        best = table.rows[0] if table.rows else None
        lead = f"{best['entry']} {best['score']:.3f}" if best else "no entries"
        print(f"{table.title}: {len(table.rows)} entries, first {lead}")
    print(f"{board.info['wall_time']:.1f} s; {files['index.html']}")
    return 0
