"""Synthetic sys-id recordings from a known model, with sensor noise and motor quantisation.

The recorded signals go through the AK80-6 "MIT mode" reply encoding of SPEC.md 10
(``u = int((x - x_min) (2^bits - 1) / (x_max - x_min))`` after clamping, then decoded; the
ranges come from :mod:`pendulab.hardware.firmware`) and are read at the centre of their
quantum, as the host does (:class:`~pendulab.hardware.can_rig.CanRig` with
``centre_readings``; the real recordings of ``design_A.0`` lie on the centres too), so
tests and benchmarks see the same resolution as data from the rig.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..dynamics import inverse_dynamics
from ..errors import OptionError
from ..hardware.codec import FIELD_BITS, POSITION_BITS
from ..hardware.firmware import DEFAULT_FIRMWARE, Firmware, get_firmware
from ..params import ModelParams
from .recording import Recording
from .reference import Reference

if TYPE_CHECKING:
    from .._typing import ArrayLike, FloatArray, SeedLike

__all__ = ["Quantisation", "AK80_6_V2", "quantize", "synthetic_recording"]


def quantize(x: ArrayLike, low: float, high: float, bits: int,
             clamp: bool = True, centre: bool = False) -> FloatArray:
    """Encode ``x`` on ``bits`` bits over ``[low, high]`` and decode it (SPEC.md 10).

    Vectorised :func:`~pendulab.hardware.codec.float_to_uint` then ``uint_to_float``:
    the encoding truncates, so the result is the grid point at or below ``x`` (quantum
    ``(high - low) / (2^bits - 1)``). ``clamp=False`` keeps values outside the range on
    the same grid (a position counter whose turns are tracked). ``centre`` adds half a
    quantum, the centre of the interval the truncation left (unbiased on average, as
    :func:`~pendulab.hardware.codec.half_quanta` reads replies).
    """
    if not (high > low and int(bits) == bits and bits >= 1):
        raise OptionError(f"quantisation needs low < high and bits >= 1, got "
                          f"({low}, {high}), {bits}")
    levels = (1 << int(bits)) - 1
    v = np.asarray(x, dtype=np.float64)
    if clamp:
        v = np.clip(v, low, high)
    code = np.floor((v - low) * levels / (high - low))
    return (code + (0.5 if centre else 0.0)) * (high - low) / levels + low


@dataclass(frozen=True)
class Quantisation:
    """Ranges ``(low, high)`` and bit widths of the reported position, velocity and torque.

    ``centre`` reads each value at the centre of its quantum, as the host does by default
    (:class:`~pendulab.hardware.can_rig.CanRig` ``centre_readings``); ``False`` keeps the
    plain inverse of the truncating encoder, half a quantum low on average (on V2 velocities
    -0.019 rad/s, which shifts every velocity reversal and biases the identified Coulomb
    friction by 2-5 %).
    """

    position: tuple[float, float]
    velocity: tuple[float, float]
    torque: tuple[float, float]
    position_bits: int = POSITION_BITS
    field_bits: int = FIELD_BITS
    centre: bool = True

    @classmethod
    def from_firmware(cls, firmware: str | Firmware = DEFAULT_FIRMWARE,
                      centre: bool = True) -> Quantisation:
        """The reply resolution of a motor firmware (:data:`pendulab.hardware.FIRMWARES`)."""
        fw = get_firmware(firmware)
        return cls(fw.position, fw.velocity, fw.torque, centre=centre)

    def apply(self, q: ArrayLike, dq: ArrayLike, tau: ArrayLike
              ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Quantised copies of positions (rad), velocities (rad/s) and torques (N m).

        Velocities and torques are clamped to their ranges. Positions are not: the drive's
        counter wraps and a recorder tracks the turns, so the result is the continuous
        angle at the reported resolution.
        """
        return (quantize(q, *self.position, self.position_bits, clamp=False,
                         centre=self.centre),
                quantize(dq, *self.velocity, self.field_bits, centre=self.centre),
                quantize(tau, *self.torque, self.field_bits, centre=self.centre))


#: The AK80-6 with firmware V2 (SPEC.md 10): 16 bit over +-12.5 rad, 12 bit over
#: +-76 rad/s and +-12 N m, read at the centres of the quanta.
AK80_6_V2 = Quantisation.from_firmware("AK80-6-V2")


def synthetic_recording(params: ModelParams, trajectory: Reference, duration: float,
                        fs: float, *, vel_noise: float = 0.05, tau_noise: float = 0.05,
                        pos_noise: float = 0.0, quantisation: Quantisation | None = AK80_6_V2,
                        seed: SeedLike | np.random.Generator = None,
                        name: str = "synthetic") -> Recording:
    """A recording of ``params`` moving exactly along ``trajectory``.

    The run lasts ``duration`` s, sampled at ``fs`` Hz; the torque is the inverse dynamics.
    Gaussian noise (standard deviations ``pos_noise``, ``vel_noise``, ``tau_noise`` in rad,
    rad/s, N m) and then ``quantisation`` are applied to what is recorded.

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
