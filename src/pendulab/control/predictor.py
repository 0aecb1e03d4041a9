"""A delay predictor: the measurement delay identified online, then predicted over.

A measurement delayed by ``d`` shows the controller ``x(t - d)``; a stiff balancing LQR
designed for ``x(t)`` loses its margin from about 20 ms on. :class:`DelayPredictor` (a
Smith-predictor-style compensation) keeps the controller's own last commands and, at each
call, integrates the design model from the reading over the last ``k`` of them (oldest
first, one RK4 step of ``dt`` each, the passive joint's torque dropped by the model's
actuation), so the controller acts on its estimate of the present state.

The delay is unknown to the controller, and a prediction over a delay that is not there
costs the stiff feedback its margin (it feeds the past commands back through the model's
gain). So ``k`` is identified online among ``0 ... k_max``: a delay of ``k`` steps says
that the readings' second differences of the positions follow the model's acceleration
under the commands of ``k`` steps before, ``q[n] - 2 q[n-1] + q[n-2] = dt^2 (a(u[n-1-k]) +
a(u[n-2-k])) / 2`` (``a`` the design model's acceleration at the positions ``q[n-1]`` and
the central-difference velocity: positions only, so velocity noise does not enter). The
squared residuals are summed over the run per candidate; the predictor uses the candidate
with the smallest sum when it is below ``ratio`` times that of ``k = 0`` (else none): a
delay shows as soon as the commands change, model errors and pushes leave the candidates'
sums alike. With the design model the plant, the prediction over the identified delay is
the plant's present state up to the integrator's rounding. Compiled when the wrapped
controller is.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numba
import numpy as np
from numba.extending import register_jitable

from .._typing import ControllerLike, FloatArray
from ..contracts import CompiledPolicy, Controller, as_state, as_torque
from ..dynamics.integrators import pendulum_xdot, rk4
from ..dynamics.kernels import POLICY_TYPE
from ..errors import OptionError
from ..params import ModelParams
from .firstclass import bind_parts

__all__ = ["DelayPredictor", "DEFAULT_RATIO", "predictor_step", "predictor_store"]

#: A candidate delay is used when its residual sum is below this share of no delay's.
DEFAULT_RATIO = 0.1

# layout of the data: ring length L = k_max + 2, the newest command's slot, dt, size P of
# the model vector, ratio, readings seen, the delay in use (steps); then the model vector
# (P), the commands (L, 2) (the newest at its slot, older ones after it), the last two
# readings' positions (2, 2), the candidates' residual sums (L - 1), the controller's data
_L, _POS, _DT, _NP, _RATIO, _SEEN, _K = range(7)
_HEAD = 7


@numba.njit(cache=True)
def predictor_step(x: tuple[float, float, float, float], data: FloatArray
                   ) -> tuple[float, float, float, float]:
    """Identify the delay with the reading ``x`` (4-tuple), then predict: the state (4-tuple).

    ``data``: the predictor's data (see the module's layout), updated in place (the readings'
    positions, the residual sums, the delay in use).
    """
    ring = int(data[_L])
    pos = int(data[_POS])
    dt = data[_DT]
    n_pv = int(data[_NP])
    a = _HEAD + n_pv
    b = a + 2 * ring
    c = b + 4
    pv = data[_HEAD:a]
    u = data[a:b]
    q = data[b:c]
    sums = data[c:c + ring - 1]
    if data[_SEEN] >= 2.0:
        v1 = (x[0] - q[2]) / (2.0 * dt)
        v2 = (x[1] - q[3]) / (2.0 * dt)
        d1 = x[0] - 2.0 * q[0] + q[2]
        d2 = x[1] - 2.0 * q[1] + q[3]
        xm = (q[0], q[1], v1, v2)
        j0 = pos
        f = pendulum_xdot(pv, xm, (u[2 * j0], u[2 * j0 + 1]))
        prev1, prev2 = f[2], f[3]
        for k in range(ring - 1):
            j = (pos + k + 1) % ring
            f = pendulum_xdot(pv, xm, (u[2 * j], u[2 * j + 1]))
            r1 = d1 - 0.5 * dt * dt * (prev1 + f[2])
            r2 = d2 - 0.5 * dt * dt * (prev2 + f[3])
            sums[k] += r1 * r1 + r2 * r2
            prev1, prev2 = f[2], f[3]
        best = 0
        for k in range(1, ring - 1):
            if sums[k] < sums[best]:
                best = k
        data[_K] = float(best) if sums[best] < data[_RATIO] * sums[0] else 0.0
    data[_SEEN] += 1.0
    q[2], q[3] = q[0], q[1]
    q[0], q[1] = x[0], x[1]
    y = (x[0], x[1], x[2], x[3])
    for i in range(int(data[_K]) - 1, -1, -1):
        j = (pos + i) % ring
        y = rk4(pv, y, (u[2 * j], u[2 * j + 1]), dt)
    return y


@numba.njit(cache=True)
def predictor_store(u1: float, u2: float, data: FloatArray) -> None:
    """Store the command ``(u1, u2)`` (N m) as the newest one in ``data``."""
    ring = int(data[_L])
    pos = (int(data[_POS]) - 1) % ring
    a = _HEAD + int(data[_NP])
    data[a + 2 * pos] = u1
    data[a + 2 * pos + 1] = u2
    data[_POS] = float(pos)


class DelayPredictor(Controller):
    """``controller(t, x_hat)``, ``x_hat`` the reading predicted over the identified delay.

    Parameters
    ----------
    controller : the controller (any ``reset()``, ``__call__(t, x) -> u (2,)``).
    params : the design model the identification and the prediction use.
    dt : the control period (s): each stored command is held one ``dt``.
    max_delay : the largest delay (s) considered, ``k_max = round(max_delay / dt)`` steps.
    ratio : a candidate is used when its residual sum is below ``ratio`` times that of no
        delay (in (0, 1]).

    Attributes: ``steps`` (k_max); ``delay`` (s) the delay in use after the last call;
    ``prediction`` (4,) the last prediction (Python loop only; ``None`` before the first
    call); ``estimate`` and ``switch_time``: the wrapped controller's (an estimator's).
    """

    def __init__(self, controller: ControllerLike, params: ModelParams, dt: float,
                 max_delay: float, ratio: float = DEFAULT_RATIO) -> None:
        if not callable(controller):
            raise OptionError("DelayPredictor needs a controller")
        if not (np.isfinite(dt) and dt > 0):
            raise OptionError(f"the predictor's step dt must be positive, got {dt}")
        if not (np.isfinite(max_delay) and max_delay >= 0):
            raise OptionError(f"the predictor's largest delay must be >= 0 s, got {max_delay}")
        if not (np.isfinite(ratio) and 0 < ratio <= 1):
            raise OptionError(f"the predictor's ratio must be in (0, 1], got {ratio}")
        self.controller, self.params = controller, params
        self.dt, self.max_delay, self.ratio = float(dt), float(max_delay), float(ratio)
        self.steps = int(round(self.max_delay / self.dt))
        self.pv = np.ascontiguousarray(params.as_array(), dtype=np.float64)
        self.robot = getattr(controller, "robot", None) or params.robot
        self.reset()

    def reset(self) -> None:
        """Forget the commands (zero torque before the run) and the sums; reset the controller."""
        if hasattr(self.controller, "reset"):
            self.controller.reset()
        ring = self.steps + 2
        head = np.array([ring, 0.0, self.dt, self.pv.size, self.ratio, 0.0, 0.0])
        *_, end = _offsets(head)
        self._own = np.concatenate([head, self.pv, np.zeros(end - _HEAD - self.pv.size)])
        self._data = self._own
        self.prediction: FloatArray | None = None

    @property
    def delay(self) -> float:
        """The delay (s) in use: the identified steps times ``dt``."""
        return float(self._data[_K]) * self.dt

    @property
    def estimate(self) -> FloatArray | None:
        """The state (4,) the controller last saw (for the rig loop's friction compensation).

        The wrapped controller's estimate if it keeps one (an estimator inside), else the
        prediction.
        """
        inner = getattr(self.controller, "estimate", None)
        return self.prediction if inner is None else inner

    @property
    def switch_time(self) -> float | None:
        """The wrapped controller's switch time (s; ``None`` when it has none or not yet)."""
        return getattr(self.controller, "switch_time", None)

    def __call__(self, t: float, x: FloatArray) -> FloatArray:
        """The controller's torques (2,) (N m) on the prediction of the reading ``x`` (4,)."""
        x = as_state(x)
        self.prediction = np.array(predictor_step((x[0], x[1], x[2], x[3]), self._own))
        u = as_torque(self.controller(t, self.prediction.copy()),
                      type(self.controller).__name__)
        predictor_store(float(u[0]), float(u[1]), self._own)
        return u

    def compiled(self) -> CompiledPolicy | None:
        """The compiled predictor, or ``None`` unless the controller is compiled."""
        from .combinators import Filtered, SwitchingController

        inner = getattr(self.controller, "compiled", lambda: None)()
        if inner is None:
            return None
        self._data = np.concatenate([self._own, inner.data])
        if isinstance(self.controller, (SwitchingController, Filtered)):
            # its switch time is read from its data: point it at the part the run updates
            self.controller._data = self._data[self._data.size - inner.data.size:]
        return CompiledPolicy(_predictor_fn(inner.fn), self._data)

    def describe(self) -> dict[str, Any]:
        """The predictor's settings and the wrapped controller (for run metadata)."""
        inner = getattr(self.controller, "describe", None)
        return {"predictor": "delay", "max_delay": self.max_delay, "ratio": self.ratio,
                "dt": self.dt, "delay": self.delay,
                "controller": type(self.controller).__qualname__,
                **({"details": inner()} if callable(inner) else {})}


@register_jitable
def _predicted(t: float, x: tuple[float, float, float, float], data: FloatArray,
               inner: Callable[..., tuple[float, float]]) -> tuple[float, float]:
    """The predictor over the compiled ``inner`` (data: the predictor's, then inner's)."""
    end = _offsets(data)[3]
    y = predictor_step(x, data)
    u1, u2 = inner(t, y, data[end:])
    predictor_store(u1, u2, data)
    return u1, u2


def _predictor_fn(inner: Callable[..., tuple[float, float]]
                  ) -> Callable[..., tuple[float, float]]:
    """Compiled :class:`DelayPredictor` over a compiled controller.

    :func:`_predicted` bound to it (:func:`~.firstclass.bind_parts`): compiled once over a
    first-class function and cached on disk, the process compiling only the binding.
    """
    return bind_parts(_predicted, (inner,), (POLICY_TYPE,))


@numba.njit(cache=True)
def _offsets(data: FloatArray) -> tuple[int, int, int, int]:
    """Offsets of the commands, positions, sums and the controller's part of ``data``."""
    ring = int(data[_L])
    a = _HEAD + int(data[_NP])
    b = a + 2 * ring
    c = b + 4
    return a, b, c, c + ring - 1
