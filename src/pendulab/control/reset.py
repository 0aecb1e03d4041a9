"""The community's v3 reset (a PID to a random configuration) as a controller, and its ends.

:class:`ResetPID` is the reset the v3 board runs (``pendulab.benchmark.performance``);
:func:`reset_end` integrates it on a model without the simulator (the plan library of
``library-tvlqr`` starts where it leaves the pendulum, :mod:`pendulab.control.library`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .. import params as P
from .._typing import ArrayLike, FloatArray
from ..contracts import Controller, as_state
from ..dynamics import gravity_vector
from ..dynamics.angles import wrap_to_pi
from ..dynamics.integrators import method_id, step_by_id

__all__ = ["ResetPID", "reset_end"]


class ResetPID(Controller):
    """The community's v3 reset: PID on both joints to ``target`` (2,) rad.

    Plus gravity compensation of ``params``, at the fixed step ``dt`` (s), with ``gains``
    ``(kp, ki, kd)``. With ``e_k = wrap(target - q_k)``: ``P = kp e_k``,
    ``I = ki dt sum_{i<=k} e_i``, ``D = kd (e_k - e_{k-1}) / dt`` from the third call on (0
    before); the PID part is clipped to ``limit`` (N m), then ``-G(q)`` is added and the sum
    clipped again.
    """

    def __init__(self, target: ArrayLike, gains: Sequence[float], params: P.ModelParams,
                 dt: float, limit: float) -> None:
        self.target = np.asarray(target, dtype=np.float64)
        self.kp, self.ki, self.kd = (float(g) for g in gains)
        self.params, self.dt, self.limit = params, float(dt), float(limit)
        self.reset()

    def reset(self) -> None:
        """Forget the error history (the integral and the derivative start again)."""
        self._errors: list[FloatArray] = []

    def __call__(self, t: float, x: ArrayLike) -> FloatArray:
        """The torques (2,) (N m) in the state ``x`` (4,) (rad, rad/s); ``t`` is unused."""
        x = as_state(x)
        e = wrap_to_pi(self.target - x[:2])
        self._errors.append(e)
        integral = self.ki * np.sum(self._errors, axis=0) * self.dt
        deriv = (self.kd * (e - self._errors[-2]) / self.dt if len(self._errors) > 2
                 else np.zeros(2))
        pid = np.clip(self.kp * e + integral + deriv, -self.limit, self.limit)
        return np.clip(pid - gravity_vector(self.params, x[:2]), -self.limit, self.limit)


def reset_end(params: P.ModelParams, pid: ResetPID, x0: ArrayLike, length: float) -> FloatArray:
    """The state (4,) after ``length`` (s) of ``pid`` from ``x0`` (4,) on ``params``.

    RK4 at the PID's step, the torque held over each step and clipped to the model's limits
    (both joints take it: pass a fully actuated model), as :func:`pendulab.sim.simulate`
    integrates it.
    """
    pv = tuple(params.plant_array())
    limit = params.torque_limit * params.selection
    x = as_state(np.array(x0, dtype=np.float64))
    rk4 = method_id("rk4")
    pid.reset()
    for k in range(int(round(length / pid.dt))):
        u = np.clip(pid(k * pid.dt, x), -limit, limit)
        x = np.array(step_by_id(rk4, pv, (x[0], x[1], x[2], x[3]), (u[0], u[1]), pid.dt))
    return x
