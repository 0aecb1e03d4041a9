"""``pendulab check-controller``: a controller against the contract (exit 1 on a failure)."""

from __future__ import annotations

import argparse

from .. import params as P
from ..control.check import check_controller
from ..control.registry import controller_record
from ..errors import PendulabError
from .common import Subparsers, controller_options, seed


def register(sub: Subparsers) -> None:
    """Add the ``check-controller`` parser to ``sub``."""
    parser = sub.add_parser(
        "check-controller", help="check a controller (or a plug-in) against the contract",
        description="Build the controller for the design model and check reset(), output "
        "shape (2,), finite outputs over hanging, upright and seeded random states, the "
        "torque limits, a zero passive torque, determinism after reset() and, if it has "
        "one, its compiled form against the Python form over a short closed-loop run. Exit "
        "status 1 when a check fails.")
    parser.add_argument("controller", metavar="CONTROLLER",
                        help="a registered name or a plug-in 'package.module:factory' or "
                        "'path/to/file.py:factory'")
    parser.add_argument("--controller-options", default=None, metavar="JSON",
                        help="the controller's options as a JSON object")
    parser.add_argument("--robot", choices=["acrobot", "pendubot", "full"], default="acrobot")
    parser.add_argument("--params", default=None,
                        help="design model (default: the model the controller is made for, "
                        "else M2.1)")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the random states")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``pendulab check-controller``: print the report; exit 1 if a check failed."""
    params = P.load(args.params or default_model(args.controller), robot=args.robot)
    report = check_controller(args.controller, params,
                              options=controller_options(args.controller_options),
                              seed=args.seed)
    print(report)
    return 0 if report.ok else 1


def default_model(controller: str) -> str:
    """The model ``controller``'s record says it is made for, else M2.1."""
    try:
        return controller_record(controller).model or "M2.1"
    except PendulabError:  # an unknown name or a broken plug-in: the check reports it
        return "M2.1"
