"""Observation and action conventions of the environments, written once.

An :class:`EnvMapping` turns a state ``x = [q1, q2, dq1, dq2]`` into an observation and an
action into the torque on both joints. The environment, the vectorised environment and the
policy adapter (:mod:`pendulab.gym.policy`) all go through it, and its compiled kernels
(:func:`observe`, :func:`action_torque`) are the ones the environments' step kernels call.

=====================  ======================================================================
observation            entries (float32)
=====================  ======================================================================
``sincos``             ``[cos q1, sin q1, cos q2, sin q2, dq1, dq2]``, velocities clipped to
                       ``max_velocity`` (default 40 rad/s)
``wrapped``            ``[wrap(q1 - pi), wrap(q2), dq1, dq2]``, angles in (-pi, pi], velocities
                       clipped
``realaigym``          the community's ``state_representation=2`` (their gym environment's
                       ``normalize_state``): ``[(q1 mod 2pi - pi) / pi, (q2 mod 2pi - pi) / pi,
                       clip(dq1) / v, clip(dq2) / v]``, ``v = max_velocity`` (default 20, as
                       in their SAC entries); note ``q2 = 0`` maps to ``-1``
``realaigym-sincos``   their ``state_representation=3``: ``[cos q1, sin q1, cos q2, sin q2,
                       clip(dq1) / v, clip(dq2) / v]``
=====================  ======================================================================

==============  ===========================================================================
action          meaning
==============  ===========================================================================
``torque``      the active joints' torques in N m, ``Box(-limit, limit)``, clipped
``normalized``  ``Box(-1, 1)``, torque = ``limit * action`` (their ``unscale_action``),
                clipped to [-1, 1]
==============  ===========================================================================
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from numba.extending import register_jitable

from .._typing import ArrayLike, FloatArray
from ..dynamics.angles import mod_two_pi
from ..errors import OptionError, ShapeError, check_choice
from ..params import ModelParams

__all__ = ["EnvMapping", "OBSERVATIONS", "ACTIONS", "observe", "observe_into", "action_torque"]

#: Observation kinds: (code in the kernels, size, default max_velocity in rad/s).
OBSERVATIONS: dict[str, tuple[int, int, float]] = {
    "sincos": (0, 6, 40.0), "wrapped": (1, 4, 40.0),
    "realaigym": (2, 4, 20.0), "realaigym-sincos": (3, 6, 20.0)}
#: Action kinds: code in the kernels.
ACTIONS: dict[str, int] = {"torque": 0, "normalized": 1}


@register_jitable
def _clip(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else (hi if v > hi else v)


@register_jitable
def observe(code: int, vmax: float, q1: float, q2: float, dq1: float, dq2: float, c1: float,
            s1: float, c2: float, s2: float) -> tuple[float, ...]:
    """The observation of kind ``code`` of one state, as a 6-tuple.

    ``c1, s1, c2, s2`` are the cosines and sines of ``q1, q2``; kinds of size 4 fill the
    first four entries.
    """
    v1 = _clip(dq1, -vmax, vmax)
    v2 = _clip(dq2, -vmax, vmax)
    if code == 0:
        return (c1, s1, c2, s2, v1, v2)
    if code == 3:
        return (c1, s1, c2, s2, v1 / vmax, v2 / vmax)
    if code == 1:  # wrap_to_pi of the error to [pi, 0] (dynamics.angles)
        return (np.pi - mod_two_pi(np.pi - (q1 - np.pi)), np.pi - mod_two_pi(np.pi - q2),
                v1, v2, 0.0, 0.0)
    return ((mod_two_pi(q1) - np.pi) / np.pi, (mod_two_pi(q2) - np.pi) / np.pi,
            v1 / vmax, v2 / vmax, 0.0, 0.0)


@numba.njit(cache=True)
def observe_into(code: int, vmax: float, q1: float, q2: float, dq1: float, dq2: float,
                 out: np.ndarray) -> None:
    """Write the observation of kind ``code`` of one state into ``out`` (its size)."""
    o0, o1, o2, o3, o4, o5 = observe(code, vmax, q1, q2, dq1, dq2, np.cos(q1),  # type: ignore[misc]
                                     np.sin(q1), np.cos(q2), np.sin(q2))
    out[0], out[1], out[2], out[3] = o0, o1, o2, o3
    if out.shape[0] == 6:
        out[4], out[5] = o4, o5


@register_jitable
def action_torque(a: float, j: int, limit: float) -> float:
    """Torque (N m) of action entry ``a`` on a joint with limit ``limit``, clipped.

    ``j`` is the action code (0 torque, 1 normalized).
    """
    t = a * limit if j == 1 else a
    return _clip(t, -limit, limit)


@dataclass(frozen=True)
class EnvMapping:
    """The observation and action conventions of one environment.

    Parameters
    ----------
    params : the plant (its actuation gives the active joints, its limits the torque range).
    observation : an :data:`OBSERVATIONS` kind.
    action : an :data:`ACTIONS` kind.
    max_velocity : velocity clip (rad/s); ``None``: the kind's default.
    """

    params: ModelParams
    observation: str = "sincos"
    action: str = "torque"
    max_velocity: float | None = None

    def __post_init__(self) -> None:
        check_choice(self.observation, OBSERVATIONS, "observation")
        check_choice(self.action, ACTIONS, "action convention")
        v = OBSERVATIONS[self.observation][2] if self.max_velocity is None else self.max_velocity
        if not 0 < v < np.inf:
            raise OptionError(f"need a finite max_velocity > 0 (rad/s), got {v}")
        object.__setattr__(self, "max_velocity", float(v))
        limit = self.limits
        if not np.all((limit > 0) & np.isfinite(limit)):
            raise OptionError(f"need finite torque limits > 0 (N m) on the active joints, got "
                              f"{limit.tolist()}")

    # --- the conventions as numbers -------------------------------------------------------
    @property
    def active(self) -> np.ndarray:
        """Indices (m,) of the driven joints, int64."""
        return np.array(self.params.active_joints, dtype=np.int64)

    @property
    def limits(self) -> FloatArray:
        """Torque limits (m,) of the driven joints (N m)."""
        return np.asarray(self.params.torque_limit, dtype=np.float64)[self.active]

    @property
    def obs_code(self) -> int:
        """Observation kind as the kernels' integer code."""
        return OBSERVATIONS[self.observation][0]

    @property
    def action_code(self) -> int:
        """Action kind as the kernels' integer code."""
        return ACTIONS[self.action]

    @property
    def obs_size(self) -> int:
        """Length of an observation."""
        return OBSERVATIONS[self.observation][1]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Observation bounds ``(low, high)`` (d,) float32."""
        v = float(self.max_velocity)  # type: ignore[arg-type]
        high = {"sincos": [1, 1, 1, 1, v, v], "wrapped": [np.pi, np.pi, v, v],
                "realaigym": [1, 1, 1, 1], "realaigym-sincos": [1] * 6}[self.observation]
        h = np.array(high, dtype=np.float32)
        return -h, h

    def action_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Action bounds ``(low, high)`` (m,) float32."""
        h = (self.limits if self.action == "torque" else np.ones(len(self.active)))
        h = h.astype(np.float32)
        return -h, h

    # --- the mappings from Python ---------------------------------------------------------
    def observe(self, x: ArrayLike) -> np.ndarray:
        """The observation (d,) float32 of the state ``x`` (4,)."""
        s = np.asarray(x, dtype=np.float64)
        if s.shape != (4,):
            raise ShapeError(f"the state must have shape (4,) [q1, q2, dq1, dq2], got {s.shape}")
        out = np.empty(self.obs_size, dtype=np.float32)
        vmax = float(self.max_velocity)  # type: ignore[arg-type]
        observe_into(self.obs_code, vmax, s[0], s[1], s[2], s[3], out)
        return out

    def torque(self, action: ArrayLike) -> FloatArray:
        """The torque (2,) on both joints (N m) of one action (m,), clipped to the limits."""
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        m = len(self.active)
        if a.shape != (m,):
            raise OptionError(f"action must have shape ({m},), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise OptionError(f"action must be finite, got {a}")
        u = np.zeros(2)
        for j, (joint, lim) in enumerate(zip(self.active, self.limits)):
            u[joint] = action_torque(a[j], self.action_code, lim)
        return u
