"""A handover without a torque step: the two controllers' torques blended over a window.

:class:`BlendedHandover` commands ``primary`` before ``t_start``, ``fallback`` after
``t_start + window`` and in between ``(1 - s) u_primary + s u_fallback`` with the smooth
step ``s = 3 r^2 - 2 r^3``, ``r = (t - t_start) / window``: the torque and its rate are
continuous where the weights change. Both parts are evaluated during the window, so they
must be stateless or tolerate calls they do not act on (TVLQR, LQR are). Compiled when both
parts are: over first-class functions, once, cached on disk (:mod:`.firstclass`).
"""

from __future__ import annotations

from collections.abc import Callable

import numba
import numpy as np
from numba.extending import register_jitable

from .._typing import ControllerLike, FloatArray
from ..contracts import CompiledPolicy, Controller, as_torque
from ..dynamics.kernels import POLICY_TYPE
from ..errors import OptionError
from .firstclass import bind_parts

__all__ = ["BlendedHandover", "blend_weight"]

# layout of the data header: t_start, window, size of the primary's data
_T0, _W, _NP = range(3)
_HEAD = 3


@numba.njit(cache=True)
def blend_weight(t: float, t_start: float, window: float) -> float:
    """The fallback's weight ``s`` in [0, 1] at ``t`` (s): 0 before, 1 after the window."""
    r = (t - t_start) / window
    if r <= 0.0:
        return 0.0
    if r >= 1.0:
        return 1.0
    return r * r * (3.0 - 2.0 * r)


class BlendedHandover(Controller):
    """``primary`` until ``t_start`` (s), then blended into ``fallback`` over ``window`` (s).

    Attributes ``switch_time``: ``t_start + window``, from when the fallback alone acts.
    """

    def __init__(self, primary: ControllerLike, fallback: ControllerLike, t_start: float,
                 window: float) -> None:
        if not (callable(primary) and callable(fallback)):
            raise OptionError("BlendedHandover needs two controllers")
        if not (np.isfinite(t_start) and np.isfinite(window) and window > 0):
            raise OptionError(f"the blend needs a finite start and a window > 0 s, got "
                              f"{t_start}, {window}")
        self.primary, self.fallback = primary, fallback
        self.t_start, self.window = float(t_start), float(window)
        robots = {getattr(c, "robot", None) for c in (primary, fallback)} - {None}
        self.robot = robots.pop() if len(robots) == 1 else None

    @property
    def switch_time(self) -> float:
        """Time (s) from which the fallback acts alone."""
        return self.t_start + self.window

    def reset(self) -> None:
        """Reset both parts."""
        for part in (self.primary, self.fallback):
            if hasattr(part, "reset"):
                part.reset()

    def __call__(self, t: float, x: FloatArray) -> FloatArray:
        """The blended torques (2,) (N m) at ``t`` (s) in the state ``x`` (4,)."""
        s = blend_weight(float(t), self.t_start, self.window)
        if s <= 0.0:
            return as_torque(self.primary(t, x), type(self.primary).__name__)
        u_f = as_torque(self.fallback(t, x), type(self.fallback).__name__)
        if s >= 1.0:
            return u_f
        return (1.0 - s) * as_torque(self.primary(t, x), type(self.primary).__name__) + s * u_f

    def compiled(self) -> CompiledPolicy | None:
        """The compiled blend, or ``None`` unless both parts are compiled."""
        first = getattr(self.primary, "compiled", lambda: None)()
        second = getattr(self.fallback, "compiled", lambda: None)()
        if first is None or second is None:
            return None
        head = np.array([self.t_start, self.window, first.data.size])
        return CompiledPolicy(_blend_fn(first.fn, second.fn),
                              np.concatenate([head, first.data, second.data]))


@register_jitable
def _blend(t, x, data, primary, fallback):
    """The blend over the compiled ``primary`` and ``fallback`` (data: header, theirs)."""
    b = _HEAD + int(data[_NP])
    s = blend_weight(t, data[_T0], data[_W])
    if s <= 0.0:
        return primary(t, x, data[_HEAD:b])
    f1, f2 = fallback(t, x, data[b:])
    if s >= 1.0:
        return f1, f2
    p1, p2 = primary(t, x, data[_HEAD:b])
    return (1.0 - s) * p1 + s * f1, (1.0 - s) * p2 + s * f2


def _blend_fn(primary: Callable[..., tuple[float, float]],
              fallback: Callable[..., tuple[float, float]],
              ) -> Callable[..., tuple[float, float]]:
    """Compiled blend over two compiled policies.

    :func:`_blend` bound to the parts (:func:`~.firstclass.bind_parts`): compiled once over
    first-class functions and cached on disk, the process compiling only the binding.
    """
    return bind_parts(_blend, (primary, fallback), (POLICY_TYPE, POLICY_TYPE))
