"""``pendulab rig``: run a controller on the rig, or check the motors.

``--interface virtual`` starts the motor emulator on a python-can virtual bus (hardware in
the loop); any other python-can interface (socketcan, pcan, ...) talks to the real drives.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from .. import params as P
from ..benchmark.judge import rig_judge
from ..benchmark.recordings import load_scored_run
from ..control import Filtered, UprightEstimator
from ..control.registry import RIG_ESTIMATORS, ControllerRecord, controller_record
from ..dynamics.angles import HANGING
from ..errors import OptionError
from ..hardware import (
    DEFAULT_FIRMWARE,
    FIRMWARES,
    CanRig,
    LoopOptions,
    MotorConfig,
    SafetyLimits,
    check_motor_pair,
    emulated_rig,
    get_firmware,
    run,
)
from ..hardware.codec import error_name
from ..hardware.imperfect import ImperfectRig
from ..hardware.safety import RIG_VELOCITY_LIMIT
from ..io import staged, write_json
from .common import (
    Subparsers,
    add_controller_options,
    add_filter_options,
    add_friction_options,
    add_model_options,
    compensation_from_args,
    controller_options,
    filter_from_args,
    floats,
    load_models,
    seed,
)

if TYPE_CHECKING:
    from .._typing import ArrayLike, FloatArray
    from ..dynamics.compensation import FrictionCompensation
    from ..hardware.emulator import MotorEmulator
    from ..hardware.result import RunResult
    from ..sim import SimEffects

#: Exit codes by stop reason (``completed`` is 0).
_EXIT = {"SIGINT": 130, "SIGTERM": 143}
#: Default watchdog (s) with the emulator: a stall of the shared process is not a silent motor.
VIRTUAL_WATCHDOG = 0.25
#: Wait for the enable replies with the emulator (s): its thread shares a loaded machine.
VIRTUAL_ENABLE_TIMEOUT = 1.0
#: Default of --max-overruns with the emulator (a loaded machine makes cycles late).
VIRTUAL_OVERRUNS = 1000


def register(sub: Subparsers) -> None:
    """Add the ``rig`` parser (``run``, ``check``) to ``sub``."""
    parser = sub.add_parser("rig", help="run a controller on the rig or its emulator",
                            description="Run controllers on the two-motor rig over CAN "
                            "('--interface virtual' runs the motor emulator instead).")
    cmd = parser.add_subparsers(dest="rig_command", metavar="ACTION")
    cmd.required = True
    run_p = cmd.add_parser("run", help="run a controller in the real-time loop",
                           description="Run a controller at a fixed rate with safety checks; "
                           "always brake and disable at the end. Writes experiment.csv, "
                           "brake.csv, timing.csv, result.json and timeseries.png to --out.")
    add_model_options(run_p, default_params="design_C.1/model_1.0", default_robot="acrobot")
    add_controller_options(run_p)
    run_p.add_argument("--rate", type=float, default=500.0, help="control rate in Hz "
                       "(100..1000, default %(default)s)")
    run_p.add_argument("--t-final", type=float, default=10.0, help="run length (s)")
    add_filter_options(run_p, help="online filter of the readings before the controller, at "
                       "the control rate (the recording keeps the raw readings)")
    run_p.add_argument("--estimator", choices=("auto",) + RIG_ESTIMATORS, default="auto",
                       help="state estimate of the balance: kalman (a Kalman filter on the "
                       "design model, switched in near the upright, the compensation seeing "
                       "it too), none (the readings), auto (default: the controller's rig "
                       "setting; none with --filter)")
    add_friction_options(run_p)
    _add_connection_options(run_p)
    _add_virtual_options(run_p)
    _add_safety_options(run_p)
    g = run_p.add_argument_group("real time")
    g.add_argument("--realtime-priority", type=int, default=None,
                   help="SCHED_FIFO priority 1..99 (tried; needs CAP_SYS_NICE)")
    g.add_argument("--cpu", type=int, default=None, help="pin the loop to this CPU")
    run_p.add_argument("--no-plot", action="store_true", help="skip timeseries.png")
    run_p.add_argument("--compare", default=None, metavar="FILE",
                       help="a recording (SPEC.md 11 layout, e.g. a real run) to compare with: "
                       "prints both runs' figures and writes sim_vs_real.png")
    run_p.add_argument("--out", required=True, help="output directory")
    run_p.set_defaults(func=_run)

    check = cmd.add_parser("check", help="enable both motors, read them, report, disable")
    check.add_argument("--params", default="design_C.1/model_1.0",
                       help="plant of the emulator (virtual interface only)")
    _add_connection_options(check)
    check.set_defaults(func=_check)


def _add_connection_options(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("motors and bus")
    g.add_argument("--interface", default="virtual",
                   help="python-can interface: virtual (emulator), socketcan, pcan, ... "
                   "(default %(default)s)")
    g.add_argument("--channel", default=None,
                   help="bus channel, e.g. can0 (virtual: a fresh channel)")
    g.add_argument("--bitrate", type=int, default=1_000_000, help="bit/s (default 1 Mbit/s)")
    g.add_argument("--motor-ids", type=int, nargs=2, default=[1, 2], metavar=("SHOULDER", "ELBOW"))
    g.add_argument("--firmware", default=DEFAULT_FIRMWARE,
                   help=f"one of {', '.join(FIRMWARES)} (default %(default)s)")
    g.add_argument("--direction", type=int, nargs=2, default=[1, 1], metavar=("D1", "D2"),
                   help="mounting direction per motor (+1/-1)")
    g.add_argument("--zero-offset", type=float, nargs=2, default=[0.0, 0.0],
                   metavar=("P1", "P2"), help="motor position (rad) at the joint zero")
    g.add_argument("--set-zero", action="store_true",
                   help="declare the current pose the zero (pendulum hanging at rest)")
    g.add_argument("--zero-silence", type=float, default=1.5,
                   help="wait after set-zero (s, default %(default)s)")
    g.add_argument("--reply-timeout", type=float, default=None,
                   help="wait for the replies of a cycle (s, default min(3 ms, 0.9 period))")
    g.add_argument("--x0", type=floats(4), default=None,
                   help="emulator only: initial state 'q1 q2 dq1 dq2' (default: rig run, the "
                   "controller's start state, e.g. [0.1, 0, 0, 0] for pfl; rig check, hanging)")
    g.add_argument("--emulator-latency", type=float, default=1e-4,
                   help="emulator only: reply latency (s)")
    g.add_argument("--seed", type=seed, default=0, help="emulator only: seed of its noise")


#: The virtual rig's imperfections by default, as measured on the real rig (docs/hardware.md,
#: "The virtual rig"): velocity noise 0.05 rad/s, torque noise 0.05 N m, torque response
#: 0.8, no delay beyond the loop's own cycle (see the docs: 6 ms more fails).
VIRTUAL_EFFECTS: dict[str, Any] = {"noise_pos": 0.0, "noise_vel": 0.05, "noise_tau": 0.05,
                                   "delay": 0.0, "delay_mode": "posvel", "torque_response": 0.8}


#: The longest measurement delay of the virtual rig (s).
MAX_VIRTUAL_DELAY = 1.0


def _add_virtual_options(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("virtual rig (--interface virtual only; the effects of "
                                  "simulate, per control cycle)")
    g.add_argument("--noise-pos", type=float, default=None,
                   help=f"position noise std (rad, default {VIRTUAL_EFFECTS['noise_pos']:g})")
    g.add_argument("--noise-vel", type=float, default=None,
                   help=f"velocity noise std (rad/s, default {VIRTUAL_EFFECTS['noise_vel']:g})")
    g.add_argument("--noise-tau", type=float, default=None,
                   help=f"torque noise std (N m, default {VIRTUAL_EFFECTS['noise_tau']:g})")
    g.add_argument("--delay", type=float, default=None,
                   help=f"measurement delay (s, whole cycles; default "
                   f"{VIRTUAL_EFFECTS['delay']:g})")
    g.add_argument("--delay-mode", choices=["posvel", "vel"], default=None,
                   help="delay the full state (posvel, default) or the velocities only")
    g.add_argument("--torque-response", type=float, default=None,
                   help=f"k_resp (1 = ideal, default {VIRTUAL_EFFECTS['torque_response']:g})")
    g.add_argument("--clock", choices=["lockstep", "wall"], default="lockstep",
                   help="lockstep (default): the emulator advances one control period per "
                   "cycle and the loop runs unpaced, so a loaded machine changes nothing; "
                   "wall: the emulator integrates on the wall clock and the loop keeps real "
                   "time (hardware-in-the-loop timing)")
    g.add_argument("--ideal", action="store_true",
                   help="an ideal virtual rig: no noise, delay or torque lag (options given "
                   "still apply); the quantised frames of the emulator remain")


def _virtual_effects(args: argparse.Namespace) -> SimEffects | None:
    """The ``SimEffects`` of the virtual rig, or ``None`` (real interface, ideal and no option)."""
    from ..sim import SimEffects

    given = {k: getattr(args, k) for k in VIRTUAL_EFFECTS if getattr(args, k) is not None}
    if args.interface != "virtual":
        if given or args.ideal:
            flags = ", ".join("--" + k.replace("_", "-") for k in given) or "--ideal"
            raise OptionError(f"{flags}: the virtual rig's effects need --interface virtual")
        return None
    base: dict[str, Any] = \
        {k: (0.0 if k != "torque_response" else 1.0) for k in VIRTUAL_EFFECTS} | \
        {"delay_mode": "posvel"} if args.ideal else dict(VIRTUAL_EFFECTS)
    v = base | given
    if v["delay"] is not None and v["delay"] > MAX_VIRTUAL_DELAY:
        raise OptionError(f"--delay must be at most {MAX_VIRTUAL_DELAY:g} s on the virtual rig, "
                          f"got {v['delay']:g}")
    return SimEffects(meas_noise=np.array([v["noise_pos"]] * 2 + [v["noise_vel"]] * 2),
                      torque_noise=v["noise_tau"], delay=v["delay"], delay_mode=v["delay_mode"],
                      torque_response=v["torque_response"])


def _add_safety_options(parser: argparse.ArgumentParser) -> None:
    d = SafetyLimits()
    g = parser.add_argument_group("safety")
    g.add_argument("--position-limit", type=float, nargs=2, default=list(d.position),
                   metavar=("Q1", "Q2"),
                   help="max |q| per joint (rad; within the motors' position range)")
    g.add_argument("--velocity-limit", type=float, nargs=2, default=None,
                   metavar=("V1", "V2"), help=f"max |dq| per joint (rad/s, default "
                   f"{RIG_VELOCITY_LIMIT:g}, or 90%% of a firmware's smaller velocity range)")
    g.add_argument("--preflight-margin", type=float, default=d.preflight_margin,
                   help="room (fraction) the controller's nominal trajectory must leave to "
                   "every limit before the motors are enabled (default %(default)s)")
    g.add_argument("--strict-torque", action="store_true",
                   help="stop on a torque command beyond the limit instead of clipping it")
    g.add_argument("--watchdog", type=float, default=None,
                   help=f"max time without a reply (s, default {d.watchdog:g}; "
                   f"{VIRTUAL_WATCHDOG:g} on the virtual interface, whose emulator shares "
                   "the machine with the loop)")
    g.add_argument("--max-overruns", type=int, default=None,
                   help=f"max consecutive late cycles (default {d.max_overruns}; "
                   f"{VIRTUAL_OVERRUNS} on the virtual interface, whose emulator integrates on "
                   "the wall clock: a late cycle there is a longer step, not a hazard)")
    g.add_argument("--brake-time", type=float, default=1.0, help="damping brake (s)")
    g.add_argument("--brake-kd", type=float, default=1.0, help="brake damping (N m s/rad)")


def _velocity_limit(args: argparse.Namespace) -> list[float]:
    """``--velocity-limit``, or the default within the firmware's velocity range."""
    if args.velocity_limit is not None:
        return args.velocity_limit
    span = get_firmware(args.firmware).velocity[1]
    return [min(RIG_VELOCITY_LIMIT, 0.9 * span)] * 2


def _motors(args: argparse.Namespace) -> tuple[MotorConfig, MotorConfig]:
    return check_motor_pair(tuple(
        MotorConfig(int(i), args.firmware, int(d), float(z))
        for i, d, z in zip(args.motor_ids, args.direction, args.zero_offset, strict=True)))


@contextlib.contextmanager
def _open_rig(args: argparse.Namespace, plant: P.ModelParams, rate: float | None = None,
              effects: SimEffects | None = None, torque_limit: ArrayLike | None = None,
              lockstep: bool = False,
              ) -> Iterator[tuple[CanRig | ImperfectRig, MotorEmulator | None]]:
    """Yield ``(rig, emulator or None)``; the motors are checked before anything opens.

    The rig is a :class:`CanRig`, or an :class:`ImperfectRig` around one (given
    ``effects``). ``effects`` (virtual interface): the imperfections the rig is seen
    through, with the motors' ``torque_limit`` (2,) N m (default the plant's);
    ``lockstep``: the emulator advances one period per cycle.
    """
    motors = _motors(args)
    period = 1.0 / rate if rate else 0.01
    options = {"reply_timeout": (min(0.003, 0.9 * period) if args.reply_timeout is None
                                 else args.reply_timeout),
               "set_zero": args.set_zero, "zero_silence": args.zero_silence}
    if args.interface == "virtual":
        emulator = {"latency": args.emulator_latency, "seed": args.seed,
                    "zero_silence": min(args.zero_silence, 1.0)}
        options["enable_timeout"] = VIRTUAL_ENABLE_TIMEOUT
        if lockstep:
            emulator["step"] = period
        x0 = list(HANGING) if args.x0 is None else args.x0
        with emulated_rig(plant, motors, x0=x0, channel=args.channel, emulator=emulator,
                          **options) as (can_rig, emu):
            rig: CanRig | ImperfectRig = can_rig
            if effects is not None:
                limit = plant.torque_limit if torque_limit is None else torque_limit
                rig = ImperfectRig(can_rig, effects, period, limit, seed=args.seed)
            yield rig, emu
        return
    rig = CanRig.open(args.interface, args.channel, motors, bitrate=args.bitrate, **options)
    try:
        yield rig, None
    finally:
        if rig.enabled:
            rig.stop()
        rig.close()


def _run(args: argparse.Namespace) -> int:
    plant, model = load_models(args)
    record = controller_record(args.controller)
    design, comp = compensation_from_args(args, model, record)
    ctrl_options = controller_options(args.controller_options)
    # the record's rig settings (never read by the simulation commands), under the user's
    rig_options = record.rig.options_for(design.robot)
    added = record.compensated_options(comp.enabled, rig_options | ctrl_options)
    controller = record.build(design, **(added | rig_options | ctrl_options))
    driven = _driven_plant(plant, controller, comp)
    estimator = _estimator(args, record, design.robot)
    if args.x0 is None:  # the emulator starts where the controller's runs start
        args.x0 = list(record.x0)
    # a compensated passive joint's motor may give its compensation, no more
    limits = SafetyLimits.for_params(
        plant, torque=comp.motor_limits(plant.torque_limit), position=args.position_limit,
        velocity=_velocity_limit(args),
        clip_torque=not args.strict_torque, preflight_margin=args.preflight_margin,
        watchdog=((VIRTUAL_WATCHDOG if args.interface == "virtual" else SafetyLimits.watchdog)
                  if args.watchdog is None else args.watchdog),
        max_overruns=((VIRTUAL_OVERRUNS if args.interface == "virtual" else
                       SafetyLimits.max_overruns) if args.max_overruns is None
                      else args.max_overruns))
    lockstep = args.interface == "virtual" and args.clock == "lockstep"
    options = LoopOptions(rate=args.rate, t_final=args.t_final, brake_time=args.brake_time,
                          brake_kd=args.brake_kd, priority=args.realtime_priority, cpu=args.cpu,
                          pace=not lockstep)
    # the filter's step is the control period: built once the rate is known to be valid
    filt, filter_options = filter_from_args(args, 1.0 / options.rate, design)
    effects = _virtual_effects(args)
    reference = None if args.compare is None else load_scored_run(args.compare)  # checked now
    if args.filter != "none":
        controller = Filtered(controller, filt)
    elif estimator == "kalman":
        controller = UprightEstimator(controller, design, options.period,
                                      **record.rig.estimator_options_for(design.robot))
    meta = {"command": "rig run", "interface": args.interface, "controller_name": args.controller,
            "controller_options": ctrl_options, "rig_settings": record.rig.to_dict(),
            "rig_options": rig_options, "estimator": estimator,
            "filter": args.filter, "filter_options": filter_options,
            "clock": args.clock if args.interface == "virtual" else "wall",
            "designed_on": design.name, "friction_comp": comp.to_dict(),
            "compensated_options": added,
            "drives_passive_joint": driven is not plant,
            "x0_emulator": args.x0 if args.interface == "virtual" else None,
            "virtual_effects": None if effects is None else {
                k: (v.tolist() if isinstance(v, np.ndarray) else v)
                for k, v in effects.to_dict().items()}}

    def announce() -> None:
        print(f"running {args.controller} at {args.rate:g} Hz for {args.t_final:g} s; "
              "Ctrl-C stops (brake, then disable)", flush=True)

    # a run's recording is evidence: kept even if something fails after it was written
    with staged(args.out, keep_on_error=True) as out:
        with _open_rig(args, plant, args.rate, effects, limits.torque,
                       lockstep) as (rig, emulator):
            result = run(rig, controller, limits, options, params=driven, metadata=meta,
                         out=out.stage, on_start=announce, judge=rig_judge(plant, args.t_final),
                         friction_comp=comp)
        if not args.no_plot and result.recording.n > 1:
            _plot(result, out.file("timeseries.png"),
                  f"{args.controller} on the {plant.robot} ({args.interface})")
        else:
            out.discard("timeseries.png")
        comparison = None
        if reference is not None and result.recording.n > 1:
            comparison = _compare(result, reference, plant, args, out.file("sim_vs_real.png"))
            write_json(out.file("comparison.json"), comparison)
    stats = result.stats
    print(f"{result.stop_reason}: {result.message}")
    print(f"  judged: {result.verdict.describe()}" if result.verdict is not None else
          f"  not judged: {result.metadata.get('judge_error')}")
    print(f"  {stats['cycles']} cycles at {_fmt(stats['achieved_rate'], '.1f')} Hz "
          f"(nominal {args.rate:g}), period jitter p99 {_ms(stats['jitter']['p99'])}, "
          f"max {_ms(stats['jitter']['max'])}, overruns {stats['overruns']}")
    print(f"  motors {'disabled' if result.disabled else 'NOT CONFIRMED DISABLED'}; "
          f"files in {out.path}")
    if comparison is not None:
        run_f, ref_f = comparison["run"], comparison["recording"]
        print(f"  compared with {args.compare}:")
        for key, label, fmt in _COMPARED:
            print(f"    {label:<28} {_fmt(run_f[key], fmt):>8} (recording {_fmt(ref_f[key], fmt)})")
    if args.realtime_priority is not None or args.cpu is not None:
        granted = result.metadata["realtime"]
        print(f"  real time: SCHED_FIFO {granted['sched_fifo']}, pinned {granted['cpu']}")
    if result.completed_safely:  # exit 0: completed safely; result.json's "ok" also asks success
        return 0
    return _EXIT.get(result.stop_reason, 1)


def _driven_plant(plant: P.ModelParams, controller: object,
                  comp: FrictionCompensation) -> P.ModelParams:
    """The model the loop drives: ``plant``, or ``plant`` fully actuated for its controller.

    A controller designed with both joints actuated (``robot`` ``"full"``, e.g. the
    community's real acrobot settings of ``tvlqr-community``) on a robot with a passive
    joint drives that joint's motor too, within the motor's limit: the bound of the
    joint's friction compensation (the loop clips the sum). Refused
    (:class:`OptionError`) when that joint's friction is not compensated: its motor then
    gives no torque at all.
    """
    if getattr(controller, "robot", None) != "full" or plant.robot == "full":
        return plant
    passive = [j for j in range(2) if not plant.selection[j]]
    off = [j for j in passive if j not in comp.joints]
    if off:
        raise OptionError(f"the controller drives both joints (designed fully actuated) but "
                          f"joint {off[0] + 1}, passive on the {plant.robot}, is not "
                          "compensated, so its motor gives no torque; use --friction-comp "
                          "auto or both")
    limits = {f"tl{j + 1}": float(comp.limit[j]) for j in passive}
    return plant.replace(actuation="full", **limits)


def _estimator(args: argparse.Namespace, record: ControllerRecord, robot: str) -> str:
    """The estimator of the run (``none`` or ``kalman``) for ``robot``.

    ``--estimator``, or under ``auto`` the record's rig setting, which ``--filter``
    overrides; an explicit estimator together with a filter is refused
    (:class:`OptionError`).
    """
    if args.estimator == "auto":
        return "none" if args.filter != "none" else record.rig.estimator_for(robot)
    if args.estimator != "none" and args.filter != "none":
        raise OptionError(f"--estimator {args.estimator} and --filter {args.filter} both "
                          "filter the readings: give one")
    return args.estimator


#: Figures of a run compared with a recording: key, label, format.
_COMPARED = (("swingup_time", "swing-up time (s)", ".2f"),
             ("score_v2", "v2 score (community, real)", ".3f"),
             ("final_error_last_2s", "mean |q - goal| last 2 s", ".3f"),
             ("torque_std_balancing", "torque std balancing (N m)", ".3f"))


def run_figures(t: FloatArray, x: FloatArray, u: FloatArray, plant: P.ModelParams,
                t_planned: float) -> dict[str, Any]:
    """The figures a rig run is compared by, from ``t`` (n,) s, ``x`` (n, 4), ``u`` (n, 2) N m.

    They are the swing-up time (s) and v2 score (the community's rule, real normalisers),
    the mean wrapped angle error over the last 2 s (rad, the larger joint) and the commanded
    torque's standard deviation while balancing (from 1 s after the swing-up; N m).
    """
    from ..benchmark.judge import judge_run
    from ..dynamics.angles import UPRIGHT, state_error

    v = judge_run(t, x, u, plant, t_planned=t_planned, normalisers="real")
    swing = v.community["swingup_time"] if v.community["success"] else None
    late = t >= t[-1] - 2.0
    err = np.abs(state_error(x[late], UPRIGHT)[:, :2]).mean(axis=0)
    bal = t >= (swing + 1.0 if swing is not None else np.inf)
    active = [j for j in range(2) if plant.selection[j]]
    std = float(np.max(np.std(u[bal][:, active], axis=0))) if bal.sum() > 1 else None
    return {"swingup_time": swing, "score_v2": v.community["score_v2"],
            "final_error_last_2s": float(err.max()), "torque_std_balancing": std}


def _compare(result: RunResult,
             reference: tuple[FloatArray, FloatArray, FloatArray, dict[str, str]],
             plant: P.ModelParams, args: argparse.Namespace, path: Path) -> dict[str, Any]:
    """Figures of the run and of the recording ``reference`` = (t, x, u, columns).

    Also draws ``sim_vs_real.png`` (viz is optional here: a failure only warns).
    """
    cols = cast("dict[str, FloatArray]", result.recording.columns())  # tau_fric aside, no None
    t_ref, x_ref, u_ref, _ = reference
    out = {"file": str(args.compare),
           "run": run_figures(cols["time"], cols["x"], cols["tau_con"], plant, args.t_final),
           "recording": run_figures(t_ref, x_ref, u_ref, plant, args.t_final)}
    try:
        from ..viz import plot_runs_overlay

        plot_runs_overlay([(args.interface, cols["time"], cols["x"], cols["tau_con"]),
                           ("recording", t_ref, x_ref, u_ref)],
                          title=f"{args.controller} on the {plant.robot}: {args.interface} run "
                          f"vs {Path(args.compare).name}", path=path)
    except Exception as exc:  # noqa: BLE001 - the run's data is already on disk
        print(f"pendulab: warning: no sim_vs_real.png ({type(exc).__name__}: {exc})",
              file=sys.stderr)
    return out


def _plot(result: RunResult, path: Path, title: str) -> None:
    """The time-series figure (viz is optional here: a failure only warns)."""
    try:
        from ..viz import plot_timeseries

        cols = cast("dict[str, FloatArray]", result.recording.columns())  # no None used here
        plot_timeseries(cols["time"], cols["x"], cols["u"], u_des=cols["tau_con"],
                        title=title, path=path)
    except Exception as exc:  # noqa: BLE001 - the run's data is already on disk
        print(f"pendulab: warning: no timeseries.png ({type(exc).__name__}: {exc})",
              file=sys.stderr)


def _check(args: argparse.Namespace) -> int:
    plant = P.load(args.params)
    with _open_rig(args, plant) as (opened, _):
        rig = cast(CanRig, opened)  # no effects given: the CanRig itself
        rig.start()
        rig.command(np.zeros(2))
        state = rig.read()
        rig.stop()
    ok = True
    for j, motor in enumerate(rig.motors):
        err = state.error[j]
        ok &= err == 0 and state.age[j] < 1.0
        temp = state.temperature[j]
        print(f"joint {j + 1}: motor {motor.motor_id} ({motor.firmware.name}, sign "
              f"{motor.sign:+d}): q = {state.x[j]:+.4f} rad, dq = {state.x[2 + j]:+.3f} rad/s, "
              f"tau = {state.tau[j]:+.3f} N m, "
              f"temperature {'n/a' if math.isnan(temp) else f'{temp:.0f} C'}, "
              f"error {err} ({error_name(err)})")
    print(f"disable confirmed: {rig.disable_confirmed}")
    return 0 if ok and all(rig.disable_confirmed) else 1


def _fmt(value: float | None, spec: str) -> str:
    return "n/a" if value is None else format(value, spec)


def _ms(value: float | None) -> str:
    return "n/a" if value is None else f"{value * 1e3:.3f} ms"
