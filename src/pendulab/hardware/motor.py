"""One motor's frame: CAN id, firmware, axis sign, zero offset and turn counting.

The drive reports its output-shaft position ``p`` (motor frame). The joint angle is
``q = sign (p - zero_offset)`` with ``sign = firmware.axis_sign * direction``: velocities and
torques change by ``sign`` only. Reported positions wrap at the firmware range;
:class:`TurnCounter` keeps the continuous angle.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from ..errors import OptionError
from .codec import position_period
from .firmware import DEFAULT_FIRMWARE, Firmware, get_firmware

__all__ = ["MotorConfig", "TurnCounter", "check_motor_pair", "MASTER_ID"]

#: CAN id the drives send their replies with (the host's id); not usable by a motor.
MASTER_ID = 0


@dataclass(frozen=True)
class MotorConfig:
    """How one AK80-6 is addressed and mounted.

    ``motor_id`` is the 11-bit CAN id (1..255: replies carry it in one byte),
    ``direction`` the mounting direction (+1 or -1, on top of the firmware's axis sign),
    ``zero_offset`` the motor position (rad, motor frame) at the joint's zero.
    """

    motor_id: int
    firmware: Firmware = field(default_factory=lambda: get_firmware(DEFAULT_FIRMWARE))
    direction: int = 1
    zero_offset: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "firmware", get_firmware(self.firmware))
        if isinstance(self.motor_id, bool) or not isinstance(self.motor_id, int) \
                or not MASTER_ID < self.motor_id <= 0xFF:
            raise OptionError(f"motor id must be an integer in 1..255, got {self.motor_id!r}")
        if self.direction not in (-1, 1):
            raise OptionError(f"motor {self.motor_id}: direction must be +1 or -1, "
                              f"got {self.direction!r}")
        if not abs(self.zero_offset) < self.firmware.max_position:
            raise OptionError(
                f"motor {self.motor_id}: zero offset {self.zero_offset} rad is outside the "
                f"{self.firmware.name} position range +-{self.firmware.max_position} rad")

    @property
    def sign(self) -> int:
        """Sign from motor frame to joint frame."""
        return self.firmware.axis_sign * self.direction

    @property
    def max_joint_position(self) -> float:
        """Largest |q| (rad) that stays inside the motor's position range."""
        return self.firmware.max_position - abs(self.zero_offset)

    def to_joint(self, position: float, velocity: float, torque: float
                 ) -> tuple[float, float, float]:
        """Motor-frame ``(p, v, tau)`` to joint-frame ``(q, dq, tau)``."""
        s = self.sign
        return s * (position - self.zero_offset), s * velocity, s * torque

    def to_motor(self, position: float, velocity: float, torque: float
                 ) -> tuple[float, float, float]:
        """Joint-frame ``(q, dq, tau)`` to motor-frame ``(p, v, tau)``."""
        s = self.sign
        return s * position + self.zero_offset, s * velocity, s * torque


class TurnCounter:
    """Continuous position from positions that wrap with ``period`` (rad).

    A change of more than half a period between two readings is taken as a wrap.
    """

    def __init__(self, period: float) -> None:
        if not period > 0:
            raise OptionError(f"wrap period must be positive, got {period}")
        self.period = float(period)
        self.reset()

    @classmethod
    def for_firmware(cls, firmware: Firmware) -> TurnCounter:
        """A counter for the position field of ``firmware``."""
        return cls(position_period(firmware))

    def reset(self) -> None:
        """Forget the turn count (the next reading is taken as it is)."""
        self.turns = 0
        self._last: float | None = None

    def update(self, raw: float) -> float:
        """The continuous position for a new wrapped reading ``raw`` (rad)."""
        if self._last is not None:
            change = raw - self._last
            if change > 0.5 * self.period:
                self.turns -= 1
            elif change < -0.5 * self.period:
                self.turns += 1
        self._last = raw
        return raw + self.turns * self.period


def check_motor_pair(motors: Sequence[MotorConfig]) -> tuple[MotorConfig, MotorConfig]:
    """Check that ``motors`` is two :class:`MotorConfig` with different ids."""
    motors = tuple(motors)
    if len(motors) != 2 or not all(isinstance(m, MotorConfig) for m in motors):
        raise OptionError(f"the rig needs exactly two MotorConfig (shoulder, elbow), "
                          f"got {motors!r}")
    if motors[0].motor_id == motors[1].motor_id:
        raise OptionError(f"the two motors need different CAN ids, got "
                          f"{motors[0].motor_id} twice")
    return motors  # type: ignore[return-value]
