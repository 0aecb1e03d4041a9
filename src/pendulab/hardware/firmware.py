"""Firmware ranges of the AK80-6 in MIT mode (SPEC.md 10), as configuration data.

The drive maps each field of a frame linearly onto an unsigned integer over a range that
depends on the firmware. A :class:`Firmware` holds those ranges; :data:`FIRMWARES` lists
the known versions. Add a version by adding an entry (no code change elsewhere).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import OptionError

__all__ = ["Firmware", "FIRMWARES", "DEFAULT_FIRMWARE", "get_firmware", "Range"]

#: A closed interval ``(low, high)``.
Range = tuple[float, float]


@dataclass(frozen=True)
class Firmware:
    """Field ranges of one firmware version (motor frame, SI units).

    ``position`` (rad), ``velocity`` (rad/s), ``kp`` (N m/rad), ``kd`` (N m s/rad) and
    ``torque`` (N m) are the ranges the 16/12/12/12/12-bit fields span. ``axis_sign`` is
    the sign between the drive's positive direction and the joint's (before the per-motor
    mounting direction). ``reply_bytes`` is the length of the reply frames it sends (6, or
    8 with temperature and error code).
    """

    name: str
    position: Range
    velocity: Range
    kp: Range
    kd: Range
    torque: Range
    axis_sign: int
    reply_bytes: int = 8

    def __post_init__(self) -> None:
        for field in ("position", "velocity", "kp", "kd", "torque"):
            low, high = getattr(self, field)
            if not low < high:
                raise OptionError(f"firmware {self.name}: {field} range must have low < high, "
                                  f"got ({low}, {high})")
        if self.axis_sign not in (-1, 1):
            raise OptionError(f"firmware {self.name}: axis_sign must be +1 or -1, "
                              f"got {self.axis_sign}")
        if self.reply_bytes not in (6, 8):
            raise OptionError(f"firmware {self.name}: reply_bytes must be 6 or 8, "
                              f"got {self.reply_bytes}")

    @property
    def max_position(self) -> float:
        """Largest |position| (rad) the frames can carry."""
        return min(-self.position[0], self.position[1])

    @property
    def max_velocity(self) -> float:
        """Largest |velocity| (rad/s) the frames can carry."""
        return min(-self.velocity[0], self.velocity[1])

    @property
    def max_torque(self) -> float:
        """Largest |torque| (N m) the frames can carry."""
        return min(-self.torque[0], self.torque[1])


#: Known firmware versions (SPEC.md 10). The reply length of V1 and V1.1 is 6 bytes (no
#: temperature or error code); V2 sends 8.
FIRMWARES: dict[str, Firmware] = {
    fw.name: fw for fw in (
        Firmware("AK80-6-V1", (-95.5, 95.5), (-45.0, 45.0), (0.0, 500.0), (0.0, 5.0),
                 (-18.0, 18.0), axis_sign=-1, reply_bytes=6),
        Firmware("AK80-6-V1.1", (-12.5, 12.5), (-22.5, 22.5), (0.0, 500.0), (0.0, 5.0),
                 (-12.0, 12.0), axis_sign=-1, reply_bytes=6),
        Firmware("AK80-6-V2", (-12.5, 12.5), (-76.0, 76.0), (0.0, 500.0), (0.0, 5.0),
                 (-12.0, 12.0), axis_sign=1, reply_bytes=8),
    )
}
DEFAULT_FIRMWARE = "AK80-6-V2"


def get_firmware(name: str | Firmware) -> Firmware:
    """The firmware called ``name`` (case-insensitive), or raise :class:`OptionError`."""
    if isinstance(name, Firmware):
        return name
    for key, fw in FIRMWARES.items():
        if key.lower() == str(name).strip().lower():
            return fw
    raise OptionError(f"unknown motor firmware {name!r}; expected one of {', '.join(FIRMWARES)}")
