"""Options shared by several commands and writing of the standard result files.

``args`` is always the ``argparse.Namespace`` of the command's parser.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Literal, TypeAlias

import numpy as np

from ..errors import OptionError, PendulabError
from ..filters import OnlineFilter, available_filters, make_filter
from ..io.outputs import OutputFolder

if TYPE_CHECKING:
    from .._typing import ArrayLike
    from ..control.registry import ControllerRecord
    from ..dynamics.compensation import FrictionCompensation
    from ..params import ModelParams
    from ..sim import SimEffects, SimResult

__all__ = ["Subparsers", "ArgumentTarget", "add_controller_options", "add_model_options",
           "add_effect_options", "add_filter_options", "add_friction_options",
           "compensation_from_args", "controller_options", "effects_from_args",
           "filter_from_args", "floats", "load_models", "mapping_option", "seed",
           "write_run_outputs"]

#: What a command's ``register(sub)`` receives: the ``pendulab`` parser's sub-commands.
Subparsers: TypeAlias = "argparse._SubParsersAction[argparse.ArgumentParser]"
#: Where options are added: a parser or one of its argument groups.
ArgumentTarget: TypeAlias = "argparse.ArgumentParser | argparse._ArgumentGroup"


def seed(text: str) -> int:
    """The argparse type of every ``--seed``: a non-negative integer (numpy's seeds)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}")
    return value


def floats(n: int | None = None) -> Callable[[str], list[float]]:
    """An argparse type: comma- or space-separated numbers, optionally exactly ``n`` of them."""

    def parse(text: str) -> list[float]:
        try:
            values = [float(v) for v in text.replace(",", " ").split()]
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected numbers, got {text!r}") from None
        if n is not None and len(values) != n:
            raise argparse.ArgumentTypeError(f"expected {n} numbers, got {len(values)}")
        if not all(np.isfinite(values)):
            raise argparse.ArgumentTypeError(f"expected finite numbers, got {text!r}")
        return values

    return parse


def add_controller_options(parser: argparse.ArgumentParser, default: str | None = "lqr",
                           required: bool | None = None) -> None:
    """Add ``--controller`` and ``--controller-options`` (JSON).

    ``--controller`` is a registered name or a plug-in spec, required without a default
    unless ``required=False``.
    """
    from ..control.registry import available_controllers

    required = default is None if required is None else required
    parser.add_argument("--controller", default=default, required=required,
                        help=f"one of: {', '.join(available_controllers())}; or a plug-in "
                        "'package.module:factory' or 'path/to/file.py:factory'"
                        + ("" if default is None else " (default %(default)s)"))
    parser.add_argument("--controller-options", default=None, metavar="JSON",
                        help="the controller's options as a JSON object, e.g. "
                        "'{\"cut\": 2.0}' (unknown keys are refused)")


def controller_options(text: str | None) -> dict[str, Any]:
    """The JSON object of ``--controller-options`` (``{}`` if not given)."""
    if not text:
        return {}
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise OptionError(f"--controller-options must be a JSON object: {exc}") from None
    if not isinstance(value, dict):
        raise OptionError("--controller-options must be a JSON object")
    return value


def add_model_options(parser: argparse.ArgumentParser, default_params: str = "M2",
                      default_robot: str = "acrobot",
                      torque_limit_default: str = "the set's") -> None:
    """Add ``--params``, ``--robot``, ``--torque-limit`` and ``--controller-params``.

    ``torque_limit_default`` is the text the help gives for the default torque limit.
    """
    parser.add_argument("--params", default=default_params,
                        help="plant parameter set or YAML path (default %(default)s)")
    parser.add_argument("--robot", default=default_robot,
                        choices=["acrobot", "pendubot", "full"], help="actuation")
    parser.add_argument("--torque-limit", type=float, default=None,
                        help="torque limit of the active joint(s) in N m (default: "
                        f"{torque_limit_default})")
    parser.add_argument("--controller-params", default=None,
                        help="design model of the controller (default: the plant)")


def load_models(args: argparse.Namespace, torque_limit: float | Literal["args"] | None = "args"
                ) -> tuple[ModelParams, ModelParams]:
    """``(plant, model)``: the plant and the controller's design model.

    The plant is ``--params``, the model ``--controller-params`` (default the plant), both
    for ``--robot`` and the torque limit (N m; ``"args"``, the default, takes
    ``--torque-limit``).
    """
    from .. import params as P

    limit = args.torque_limit if torque_limit == "args" else torque_limit
    variant = getattr(args, "variant", None)  # applies to both models
    plant = P.load(args.params, robot=args.robot, torque_limit=limit, variant=variant)
    if getattr(args, "controller_params", None) is None:
        return plant, plant
    return plant, P.load(args.controller_params, robot=args.robot, torque_limit=limit,
                         variant=variant)


def add_effect_options(parser: argparse.ArgumentParser) -> None:
    """Add the realistic effects (noise, delay, torque response), the filter and ``--seed``."""
    g = parser.add_argument_group("realistic effects")
    g.add_argument("--noise-pos", type=float, default=0.0, help="position noise std (rad)")
    g.add_argument("--noise-vel", type=float, default=0.0, help="velocity noise std (rad/s)")
    g.add_argument("--noise-tau", type=float, default=0.0, help="torque noise std (N m)")
    g.add_argument("--delay", type=float, default=0.0, help="measurement delay (s)")
    g.add_argument("--delay-mode", choices=["posvel", "vel"], default="posvel")
    g.add_argument("--torque-response", type=float, default=1.0, help="k_resp (1 = ideal)")
    add_filter_options(g)
    g.add_argument("--seed", type=seed, default=0, help="seed of all randomness")


def add_friction_options(parser: ArgumentTarget) -> None:
    """Add ``--friction-comp MODE`` and ``--friction-comp-limit N_M``.

    They set the motors' friction compensation from the controller's model
    (:mod:`pendulab.dynamics.compensation`).
    """
    from ..dynamics.compensation import COMPENSATION_MODES, PASSIVE_LIMIT

    g = parser.add_argument_group("friction compensation")
    g.add_argument("--friction-comp", choices=COMPENSATION_MODES, default="auto",
                   help="motors that add b dq + cf atan(100 dq) of the controller's model to "
                   "its torque; auto (default): the paper's, both on the acrobot, the passive "
                   "elbow on the pendubot. When any joint is compensated the controller is "
                   "designed on the model with b = cf = 0")
    g.add_argument("--friction-comp-limit", type=float, default=PASSIVE_LIMIT,
                   help="bound of a passive joint's compensation (N m, default %(default)s)")


def compensation_from_args(args: argparse.Namespace, design: ModelParams,
                           record: ControllerRecord | None = None
                           ) -> tuple[ModelParams, FrictionCompensation]:
    """``(model, compensation)`` of the controller's model ``design`` under the options.

    This is the :func:`~pendulab.dynamics.compensation.plan_compensation` of
    ``--friction-comp`` and its limit; ``auto`` takes the controller's own choice
    (:attr:`ControllerRecord.friction_comp` of ``record``, if given) where it names one.
    """
    from ..dynamics.compensation import plan_compensation

    mode = args.friction_comp
    if mode == "auto" and record is not None:
        mode = record.friction_comp

    limit = args.friction_comp_limit
    if not (np.isfinite(limit) and limit >= 0):
        raise OptionError(f"--friction-comp-limit must be a finite torque >= 0 N m, got {limit}")
    return plan_compensation(design, mode, limit)


def add_filter_options(parser: ArgumentTarget,
                       help: str = "online filter before the controller") -> None:
    """Add ``--filter NAME`` (a registered filter) and ``--filter-options MAPPING``."""
    parser.add_argument("--filter", choices=available_filters(), default="none", help=help)
    parser.add_argument("--filter-options", default=None, metavar="MAPPING",
                        help="options of the filter as a JSON or YAML mapping, e.g. "
                        "'{\"alpha\": [1, 1, 0.2, 0.2]}' (lowpass) or "
                        "'{\"R_meas\": [1e-6, 1e-6, 0.0025, 0.0025]}' (kalman, ukf)")


def mapping_option(text: str | None, flag: str) -> dict[str, Any]:
    """The mapping of a JSON or YAML option value (``{}`` for none).

    Raises :class:`OptionError` naming ``flag`` for anything but a mapping with string keys.
    """
    if not text:
        return {}
    try:
        value = json.loads(text)
    except json.JSONDecodeError:
        from ..params.yaml_format import parse_yaml

        try:
            value = parse_yaml(text, flag)
        except PendulabError as exc:  # on one line
            raise OptionError(f"{flag} must be a JSON or YAML mapping: "
                              f"{' '.join(str(exc).split())}") from None
    if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
        raise OptionError(f"{flag} must be a mapping of option names to values, got {text!r}")
    return value


def filter_from_args(args: argparse.Namespace, dt: float, params: ModelParams
                     ) -> tuple[OnlineFilter, dict[str, Any]]:
    """``(filter, options)``: the filter of ``--filter`` with ``--filter-options``.

    Built for the step ``dt`` (s) on the model ``params``.
    """
    options = mapping_option(getattr(args, "filter_options", None), "--filter-options")
    return make_filter(args.filter, dt=dt, params=params, **options), options


def effects_from_args(args: argparse.Namespace) -> SimEffects:
    """The :class:`SimEffects` of the effect options."""
    from ..sim import SimEffects

    return SimEffects(meas_noise=np.array([args.noise_pos] * 2 + [args.noise_vel] * 2),
                      torque_noise=args.noise_tau, delay=args.delay,
                      delay_mode=args.delay_mode, torque_response=args.torque_response)


def write_run_outputs(out: OutputFolder, params: ModelParams, result: SimResult,
                      summary: dict[str, Any], *, animation: bool, title: str,
                      x_des: ArrayLike | None = None, t_des: ArrayLike | None = None,
                      u_des: ArrayLike | None = None) -> dict[str, Any]:
    """Write ``trajectory.csv``, ``timeseries.png``, ``animation.gif`` and ``result.json``.

    Parameters
    ----------
    out : OutputFolder
        Where the files go.
    params : ModelParams
        The plant (drawn in the animation).
    result : SimResult
        The run.
    summary : dict
        What ``result.json`` holds, with the files added.
    animation : bool
        Draw ``animation.gif`` (else an earlier one is discarded).
    title : str
        Title of the figures.
    x_des, t_des, u_des : array_like, optional
        A reference trajectory drawn with the run: states (M, 4), times (M,) s and torques
        (M, 2) N m.

    Returns
    -------
    dict
        ``summary`` with ``files``, the files' final paths by name.
    """
    from ..io import write_json
    from ..viz import animate, plot_result

    files = {"trajectory": out.final(result.to_csv(out.file("trajectory.csv")))}
    plot_result(result, out.file("timeseries.png"), title=title, x_des=x_des, t_des=t_des,
                u_des=u_des)
    files["timeseries"] = out.final(out.file("timeseries.png"))
    if animation:
        files["animation"] = out.final(animate(params, result.t, result.x,
                                               out.file("animation.gif"), u=result.u,
                                               x_des=x_des, t_des=t_des, title=title))
    else:
        out.discard("animation.gif")
    summary = dict(summary, files=files)
    write_json(out.file("result.json"), summary)
    return summary
