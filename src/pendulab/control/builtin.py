"""Registration of the package's stabilising and commissioning controllers.

They start near the upright (:data:`NEAR_UPRIGHT`), where an LQR has something to
stabilise; the swing-up controllers are registered in :mod:`.swingup`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .._typing import ArrayLike, FloatArray
from ..contracts import Controller
from ..params import ModelParams
from .lqr import LQRController
from .registry import register

if TYPE_CHECKING:
    from .combinators import PointPID

#: Start state of the stabilising controllers: just off the upright (rad, rad/s).
NEAR_UPRIGHT = (np.pi - 0.05, 0.05, 0.0, 0.0)


class ZeroTorque(Controller):
    """Applies no torque (a passive double pendulum)."""

    def __call__(self, t: float, x: ArrayLike) -> FloatArray:
        """Zero torques (2,) whatever ``t`` and ``x``."""
        return np.zeros(2)


@register("zero", "no torque (passive double pendulum)", x0=NEAR_UPRIGHT)
def _zero(params: ModelParams) -> ZeroTorque:
    return ZeroTorque()


@register("lqr", "LQR at the upright (options Q, R, torque_limit)", x0=NEAR_UPRIGHT)
def _lqr(params: ModelParams, Q: ArrayLike = (10.0, 10.0, 1.0, 1.0), R: ArrayLike = 1.0,
         torque_limit: ArrayLike | None = None) -> LQRController:
    return LQRController(params, Q=Q, R=R, torque_limit=torque_limit)


@register("damping", "pure damping u = -kd dq on the active joints (commissioning)",
          x0=NEAR_UPRIGHT)
def _damping(params: ModelParams, kd: ArrayLike = 0.5) -> PointPID:
    from .combinators import PointPID

    return PointPID(np.zeros(4), kp=0.0, kd=kd, torque_limit=params.torque_limit)


@register("pd", "PD to a point (options goal [q1 q2 dq1 dq2], kp, kd; commissioning)",
          x0=NEAR_UPRIGHT)
def _pd(params: ModelParams, goal: Sequence[float] = (0.0, 0.0, 0.0, 0.0), kp: ArrayLike = 5.0,
        kd: ArrayLike = 0.5) -> PointPID:
    from .combinators import PointPID

    return PointPID(np.asarray(goal, dtype=float), kp=kp, kd=kd,
                    torque_limit=params.torque_limit)
