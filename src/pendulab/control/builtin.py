"""Registration of the package's controllers under their CLI names."""

from __future__ import annotations

import numpy as np

from ..contracts import Controller
from .lqr import LQRController
from .registry import register


class ZeroTorque(Controller):
    """Applies no torque (a passive double pendulum)."""

    def __call__(self, t, x):
        return np.zeros(2)


@register("zero", "no torque (passive double pendulum)")
def _zero(params, **options):
    return ZeroTorque()


@register("lqr", "LQR at the upright (options Q, R, torque_limit)")
def _lqr(params, Q=(10.0, 10.0, 1.0, 1.0), R=1.0, torque_limit=None, **options):
    if options:
        raise TypeError(f"unknown options {sorted(options)}")
    return LQRController(params, Q=Q, R=R, torque_limit=torque_limit)


@register("damping", "pure damping u = -kd dq on the active joints (commissioning)")
def _damping(params, kd=0.5, **options):
    from .combinators import PointPID

    if options:
        raise TypeError(f"unknown options {sorted(options)}")
    return PointPID(np.zeros(4), kp=0.0, kd=kd, torque_limit=params.torque_limit)


@register("pd", "PD to a point (options goal [q1 q2 dq1 dq2], kp, kd; commissioning)")
def _pd(params, goal=(0.0, 0.0, 0.0, 0.0), kp=5.0, kd=0.5, **options):
    from .combinators import PointPID

    if options:
        raise TypeError(f"unknown options {sorted(options)}")
    return PointPID(np.asarray(goal, dtype=float), kp=kp, kd=kd,
                    torque_limit=params.torque_limit)
