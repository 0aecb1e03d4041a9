"""``pendulab sysid``: excitation trajectories, parameter fits and friction identification."""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from .. import params as P
from .. import sysid
from ..errors import OptionError
from ..io import staged, write_json
from .common import Subparsers, floats, seed


def register(sub: Subparsers) -> None:
    """Add the ``sysid`` parser (``excite``, ``fit``, ``friction``) to ``sub``."""
    parser = sub.add_parser("sysid", help="system identification: excite, fit, friction",
                            description="System identification of the double pendulum "
                            "(SPEC.md 6). See docs/sysid.md.")
    cmd = parser.add_subparsers(dest="sysid_command", metavar="ACTION")
    cmd.required = True
    _register_excite(cmd)
    _register_fit(cmd)
    _register_friction(cmd)


def _register_excite(cmd: Subparsers) -> None:
    p = cmd.add_parser("excite", help="design an excitation trajectory (and simulate its run)",
                       description="Optimise a Fourier excitation within limits and write "
                       "excitation.csv (pos/vel/acc/tau), excitation.png and result.json; "
                       "--track also simulates the PD + feed-forward run into recording.csv.")
    p.add_argument("--params", default="M1", help="nominal model (default %(default)s)")
    p.add_argument("--period", type=float, default=10.0, help="period in s (default 10)")
    p.add_argument("--harmonics", type=int, default=5, help="number of harmonics (default 5)")
    p.add_argument("--q-max", type=floats(), default=[1.5, 2.0],
                   help="|q| limits in rad, one or one per joint (default 1.5,2)")
    p.add_argument("--dq-max", type=floats(), default=[6.0, 10.0],
                   help="|dq| limits in rad/s (default 6,10)")
    p.add_argument("--tau-max", type=floats(), default=None,
                   help="|tau| limits in N m (default half the model's torque limits)")
    p.add_argument("--free", default=None, help="parameters to excite (default all but m2)")
    p.add_argument("--criterion", choices=sysid.CRITERIA, default="relative")
    p.add_argument("--repeats", type=int, default=1, help="periods written to the CSV")
    p.add_argument("--dt", type=float, default=0.002, help="CSV time step (s)")
    p.add_argument("--seed", type=seed, default=0, help="seed of the initial coefficients")
    p.add_argument("--starts", type=int, default=3,
                   help="random starts of the optimiser, the best is kept (default 3)")
    p.add_argument("--track", action="store_true", help="simulate the tracking run")
    p.add_argument("--plant", default=None, help="simulated plant for --track (default --params)")
    p.add_argument("--noise-vel", type=float, default=0.05, help="velocity noise of --track")
    p.add_argument("--noise-tau", type=float, default=0.05, help="torque noise of --track")
    p.add_argument("--out", required=True, help="output directory")
    p.set_defaults(func=_excite)


def _parse_fixed(items: list[str] | None) -> dict[str, float | None]:
    """``["m2", "cf1=0.09"]`` -> ``{"m2": None, "cf1": 0.09}`` (None: the base's value)."""
    out: dict[str, float | None] = {}
    for item in items or []:
        for part in item.replace(",", " ").split():
            key, _, value = part.partition("=")
            try:
                out[key] = float(value) if value else None
            except ValueError:
                raise OptionError(f"--fixed {part}: expected KEY or KEY=NUMBER") from None
    sysid.parse_keys(list(out), "fixed parameters")
    return out


def _register_fit(cmd: Subparsers) -> None:
    p = cmd.add_parser("fit", help="fit composed parameters to recordings",
                       description="Preprocess recordings (community CSV layout), fit the free "
                       "composed parameters and write result.json, model.yml, torque_fit.png "
                       "and torque_scatter.png.")
    p.add_argument("data", nargs="+", help="recording CSV files")
    p.add_argument("--base", default="M1", help="base model: l1, l2, g, gr and fixed values")
    p.add_argument("--free", default=None,
                   help="free parameters, e.g. 'm1r1 m2r2 I1 I2 Ir' (default: all but m2 "
                   "and the --fixed ones)")
    p.add_argument("--fixed", action="append", metavar="KEY[=VALUE]",
                   help="fix parameters (at the base's value or VALUE); repeatable")
    p.add_argument("--torque", choices=sorted(sysid.TORQUE_SOURCES), default="measured")
    _add_preprocess_options(p)
    p.add_argument("--block", type=float, default=1.0,
                   help="block length (s) of the robust standard errors (0: independent)")
    p.add_argument("--out", required=True, help="output directory")
    p.set_defaults(func=_fit)


def _register_friction(cmd: Subparsers) -> None:
    p = cmd.add_parser("friction", help="friction from constant-velocity segments",
                       description="Identify b and cf per joint from the constant-velocity "
                       "parts of recordings; writes result.json and friction.png.")
    p.add_argument("data", nargs="+", help="recording CSV files")
    p.add_argument("--base", default="M1", help="rigid-body model subtracted from the torque")
    p.add_argument("--joints", type=int, nargs="+", choices=[1, 2], default=[1, 2])
    p.add_argument("--torque", choices=sorted(sysid.TORQUE_SOURCES), default="measured")
    p.add_argument("--min-speed", type=float, default=0.1, help="rad/s")
    p.add_argument("--max-acc", type=float, default=0.5, help="rad/s^2")
    p.add_argument("--min-duration", type=float, default=0.5, help="s")
    _add_preprocess_options(p)
    p.add_argument("--out", required=True, help="output directory")
    p.set_defaults(func=_friction)


def _add_preprocess_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("preprocessing")
    g.add_argument("--cutoff", type=float, default=sysid.DEFAULT_CUTOFF,
                   help="zero-phase Butterworth cutoff in Hz (default %(default)s)")
    g.add_argument("--acc-cutoff", type=float, default=None, help="cutoff of accelerations")
    g.add_argument("--fs", type=float, default=None, help="resampling rate in Hz")
    g.add_argument("--trim", type=float, default=None, help="s trimmed at each end")


def _load_data(args: argparse.Namespace) -> sysid.SysIdData:
    recs = sysid.load_recordings(args.data, torque=args.torque)
    return sysid.preprocess(recs, cutoff=args.cutoff, acc_cutoff=args.acc_cutoff, fs=args.fs,
                            trim=args.trim)


def _excite(args: argparse.Namespace) -> int:
    from ..viz import plot_timeseries

    model = P.load(args.params, robot="full")
    plant = model if args.plant is None else P.load(args.plant, robot="full")
    free = sysid.DEFAULT_FREE if args.free is None else sysid.parse_keys(args.free)
    with staged(args.out) as out:
        design = sysid.design_excitation(
            model, period=args.period, harmonics=args.harmonics, q_max=args.q_max,
            dq_max=args.dq_max, tau_max=args.tau_max, free=free, criterion=args.criterion,
            seed=args.seed, starts=args.starts)
        traj = design.trajectory
        duration = _repeats(args.repeats) * traj.period
        cols = traj.sample(model, args.dt, duration)
        files = {"excitation": out.final(traj.to_csv(out.file("excitation.csv"), model,
                                                     args.dt, duration))}
        plot_timeseries(cols["time"], cols["x"], cols["u"], title="excitation trajectory",
                        path=out.file("excitation.png"))
        files["plot"] = out.final(out.file("excitation.png"))
        summary = {"command": "sysid excite", "params": args.params, **design.to_dict(),
                   "repeats": args.repeats, "dt": args.dt}
        if args.track:
            from ..sysid.tracking import tracking_run

            run = tracking_run(plant, traj, duration=duration, model=model,
                               vel_noise=args.noise_vel, tau_noise=args.noise_tau,
                               seed=args.seed)
            files["recording"] = out.final(run.to_csv(out.file("recording.csv")))
            summary["tracking"] = run.meta | {"rms_tracking_error": run.tracking_error}
        else:
            out.discard("recording.csv")
        write_json(out.file("result.json"), summary | {"files": files})
    print(f"excitation: condition number {design.condition_number:.3g}, peaks "
          f"q {design.peaks['q']}, dq {design.peaks['dq']}, tau {design.peaks['tau']}; "
          f"results in {out.path}/")
    return 0


def _repeats(n: int) -> int:
    if n < 1:
        raise OptionError(f"--repeats must be at least 1, got {n}")
    return n


def _fit(args: argparse.Namespace) -> int:
    from ..viz.sysid import plot_torque_fit, plot_torque_scatter

    base = P.load(args.base, robot="full")
    fixed = _parse_fixed(args.fixed)
    free: Sequence[str]
    if args.free is None:
        free = [k for k in sysid.DEFAULT_FREE if k not in fixed]
    else:
        free = sysid.parse_keys(args.free, "free parameters")
    with staged(args.out) as out:
        data = _load_data(args)
        result = sysid.fit(data, base, free, fixed=fixed, block=args.block)
        if result.params is None:  # no valid model: an earlier fit's model.yml must not stay
            out.discard("model.yml")
            files = {}
        else:
            files = {"model": out.final(result.to_yaml(out.file("model.yml")))}
        plot_torque_fit(result, out.file("torque_fit.png"),
                        title=f"sysid on {len(args.data)} file(s)")
        plot_torque_scatter(result, out.file("torque_scatter.png"))
        files |= {"torque_fit": out.final(out.file("torque_fit.png")),
                  "torque_scatter": out.final(out.file("torque_scatter.png"))}
        base_fit = sysid.evaluate(data, base)
        summary = {"command": "sysid fit", **result.to_dict(),
                   "comparison_with_base": result.compare(base),
                   "base_rmse": {"joint1": base_fit["rmse"][0], "joint2": base_fit["rmse"][1]},
                   "files": files}
        write_json(out.file("result.json"), summary)
    print(result.summary())
    print(f"base model {args.base}: RMSE {base_fit['rmse'][0]:.4f}, {base_fit['rmse'][1]:.4f} "
          f"N m on the same data; results in {out.path}/")
    return 0


def _friction(args: argparse.Namespace) -> int:
    from ..viz.sysid import plot_friction

    base = P.load(args.base, robot="full")
    with staged(args.out) as out:
        data = _load_data(args)
        fr = sysid.identify_friction(data, base, joints=tuple(j - 1 for j in args.joints),
                                     min_speed=args.min_speed, max_acc=args.max_acc,
                                     min_duration=args.min_duration)
        plot_friction(fr, out.file("friction.png"))
        write_json(out.file("result.json"),
                   {"command": "sysid friction", "base": args.base, **fr.to_dict(),
                    "values": fr.values(),
                    "files": {"friction": out.final(out.file("friction.png"))}})
    for key, value in fr.values().items():
        print(f"{key} = {value:.5g}")
    print(f"results in {out.path}/")
    return 0
