"""The ``pendulab`` command: a thin layer over the library (DESIGN.md principle 10).

Each command lives in a module of this package with ``register(subparsers)``, which adds
its parser and sets ``func(args) -> int``. Library errors are printed as one line
(``pendulab: error: ...``) with exit code 2, never as a traceback. Ctrl-C exits with 130,
SIGTERM (handled like Ctrl-C, so runs record their sessions) with 143.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from ..errors import PendulabError
from ..interrupts import EXIT_TERMINATED, Terminated, interrupts_held, sigterm_as_interrupt

#: Command modules, in the order shown by ``pendulab --help``.
COMMANDS = ("params", "simulate", "swingup", "benchmark", "leaderboard", "tune", "sysid", "rig",
            "roa", "design", "check")


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The argument parser with every command registered, or only the command ``only``.

    Importing the commands imports numba (and each command its own libraries: ``tune``
    imports cma and scipy.stats); Ctrl-C and SIGTERM are held until it is done.
    """
    from .. import __version__

    parser = argparse.ArgumentParser(
        prog="pendulab", description="Acrobot/pendubot double pendulum: simulate, control, "
        "estimate, identify, benchmark and run the rig.")
    parser.add_argument("--version", action="version", version=f"pendulab {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    with interrupts_held():
        for name in (only,) if only in COMMANDS else COMMANDS:
            importlib.import_module(f"pendulab.cli.{name}").register(sub)
    return parser


def command_of(argv: list[str]) -> str | None:
    """The command named in ``argv`` (its first word not an option), or ``None``."""
    return next((word for word in argv if not word.startswith("-")), None)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code (Ctrl-C while starting up, too, is one line)."""
    try:
        with sigterm_as_interrupt():
            argv = sys.argv[1:] if argv is None else list(argv)
            # only the command run is imported (``--help`` or a bad name: all of them)
            args = build_parser(command_of(argv)).parse_args(argv)
            return int(args.func(args) or 0)
    except PendulabError as exc:
        print(f"pendulab: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # the machine's answer (disk full, permissions), not a bug
        where = f": {exc.filename}" if exc.filename else ""
        print(f"pendulab: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 2
    except Terminated:
        print("pendulab: terminated", file=sys.stderr)
        return EXIT_TERMINATED
    except KeyboardInterrupt:
        print("pendulab: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
