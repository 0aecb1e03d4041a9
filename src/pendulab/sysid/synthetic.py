"""Synthetic sys-id recordings from a known model, with sensor noise and motor quantisation.

The recorded signals go through the AK80-6 "MIT mode" reply encoding of SPEC.md 10
(``u = int((x - x_min) (2^bits - 1) / (x_max - x_min))`` after clamping, then decoded), so
tests and benchmarks see the same resolution as data from the rig.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..dynamics import inverse_dynamics
from ..errors import OptionError
from ..params import ModelParams
from .recording import Recording
from .reference import Reference

__all__ = ["Quantisation", "AK80_6_V2", "quantize", "synthetic_recording"]


def quantize(x, limit: float, bits: int) -> np.ndarray:
    """Encode ``x`` to ``bits`` bits over ``[-limit, limit]`` and decode it (SPEC.md 10).

    Values are clamped to the range; the encoding truncates, so the decoded value is the
    grid point at or below ``x`` (step ``2 limit / (2^bits - 1)``).
    """
    if not (limit > 0 and int(bits) == bits and bits >= 1):
        raise OptionError(f"quantisation needs limit > 0 and bits >= 1, got {limit}, {bits}")
    levels = 2 ** int(bits) - 1
    x = np.clip(np.asarray(x, dtype=np.float64), -limit, limit)
    code = np.floor((x + limit) * levels / (2.0 * limit))
    return code * (2.0 * limit) / levels - limit


@dataclass(frozen=True)
class Quantisation:
    """Ranges (``+-limit``) and bit widths of the reported position, velocity and torque."""

    pos_limit: float = 12.5
    pos_bits: int = 16
    vel_limit: float = 76.0
    vel_bits: int = 12
    tau_limit: float = 12.0
    tau_bits: int = 12

    def apply(self, q, dq, tau) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Quantised copies of positions (rad), velocities (rad/s) and torques (N m).

        The motor reports positions wrapped into its range; like a recorder that tracks
        the turns, the result is the continuous angle at the reported resolution.
        """
        q = np.asarray(q, dtype=np.float64)
        span = 2.0 * self.pos_limit
        wrapped = np.mod(q + self.pos_limit, span) - self.pos_limit
        return (quantize(wrapped, self.pos_limit, self.pos_bits) + (q - wrapped),
                quantize(dq, self.vel_limit, self.vel_bits),
                quantize(tau, self.tau_limit, self.tau_bits))


#: The AK80-6 with firmware V2 (SPEC.md 10).
AK80_6_V2 = Quantisation()


def synthetic_recording(params: ModelParams, trajectory: Reference, duration: float,
                        fs: float, *, vel_noise: float = 0.05, tau_noise: float = 0.05,
                        pos_noise: float = 0.0, quantisation: Quantisation | None = AK80_6_V2,
                        seed=None, name: str = "synthetic") -> Recording:
    """A recording of ``params`` moving exactly along ``trajectory`` for ``duration`` s at
    ``fs`` Hz: the torque is the inverse dynamics; Gaussian noise (standard deviations in
    rad, rad/s, N m) and then ``quantisation`` are applied to what is recorded.

    ``seed`` (int, SeedSequence or Generator) makes the noise reproducible.
    """
    if not (duration > 0 and fs > 0):
        raise OptionError(f"duration and fs must be positive, got {duration}, {fs}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    t = np.arange(int(np.floor(duration * fs + 1e-9)) + 1) / fs
    q, dq, ddq = trajectory.evaluate(t)
    tau = inverse_dynamics(params, np.hstack([q, dq]), ddq)
    q = q + pos_noise * rng.standard_normal(q.shape)
    dq = dq + vel_noise * rng.standard_normal(dq.shape)
    tau = tau + tau_noise * rng.standard_normal(tau.shape)
    if quantisation is not None:
        q, dq, tau = quantisation.apply(q, dq, tau)
    return Recording(t, q, dq, tau, name=name, torque="measured")
