"""The balance's state estimate on a rig: a Kalman filter switched in near the upright.

A rig reads noisy, quantised velocities; a balancing LQR's velocity gains turn them into
torque noise (docs/hardware.md, "The acrobot's balance on the virtual rig"). A practitioner
therefore estimates the state while balancing: :class:`UprightEstimator` passes the
readings through unchanged during the swing-up and, from the first reading within ``box``
of the upright on (latched), feeds the controller the estimate of a steady-state
:class:`~pendulab.filters.KalmanFilter` on the design model linearised at the upright, with
the controller's own previous torque as input. The rig loop's friction compensation sees
that estimate too (:attr:`UprightEstimator.estimate`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .._typing import ArrayLike, ControllerLike
from ..dynamics.angles import UPRIGHT
from ..errors import OptionError
from ..filters.online import KalmanFilter
from ..params import ModelParams
from .combinators import Filtered, StateInBox

__all__ = ["UprightEstimator", "ESTIMATOR_BOX", "RIG_R_MEAS", "RIG_Q_PROC"]

#: Where the estimate takes over: ``|wrapped x - upright| < box`` (rad, rad/s).
ESTIMATOR_BOX = (0.2, 0.2, 2.0, 2.0)
#: Measurement variances of the AK80-6 rig (rad^2, (rad/s)^2): the position quantum
#: (0.38 mrad, uniform: q^2 / 12) and the velocity noise 0.05 rad/s plus its quantum.
RIG_R_MEAS = (1.2e-8, 1.2e-8, 2.6e-3, 2.6e-3)
#: Process noise per control step (the model's errors: torque noise and lag, friction
#: left over by the compensation); velocities (rad/s)^2, positions almost none.
RIG_Q_PROC = (1e-8, 1e-8, 1e-5, 1e-5)


class UprightEstimator(Filtered):
    """``controller`` fed a Kalman estimate of the state near the upright.

    Parameters
    ----------
    controller : the controller (any ``reset()``, ``__call__(t, x) -> u (2,)``).
    params : the design model (friction-free when the rig compensates friction).
    dt : the control period (s), the filter's step.
    box : (4,) the estimate starts at the first reading with ``|wrapped x - upright| <
        box`` (rad, rad/s) and stays on (the handover of the estimate).
    R_meas, Q_proc : (4,) the filter's measurement and process noise variances
        (:class:`~pendulab.filters.KalmanFilter`).

    Attributes: ``estimate`` (4,) the last estimate (``None`` before the estimate is on:
    the reading is used), ``switch_time`` (s) when it came on (:class:`Filtered` with the
    start condition :class:`StateInBox`).
    """

    def __init__(self, controller: ControllerLike, params: ModelParams, dt: float,
                 box: ArrayLike = ESTIMATOR_BOX, R_meas: Sequence[float] = RIG_R_MEAS,
                 Q_proc: Sequence[float] = RIG_Q_PROC) -> None:
        if not (np.isfinite(dt) and dt > 0):
            raise OptionError(f"the estimator's step dt must be positive, got {dt}")
        box_arr = np.broadcast_to(np.asarray(box, dtype=np.float64), (4,)).copy()
        if not np.all(box_arr > 0):
            raise OptionError(f"the estimator's box must be 4 positive numbers, got "
                              f"{box_arr.tolist()}")
        self.box, self.dt = box_arr, float(dt)
        self.R_meas, self.Q_proc = tuple(map(float, R_meas)), tuple(map(float, Q_proc))
        super().__init__(controller, KalmanFilter(params, dt, R_meas, Q_proc, x_lin=UPRIGHT),
                         start=StateInBox(UPRIGHT, box_arr))
        self.robot = self.robot or params.robot

    def describe(self) -> dict[str, Any]:
        """The estimator's settings and the wrapped controller (for run metadata)."""
        inner = getattr(self.controller, "describe", None)
        return {"estimator": "kalman", "box": self.box.tolist(), "dt": self.dt,
                "R_meas": list(self.R_meas), "Q_proc": list(self.Q_proc),
                "switch_time": self.switch_time,
                "controller": type(self.controller).__qualname__,
                **({"details": inner()} if callable(inner) else {})}
