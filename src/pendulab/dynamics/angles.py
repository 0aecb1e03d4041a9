"""Angle conventions of SPEC.md 1: wrapping and errors to a goal; the "up" rule of SPEC.md 9."""

from __future__ import annotations

from typing import TypeVar

import numpy as np
import numpy.typing as npt
from numba.extending import register_jitable

from .._typing import ArrayLike, FloatArray

__all__ = ["wrap_to_pi", "mod_two_pi", "shifted_sincos", "turn_shift", "state_error",
           "is_up", "UPRIGHT", "HANGING", "SHIFT_SERIES_MAX"]

#: Upright goal ``[pi, 0, 0, 0]`` and hanging rest ``[0, 0, 0, 0]``.
UPRIGHT = np.array([np.pi, 0.0, 0.0, 0.0])
HANGING = np.zeros(4)
_TWO_PI = 2.0 * np.pi
#: Largest |d| (rad) for which :func:`shifted_sincos` uses its series (beyond: libm).
SHIFT_SERIES_MAX = 0.125

_Angle = TypeVar("_Angle", float, np.ndarray)  # a float gives a float, an array an array


@register_jitable
def wrap_to_pi(angle: _Angle) -> _Angle:
    """Wrap angles (rad, scalar or array) into (-pi, pi]."""
    return np.pi - np.mod(np.pi - angle, 2.0 * np.pi)


@register_jitable
def mod_two_pi(y: float) -> float:
    """``np.mod(y, 2 pi)`` of one float (rad), bit for bit, without ``fmod`` for |y| < 2 pi.

    There ``fmod`` returns ``y`` itself, so the remainder is ``y + 0.0`` (``y >= 0``; the
    sum turns ``-0.0`` into ``0.0``, as numpy does) or ``y + 2 pi`` rounded once (``y < 0``);
    other values (and ``nan``) go to ``np.mod``. In compiled loops it saves the libm call
    that dominates a wrap.
    """
    if 0.0 <= y < _TWO_PI:
        return y + 0.0
    if -_TWO_PI < y < 0.0:
        return y + _TWO_PI
    return np.mod(y, _TWO_PI)


@register_jitable(inline="always")
def _shift_series(c: float, s: float, d: float) -> tuple[float, float]:
    """``cos``, ``sin`` of ``q + d`` from ``c, s`` of ``q`` by the series in ``d``."""
    z = d * d
    sd = d + d * z * (-1.0 / 6.0 + z * (1.0 / 120.0 + z * (-1.0 / 5040.0
                                                          + z * (1.0 / 362880.0))))
    cm = z * (-0.5 + z * (1.0 / 24.0 + z * (-1.0 / 720.0 + z * (1.0 / 40320.0
                                                               - z * (1.0 / 3628800.0)))))
    return c + (c * cm - s * sd), s + (s * cm + c * sd)


@register_jitable(inline="always")
def shifted_sincos(c: float, s: float, q: float, d: float) -> tuple[float, float]:
    """``(cos(q + d), sin(q + d))`` of one angle from ``c = cos q``, ``s = sin q`` (rad).

    For ``|d| <= SHIFT_SERIES_MAX`` by the angle-sum identity, ``cos d - 1`` and ``sin d``
    from their Taylor series (truncation below 1e-17 there): no libm call, within a few
    units in the last place of ``cos``, ``sin`` of the exact ``q + d``. Larger ``d`` (and
    ``nan``) take libm's ``cos``, ``sin`` of the rounded ``q + d`` (one fused ``sincos``).
    Compiled RK4 stages use it: their angles are the step's start plus a small increment.
    """
    if -SHIFT_SERIES_MAX <= d <= SHIFT_SERIES_MAX:
        return _shift_series(c, s, d)
    qd = q + d
    return np.cos(qd), np.sin(qd)


@register_jitable
def turn_shift(angle: float, center: float) -> float:
    """The multiple of 2 pi that brings ``angle`` within pi of ``center`` (rad).

    It is 0 for a ``nan`` centre (no frame).
    """
    if np.isnan(center):
        return 0.0
    return 2.0 * np.pi * np.round((angle - center) / (2.0 * np.pi))


def state_error(x: ArrayLike, goal: ArrayLike = UPRIGHT) -> FloatArray:
    """``x - goal`` (..., 4) with the two angle differences wrapped into (-pi, pi]."""
    e = np.asarray(x, dtype=np.float64) - np.asarray(goal, dtype=np.float64)
    e[..., :2] = wrap_to_pi(e[..., :2])
    return e


def is_up(x: ArrayLike, l1: float, l2: float, fraction: float = 0.9) -> npt.NDArray[np.bool_]:
    """Whether the end-effector height is above ``fraction (l1 + l2)``.

    The height is ``-l1 cos q1 - l2 cos(q1 + q2)`` for states ``x`` (..., 4) (rad) and link
    lengths ``l1``, ``l2`` (m); the result has shape (...,). The leaderboards' "up"
    (SPEC.md 9; re-exported by :mod:`pendulab.benchmark.scores`).
    """
    x = np.asarray(x)
    h = -l1 * np.cos(x[..., 0]) - l2 * np.cos(x[..., 0] + x[..., 1])
    return h > fraction * (l1 + l2)
