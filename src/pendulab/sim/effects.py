"""Realistic effects of one simulation (SPEC.md 3): sensing, actuation and disturbances."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import OptionError
from .perturbation import GaussianPulses

if TYPE_CHECKING:
    from .._typing import ArrayLike, FloatArray

__all__ = ["SimEffects", "DELAY_MODES"]

#: ``posvel`` delays the full state, ``vel`` only the velocities.
DELAY_MODES = ("posvel", "vel")


def _vector(value: ArrayLike, n: int, name: str) -> FloatArray:
    arr = np.broadcast_to(np.asarray(value, dtype=np.float64), (n,)).copy() \
        if np.ndim(value) <= 1 and np.size(value) in (1, n) else None
    if arr is None:
        raise OptionError(f"{name} must be a number or {n} numbers, got {value!r}")
    if np.any(~np.isfinite(arr)) or np.any(arr < 0):
        raise OptionError(f"{name} must be finite and non-negative, got {arr}")
    return arr


@dataclass(frozen=True)
class SimEffects:
    """The non-ideal parts of a simulated run; the default is an ideal run.

    Parameters
    ----------
    meas_noise : array_like, shape (4,) or scalar
        Std of Gaussian measurement noise on ``[q1, q2, dq1, dq2]`` (rad, rad/s).
    delay : float
        Measurement delay (s), rounded down to whole simulation steps.
    delay_mode : {"posvel", "vel"}
        ``posvel`` delays the full state, ``vel`` only the velocities.
    torque_response : float
        ``k_resp`` of ``u = u_prev + k_resp (u_des - u_prev)`` (1 = ideal).
    torque_noise : array_like, shape (2,) or scalar
        Std of additive Gaussian torque noise (N m), before clipping.
    perturbation : GaussianPulses or None
        External torque pulses added after clipping.
    process_noise : array_like, shape (4,) or scalar
        Std of Gaussian noise added to the state after each step (rad, rad/s).

    Raises
    ------
    OptionError
        If a noise level is negative or not finite, or another field is out of range.
    """

    meas_noise: FloatArray = field(default_factory=lambda: np.zeros(4))
    delay: float = 0.0
    delay_mode: str = "posvel"
    torque_response: float = 1.0
    torque_noise: FloatArray = field(default_factory=lambda: np.zeros(2))
    perturbation: GaussianPulses | None = None
    process_noise: FloatArray = field(default_factory=lambda: np.zeros(4))

    def __post_init__(self) -> None:
        object.__setattr__(self, "meas_noise", _vector(self.meas_noise, 4, "meas_noise"))
        object.__setattr__(self, "torque_noise", _vector(self.torque_noise, 2, "torque_noise"))
        object.__setattr__(self, "process_noise", _vector(self.process_noise, 4, "process_noise"))
        if not np.isfinite(self.delay) or self.delay < 0:
            raise OptionError(f"delay must be a non-negative time in s, got {self.delay}")
        if self.delay_mode not in DELAY_MODES:
            raise OptionError(f"delay_mode must be one of {DELAY_MODES}, got {self.delay_mode!r}")
        if not np.isfinite(self.torque_response) or self.torque_response <= 0:
            raise OptionError(f"torque_response must be positive, got {self.torque_response}")
        if self.perturbation is not None and not isinstance(self.perturbation, GaussianPulses):
            raise OptionError("perturbation must be a GaussianPulses profile")

    @classmethod
    def from_options(cls, **options: Any) -> SimEffects:
        """Build from keyword options, rejecting unknown names (typos are errors)."""
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(options) - names)
        if unknown:
            raise OptionError(f"unknown simulation options {unknown}; known: {sorted(names)}")
        return cls(**options)

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly description (the perturbation as a dict of ``joint, t0, s, a``)."""
        out: dict[str, Any] = {f.name: getattr(self, f.name) for f in fields(self)
                               if f.name != "perturbation"}
        p = self.perturbation
        out["perturbation"] = None if p is None else {
            "joint": p.joint, "t0": p.t0, "s": p.s, "a": p.a}
        return out
