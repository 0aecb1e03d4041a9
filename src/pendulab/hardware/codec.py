"""The MIT-mode frame codec of the AK80-6 (SPEC.md 10), in the motor frame.

Command (8 bytes): position 16 bit | velocity 12 | kp 12 | kd 12 | torque 12, big-endian.
Reply (6 or 8 bytes): motor id | position 16 | velocity 12 | torque 12 [| temperature | error].
Each value is clamped to its firmware range and encoded as
``u = int((x - low) (2^bits - 1) / (high - low))``, so a decoded value lies in
``(x - q, x]`` with the quantum ``q = (high - low) / (2^bits - 1)``. The drive's position
counter is not clamped: it wraps modulo ``2^16`` (period :func:`position_period`), which the
driver undoes (:class:`~pendulab.hardware.motor.TurnCounter`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import DataFormatError
from .firmware import Firmware

__all__ = [
    "POSITION_BITS", "FIELD_BITS", "ENABLE", "DISABLE", "SET_ZERO", "SPECIAL_FRAMES",
    "ERROR_CODES", "MotorCommand", "MotorReply", "float_to_uint", "uint_to_float",
    "wrap_to_uint", "quantum", "position_period", "encode_command", "decode_command",
    "encode_reply", "decode_reply", "special_kind", "error_name", "half_quanta",
]

POSITION_BITS = 16
#: Width of the velocity, gain and torque fields.
FIELD_BITS = 12

ENABLE = bytes.fromhex("FFFFFFFFFFFFFFFC")
DISABLE = bytes.fromhex("FFFFFFFFFFFFFFFD")
SET_ZERO = bytes.fromhex("FFFFFFFFFFFFFFFE")
#: The special frames and their names.
SPECIAL_FRAMES = {ENABLE: "enable", DISABLE: "disable", SET_ZERO: "set_zero"}

#: Error codes in byte 7 of an 8-byte reply.
ERROR_CODES = {0: "none", 1: "over-temperature", 2: "over-current", 3: "over-voltage",
               4: "under-voltage", 5: "encoder", 6: "phase-current unbalance"}


@dataclass(frozen=True)
class MotorCommand:
    """A decoded command: ``tau = kp (position - p) + kd (velocity - v) + torque``."""

    position: float  #: rad
    velocity: float  #: rad/s
    kp: float  #: N m/rad
    kd: float  #: N m s/rad
    torque: float  #: N m (feed-forward)


@dataclass(frozen=True)
class MotorReply:
    """A decoded reply; ``temperature`` (deg C) is ``None`` in 6-byte replies."""

    motor_id: int
    position: float  #: rad (wrapped at the firmware range)
    velocity: float  #: rad/s
    torque: float  #: N m (the drive's estimate)
    temperature: float | None = None
    error: int = 0


def quantum(low: float, high: float, bits: int) -> float:
    """The value of one integer step of a field."""
    return (high - low) / ((1 << bits) - 1)


def half_quanta(firmware: Firmware) -> tuple[float, float, float]:
    """Half a quantum of the reply's position, velocity and torque fields (rad, rad/s, N m).

    Added to a decoded reply, it gives the centre of the interval the truncation left.
    """
    return (0.5 * quantum(*firmware.position, POSITION_BITS),
            0.5 * quantum(*firmware.velocity, FIELD_BITS),
            0.5 * quantum(*firmware.torque, FIELD_BITS))


def float_to_uint(x: float, low: float, high: float, bits: int, nearest: bool = False) -> int:
    """Clamp ``x`` to ``[low, high]`` and encode it on ``bits`` bits.

    Truncating, as the drives do; ``nearest``: to the nearest integer, as a host may.
    """
    x = low if x < low else high if x > high else x
    u = (x - low) * ((1 << bits) - 1) / (high - low)
    return min(int(u + 0.5), (1 << bits) - 1) if nearest else int(u)


def uint_to_float(u: int, low: float, high: float, bits: int) -> float:
    """Decode an integer field."""
    return u * (high - low) / ((1 << bits) - 1) + low


def wrap_to_uint(x: float, low: float, high: float, bits: int) -> int:
    """Encode without clamping, wrapping modulo ``2^bits`` as the drive's counter does."""
    return math.floor((x - low) * ((1 << bits) - 1) / (high - low)) % (1 << bits)


def position_period(firmware: Firmware) -> float:
    """The period (rad) after which reported positions wrap: ``2^16`` position quanta."""
    return (1 << POSITION_BITS) * quantum(*firmware.position, POSITION_BITS)


def encode_command(firmware: Firmware, position: float, velocity: float, kp: float, kd: float,
                   torque: float, nearest: bool = False) -> bytes:
    """The 8-byte command frame (values clamped to the firmware's ranges).

    ``nearest`` encodes each value to the nearest quantum instead of truncating: the drive
    decodes the integer as it is, so a truncated command is up to one quantum low, half a
    quantum on average (-2.9 mN m of torque on V2). (Zero itself lies halfway between two
    quanta of the symmetric ranges: it is half a quantum off either way.)
    A command that would encode as one of the special frames (every field at its maximum)
    has its kd field lowered by one quantum, so it can never be taken for enable, disable
    or set-zero.
    """
    p = float_to_uint(position, *firmware.position, POSITION_BITS, nearest)
    v = float_to_uint(velocity, *firmware.velocity, FIELD_BITS, nearest)
    kp_ = float_to_uint(kp, *firmware.kp, FIELD_BITS, nearest)
    kd_ = float_to_uint(kd, *firmware.kd, FIELD_BITS, nearest)
    t = float_to_uint(torque, *firmware.torque, FIELD_BITS, nearest)
    frame = _pack_command(p, v, kp_, kd_, t)
    if frame in SPECIAL_FRAMES:
        frame = _pack_command(p, v, kp_, kd_ - 1, t)
    return frame


def _pack_command(p: int, v: int, kp: int, kd: int, t: int) -> bytes:
    return bytes((p >> 8, p & 0xFF, v >> 4, ((v & 0xF) << 4) | (kp >> 8), kp & 0xFF,
                  kd >> 4, ((kd & 0xF) << 4) | (t >> 8), t & 0xFF))


def decode_command(firmware: Firmware, data: bytes) -> MotorCommand:
    """Decode an 8-byte command frame (the drive's side; used by the emulator)."""
    if len(data) != 8:
        raise DataFormatError(f"a command frame has 8 bytes, got {len(data)}: {bytes(data).hex()}")
    p = (data[0] << 8) | data[1]
    v = (data[2] << 4) | (data[3] >> 4)
    kp = ((data[3] & 0xF) << 8) | data[4]
    kd = (data[5] << 4) | (data[6] >> 4)
    t = ((data[6] & 0xF) << 8) | data[7]
    return MotorCommand(
        uint_to_float(p, *firmware.position, POSITION_BITS),
        uint_to_float(v, *firmware.velocity, FIELD_BITS),
        uint_to_float(kp, *firmware.kp, FIELD_BITS),
        uint_to_float(kd, *firmware.kd, FIELD_BITS),
        uint_to_float(t, *firmware.torque, FIELD_BITS))


def encode_reply(firmware: Firmware, motor_id: int, position: float, velocity: float,
                 torque: float, temperature: float = 25.0, error: int = 0) -> bytes:
    """A reply frame of ``firmware.reply_bytes`` bytes (the drive's side).

    The position wraps (the drive's counter), velocity and torque are clamped.
    """
    if not 0 <= motor_id <= 0xFF:
        raise DataFormatError(f"a reply carries the motor id in one byte, got {motor_id}")
    p = wrap_to_uint(position, *firmware.position, POSITION_BITS)
    v = float_to_uint(velocity, *firmware.velocity, FIELD_BITS)
    t = float_to_uint(torque, *firmware.torque, FIELD_BITS)
    frame = bytes((motor_id, p >> 8, p & 0xFF, v >> 4, ((v & 0xF) << 4) | (t >> 8), t & 0xFF))
    if firmware.reply_bytes == 8:
        temp = min(max(int(round(temperature)), 0), 0xFF)
        frame += bytes((temp, int(error) & 0xFF))
    return frame


def decode_reply(firmware: Firmware, data: bytes) -> MotorReply:
    """Decode a 6- or 8-byte reply frame (the length decides, not the firmware)."""
    if len(data) not in (6, 8):
        raise DataFormatError(f"a reply frame has 6 or 8 bytes, got {len(data)}: "
                              f"{bytes(data).hex()}")
    p = (data[1] << 8) | data[2]
    v = (data[3] << 4) | (data[4] >> 4)
    t = ((data[4] & 0xF) << 8) | data[5]
    temperature, error = (float(data[6]), int(data[7])) if len(data) == 8 else (None, 0)
    return MotorReply(
        int(data[0]),
        uint_to_float(p, *firmware.position, POSITION_BITS),
        uint_to_float(v, *firmware.velocity, FIELD_BITS),
        uint_to_float(t, *firmware.torque, FIELD_BITS),
        temperature, error)


def special_kind(data: bytes) -> str | None:
    """``"enable"``, ``"disable"``, ``"set_zero"`` for a special frame, else ``None``."""
    return SPECIAL_FRAMES.get(bytes(data))


def error_name(code: int) -> str:
    """Name of a motor error code (``"unknown (n)"`` for codes outside the table)."""
    return ERROR_CODES.get(int(code), f"unknown ({int(code)})")
