"""The simulated rig: the :class:`~pendulab.contracts.Rig` protocol on the pendulum model.

Each :meth:`SimulatedRig.command` holds the command for one control period ``dt`` of
simulated time, during which both drives apply their impedance law
(:func:`~pendulab.hardware.drive.impedance_torque`) at every integration substep
(:func:`advance_drives`, shared with the motor emulator). Both motors act on the pendulum
whatever the robot: the passive joint's motor is commanded zero torque (its limit is 0),
but it brakes like the real one.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

from .._typing import ArrayLike, SeedLike
from ..contracts import RigRanges, RigState, command_array
from ..dynamics.angles import HANGING
from ..dynamics.integrators import method_id, step_by_id
from ..errors import OptionError
from ..params import ModelParams
from .drive import impedance_torque

__all__ = ["SimulatedRig", "advance_drives", "DRIVE_ROWS"]

#: Rows of the (6, 2) drive array of :func:`advance_drives` (joint frame).
DRIVE_ROWS = ("kp", "kd", "q_des", "dq_des", "tau_ff", "tau_max")


@numba.njit(cache=True, nogil=True)
def advance_drives(method, pv, x, drive, duration, dt_max):
    """Integrate ``x`` (4,) in place for ``duration`` s under the drives' impedance laws.

    ``drive`` (6, 2): rows :data:`DRIVE_ROWS` per joint (``tau_max = 0``: drive off).
    Substeps of at most ``dt_max`` s with integrator ``method`` (see ``step_by_id``),
    the law's torque held over each. Returns the torques (2,) applied at the end (N m).
    """
    s = (x[0], x[1], x[2], x[3])
    n = int(np.ceil(duration / dt_max)) if duration > 0 else 0
    h = duration / n if n > 0 else 0.0
    for _ in range(n):
        u1 = impedance_torque(drive[0, 0], drive[1, 0], drive[2, 0], drive[3, 0], drive[4, 0],
                              s[0], s[2], drive[5, 0])
        u2 = impedance_torque(drive[0, 1], drive[1, 1], drive[2, 1], drive[3, 1], drive[4, 1],
                              s[1], s[3], drive[5, 1])
        s = step_by_id(method, pv, s, (u1, u2), h)
    x[0], x[1], x[2], x[3] = s
    out = np.empty(2)
    for j in range(2):
        out[j] = impedance_torque(drive[0, j], drive[1, j], drive[2, j], drive[3, j],
                                  drive[4, j], s[j], s[2 + j], drive[5, j])
    return out


class SimulatedRig:
    """The pendulum ``params`` behind the rig protocol, in lockstep with the loop.

    ``x0`` (4,) initial state, ``dt`` (s) simulated time per command (the loop's period),
    ``dt_sim`` (s) the largest integration substep, ``torque_range`` (N m) the drives'
    clip, ``noise`` (4,) standard deviations of the readings (rad, rad/s) drawn from
    ``rng`` (a Generator or seed). ``ranges`` are the bounds reported to the loop.
    """

    def __init__(self, params: ModelParams, x0: ArrayLike = HANGING, dt: float = 0.002, *,
                 integrator: str = "rk4", dt_sim: float = 1e-4, torque_range: float = 12.0,
                 noise: ArrayLike | None = None, rng: np.random.Generator | SeedLike = 0,
                 ranges: RigRanges | None = None) -> None:
        for name, value in (("dt", dt), ("dt_sim", dt_sim), ("torque_range", torque_range)):
            if not (np.isfinite(value) and value > 0):
                raise OptionError(f"{name} must be positive, got {value}")
        self.params = params
        self._pv = params.plant_array()
        self._method = method_id(integrator)
        self.integrator = integrator
        self.dt, self.dt_sim, self.torque_range = float(dt), float(dt_sim), float(torque_range)
        self.x = np.array(x0, dtype=np.float64).reshape(4)
        self.noise = np.zeros(4) if noise is None else np.broadcast_to(
            np.asarray(noise, dtype=np.float64), (4,)).copy()
        self._rng = np.random.default_rng(rng)
        self._ranges = ranges or RigRanges(torque=(torque_range, torque_range))
        self._drive = np.zeros((6, 2))
        self._tau = np.zeros(2)
        self.t = 0.0
        self.disable_confirmed = [False, False]

    def start(self) -> RigState:
        """Enable the drives (zero torque) and return the first reading."""
        self._drive[:] = 0.0
        self._drive[5] = self.torque_range
        self.disable_confirmed = [False, False]
        return self.read()

    def read(self) -> RigState:
        """The state (plus noise) at the simulated time ``t``."""
        x = self.x + self.noise * self._rng.standard_normal(4) if self.noise.any() else self.x
        stamp = np.full(2, self.t)
        return RigState(x.copy(), self._tau.copy(), stamp, stamp.copy())

    def command(self, tau: ArrayLike, kp: ArrayLike = 0.0, kd: ArrayLike = 0.0,
                q_des: ArrayLike = 0.0, dq_des: ArrayLike = 0.0) -> None:
        """Apply the impedance command for ``dt`` s of simulated time.

        Scalars or (2,) (joint frame): N m, N m/rad, N m s/rad, rad, rad/s.
        """
        cmd = command_array(tau, kp, kd, q_des, dq_des)
        self._drive[0], self._drive[1] = cmd[1], cmd[2]
        self._drive[2], self._drive[3], self._drive[4] = cmd[3], cmd[4], cmd[0]
        self._tau = advance_drives(self._method, self._pv, self.x, self._drive, self.dt,
                                   self.dt_sim)
        self.t += self.dt

    def stop(self) -> None:
        """Zero torque and disable."""
        self._drive[:] = 0.0
        self._tau = np.zeros(2)
        self.disable_confirmed = [True, True]

    def ranges(self) -> RigRanges:
        """The bounds given at construction (default: only the drives' torque range)."""
        return self._ranges

    def describe(self) -> dict[str, Any]:
        """Metadata for the run record."""
        return {"rig": "simulated", "params": self.params.name, "dt": self.dt,
                "dt_sim": self.dt_sim, "integrator": self.integrator,
                "noise": self.noise.tolist(), "torque_range": self.torque_range}
