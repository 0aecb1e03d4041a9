"""The excitation run: PD plus feed-forward tracking of a reference, recorded for sys-id.

In simulation (:func:`tracking_run`) the fully actuated plant tracks the reference with
:class:`~pendulab.control.combinators.TrajectoryPID` (feed-forward from the inverse
dynamics of a nominal model), and the run is recorded in the experiment layout of SPEC.md 11
(``time, pos*, vel*, pos_meas*, vel_meas*, pos_des*, vel_des*, tau_con*, tau_meas*,
tau_des*``) at the control rate, through the motor's quantisation. On the rig the same
reference and gains go to the hardware loop.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.combinators import TrajectoryPID
from ..errors import OptionError
from ..io import write_csv
from ..params import ModelParams
from ..sim import SimEffects, make_rng, simulate, whole_steps
from .recording import Recording
from .reference import Reference
from .synthetic import AK80_6_V2, Quantisation

if TYPE_CHECKING:
    from .._typing import ArrayLike, FloatArray, PathLike, SeedLike

__all__ = ["TrackingRun", "tracking_run", "DEFAULT_KP", "DEFAULT_KD"]

#: Default PD gains per joint (N m/rad, N m s/rad): the feed-forward does most of the work.
DEFAULT_KP = (10.0, 10.0)
DEFAULT_KD = (0.5, 0.5)


@dataclass
class TrackingRun:
    """A recorded tracking run and its settings ``meta``.

    ``columns`` are in the SPEC.md 11 layout: groups ``time`` (n,) s, ``x``, ``x_meas``,
    ``x_des`` (n, 4) rad, rad/s, ``tau_con``, ``tau_meas``, ``tau_des`` (n, 2) N m.
    """

    columns: dict[str, FloatArray]
    meta: dict[str, Any]

    def to_csv(self, path: PathLike) -> Path:
        """Write the experiment CSV (loads with :func:`~pendulab.sysid.load_recording`)."""
        return write_csv(path, self.columns)

    def recording(self, torque: str = "measured") -> Recording:
        """The run as a :class:`Recording` of measured states and ``torque``."""
        tau = self.columns["tau_meas" if torque == "measured" else "tau_con"]
        x = self.columns["x_meas"]
        return Recording(self.columns["time"], x[:, :2], x[:, 2:], tau, name="tracking run",
                         torque=torque)

    @property
    def tracking_error(self) -> FloatArray:
        """RMS of ``x - x_des`` over the run, (4,) rad and rad/s."""
        err = self.columns["x"] - self.columns["x_des"]
        return np.sqrt((err ** 2).mean(axis=0))


def tracking_run(params: ModelParams, reference: Reference, *, duration: float | None = None,
                 dt: float = 0.001, control_dt: float = 0.002,
                 kp: ArrayLike = DEFAULT_KP, kd: ArrayLike = DEFAULT_KD,
                 model: ModelParams | None = None, vel_noise: float = 0.0,
                 tau_noise: float = 0.0, quantisation: Quantisation | None = AK80_6_V2,
                 seed: SeedLike | np.random.Generator = None) -> TrackingRun:
    """Simulate the fully actuated plant ``params`` tracking ``reference`` and record it.

    Parameters
    ----------
    params : ModelParams
        The plant, fully actuated (``robot='full'``).
    reference : Reference
        The motion to track.
    duration : float, optional
        Length in s (default the reference's ``duration``; periodic references repeat).
    dt, control_dt : float
        Integration and control periods in s (the recording is at the control rate).
    kp, kd : float or array_like, shape (2,)
        PD gains per joint (N m/rad, N m s/rad).
    model : ModelParams, optional
        Nominal model of the feed-forward (default ``params``).
    vel_noise : float
        Std of the velocity measurement noise (rad/s) seen by controller and recorder.
    tau_noise : float
        Std of the noise of the motor-reported torque ``tau_meas`` (N m).
    quantisation : Quantisation or None
        Resolution of the recorded signals (``None``: exact).
    seed : int, SeedSequence, Generator or None
        The same seed gives the same run.
    """
    if params.robot != "full":
        raise OptionError(f"the excitation run needs both joints actuated; params is a "
                          f"{params.robot} (load it with robot='full')")
    length = reference.duration if duration is None else float(duration)
    whole_steps(length, control_dt, "the run length")
    rng = make_rng(seed)
    sim_rng, rec_rng = rng.spawn(2)
    nominal = reference.sample(model or params, control_dt, length)
    controller = TrajectoryPID(nominal["time"], nominal["x"], nominal["u"], kp=kp, kd=kd)
    effects = SimEffects(meas_noise=np.array([0.0, 0.0, vel_noise, vel_noise]))
    result = simulate(params, controller, nominal["x"][0], length, dt, control_dt=control_dt,
                      effects=effects, seed=sim_rng)
    k = whole_steps(control_dt, dt, "control_dt")
    rows = slice(None, None, k)
    x_meas = result.x_meas[rows]
    tau_meas = result.u[rows] + tau_noise * rec_rng.standard_normal(result.u[rows].shape)
    if quantisation is not None:
        q, dq, tau_meas = quantisation.apply(x_meas[:, :2], x_meas[:, 2:], tau_meas)
        x_meas = np.hstack([q, dq])
    columns = {"time": result.t[rows], "x": result.x[rows], "x_meas": x_meas,
               "x_des": nominal["x"], "tau_con": result.u_con[rows], "tau_meas": tau_meas,
               "tau_des": nominal["u"]}
    meta = {"params": params.name, "model": (model or params).name, "duration": length,
            "dt": dt, "control_dt": control_dt, "kp": np.broadcast_to(kp, 2).tolist(),
            "kd": np.broadcast_to(kd, 2).tolist(), "vel_noise": vel_noise,
            "tau_noise": tau_noise, "quantised": quantisation is not None,
            "seed": seed if isinstance(seed, int) else None}
    return TrackingRun(columns, meta)
