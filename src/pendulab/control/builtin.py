"""Registration of the package's controllers under their CLI names."""

from __future__ import annotations

import numpy as np

from .base import Controller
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
