"""The rig: AK80-6 MIT-mode codec, CAN motor rig, safety, real-time loop and recording.

``import pendulab.hardware`` works without python-can; the CAN rig imports it (the extra
``hardware``) when built. The simulated rig and the motor emulator live in
:mod:`pendulab.sim` (this package never imports the simulator).
"""

from .can_rig import CanRig, open_bus
from .codec import (
    DISABLE,
    ENABLE,
    ERROR_CODES,
    SET_ZERO,
    MotorCommand,
    MotorReply,
    decode_command,
    decode_reply,
    encode_command,
    encode_reply,
    position_period,
    special_kind,
)
from .drive import impedance_torque
from .firmware import DEFAULT_FIRMWARE, FIRMWARES, Firmware, get_firmware
from .loop import LoopOptions, check_controller, run
from .motor import MASTER_ID, MotorConfig, TurnCounter, check_motor_pair
from .recorder import Recorder, timing_stats
from .result import STOP_REASONS, RunResult, load_run
from .rig import Rig, RigRanges, RigState, command_array
from .safety import SafetyLimits, SafetyMonitor

__all__ = [
    "CanRig", "DEFAULT_FIRMWARE", "DISABLE", "ENABLE", "ERROR_CODES", "FIRMWARES", "Firmware",
    "LoopOptions", "MASTER_ID", "MotorCommand", "MotorConfig", "MotorReply", "Recorder", "Rig",
    "RigRanges", "RigState", "RunResult", "SET_ZERO", "STOP_REASONS", "SafetyLimits",
    "SafetyMonitor", "TurnCounter", "check_controller", "check_motor_pair", "command_array",
    "decode_command", "decode_reply", "encode_command", "encode_reply", "get_firmware",
    "impedance_torque", "load_run", "open_bus", "position_period", "run", "special_kind",
    "timing_stats",
]
