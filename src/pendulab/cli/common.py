"""Options shared by several commands and writing of the standard result files."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np

from ..errors import OptionError, PendulabError
from ..filters import available_filters, make_filter

__all__ = ["add_model_options", "add_effect_options", "add_filter_options", "effects_from_args",
           "filter_from_args", "floats", "load_models", "mapping_option", "out_dir",
           "write_run_outputs"]


def floats(n: int | None = None):
    """argparse type: comma- or space-separated numbers, optionally exactly ``n`` of them."""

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


def add_model_options(parser: argparse.ArgumentParser, default_params: str = "M2",
                      default_robot: str = "acrobot",
                      torque_limit_default: str = "the set's") -> None:
    parser.add_argument("--params", default=default_params,
                        help="plant parameter set or YAML path (default %(default)s)")
    parser.add_argument("--robot", default=default_robot,
                        choices=["acrobot", "pendubot", "full"], help="actuation")
    parser.add_argument("--torque-limit", type=float, default=None,
                        help="torque limit of the active joint(s) in N m (default: "
                        f"{torque_limit_default})")
    parser.add_argument("--controller-params", default=None,
                        help="design model of the controller (default: the plant)")


def load_models(args, torque_limit="args"):
    """The plant (``--params``) and the controller's model (``--controller-params``, default
    the plant), for ``--robot`` and the torque limit (default ``--torque-limit``)."""
    from .. import params as P

    limit = args.torque_limit if torque_limit == "args" else torque_limit
    variant = getattr(args, "variant", None)  # applies to both models
    plant = P.load(args.params, robot=args.robot, torque_limit=limit, variant=variant)
    if getattr(args, "controller_params", None) is None:
        return plant, plant
    return plant, P.load(args.controller_params, robot=args.robot, torque_limit=limit,
                         variant=variant)


def add_effect_options(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("realistic effects")
    g.add_argument("--noise-pos", type=float, default=0.0, help="position noise std (rad)")
    g.add_argument("--noise-vel", type=float, default=0.0, help="velocity noise std (rad/s)")
    g.add_argument("--noise-tau", type=float, default=0.0, help="torque noise std (N m)")
    g.add_argument("--delay", type=float, default=0.0, help="measurement delay (s)")
    g.add_argument("--delay-mode", choices=["posvel", "vel"], default="posvel")
    g.add_argument("--torque-response", type=float, default=1.0, help="k_resp (1 = ideal)")
    add_filter_options(g)
    g.add_argument("--seed", type=int, default=0, help="seed of all randomness")


def add_filter_options(parser, help: str = "online filter before the controller") -> None:
    """``--filter NAME`` (a registered filter) and ``--filter-options MAPPING``."""
    parser.add_argument("--filter", choices=available_filters(), default="none", help=help)
    parser.add_argument("--filter-options", default=None, metavar="MAPPING",
                        help="options of the filter as a JSON or YAML mapping, e.g. "
                        "'{\"alpha\": [1, 1, 0.2, 0.2]}' (lowpass) or "
                        "'{\"R_meas\": [1e-6, 1e-6, 0.0025, 0.0025]}' (kalman, ukf)")


def mapping_option(text: str | None, flag: str) -> dict:
    """The mapping of a JSON or YAML option value (``{}`` for none), or an
    :class:`OptionError` naming ``flag``."""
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


def filter_from_args(args, dt: float, params) -> tuple[object, dict]:
    """``(filter, options)``: the filter of ``--filter`` with the options of
    ``--filter-options`` for the step ``dt`` (s) on the model ``params``."""
    options = mapping_option(getattr(args, "filter_options", None), "--filter-options")
    return make_filter(args.filter, dt=dt, params=params, **options), options


def effects_from_args(args):
    """The :class:`SimEffects` of the effect options."""
    from ..sim import SimEffects

    return SimEffects(meas_noise=[args.noise_pos] * 2 + [args.noise_vel] * 2,
                      torque_noise=args.noise_tau, delay=args.delay,
                      delay_mode=args.delay_mode, torque_response=args.torque_response)


def out_dir(path: str) -> Path:
    """The output directory ``--out``, created if needed (checked before any work)."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise OptionError(f"--out {out} exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OptionError(f"--out {out}: cannot create the directory ({exc.strerror})") from None
    if not os.access(out, os.W_OK):
        raise OptionError(f"--out {out}: the directory is not writable")
    return out


def write_run_outputs(out: Path, params, result, summary: dict, *, animation: bool,
                      title: str, x_des=None, t_des=None, u_des=None) -> dict:
    """Write ``trajectory.csv``, ``timeseries.png``, ``animation.gif`` (optional) and
    ``result.json``."""
    from ..io import discard, write_json
    from ..viz import animate, plot_result

    files = {"trajectory": str(result.to_csv(out / "trajectory.csv"))}
    plot_result(result, out / "timeseries.png", title=title, x_des=x_des, t_des=t_des,
                u_des=u_des)
    files["timeseries"] = str(out / "timeseries.png")
    if animation:
        files["animation"] = str(animate(params, result.t, result.x, out / "animation.gif",
                                         title=title))
    else:
        discard(out, "animation.gif")
    summary = dict(summary, files=files)
    write_json(out / "result.json", summary)
    return summary
