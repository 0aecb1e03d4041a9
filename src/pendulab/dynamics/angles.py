"""Angle conventions of SPEC.md 1: wrapping and errors to a goal."""

from __future__ import annotations

from typing import TypeVar

import numpy as np
from numba.extending import register_jitable

from .._typing import ArrayLike, FloatArray

__all__ = ["wrap_to_pi", "mod_two_pi", "turn_shift", "state_error", "UPRIGHT", "HANGING"]

#: Upright goal ``[pi, 0, 0, 0]`` and hanging rest ``[0, 0, 0, 0]``.
UPRIGHT = np.array([np.pi, 0.0, 0.0, 0.0])
HANGING = np.zeros(4)
_TWO_PI = 2.0 * np.pi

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
