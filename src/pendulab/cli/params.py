"""``pendulab params``: list and show parameter sets."""

from __future__ import annotations

import argparse

from .. import params as P
from .common import Subparsers


def register(sub: Subparsers) -> None:
    """Add the ``params`` parser (``show``, ``list``) to ``sub``."""
    parser = sub.add_parser("params", help="list or show parameter sets")
    cmd = parser.add_subparsers(dest="params_command", metavar="ACTION")
    cmd.required = True
    show = cmd.add_parser("show", help="print a parameter set")
    show.add_argument("name", help="shipped name (M1, M2, design_C.1/model_1.0, M1.1, ...) "
                      "or YAML path")
    show.add_argument("--robot", choices=["full", "acrobot", "pendubot"], default=None)
    show.add_argument("--yaml", action="store_true", help="print as flat YAML")
    show.set_defaults(func=_show)
    lst = cmd.add_parser("list", help="list the shipped parameter sets")
    lst.set_defaults(func=_list)


def _show(args: argparse.Namespace) -> int:
    params = P.load(args.name, robot=args.robot)
    if args.yaml:
        print(P.yaml_text(params), end="")
    else:
        print(params)
        print(f"  E* = {params.goal_energy:.6g} J (energy at the upright)")
    return 0


def _list(args: argparse.Namespace) -> int:
    for name in P.available():
        print(name)
    return 0
