"""The rig: AK80-6 MIT-mode codec, CAN motor rig, safety, real-time loop and recording.

``import pendulab.hardware`` works without python-can; the CAN rig imports it (the extra
``hardware``) when built. The simulated rig (:mod:`~pendulab.hardware.simulated`) and the
motor emulator (:mod:`~pendulab.hardware.emulator`) integrate the model with
:mod:`pendulab.dynamics.integrators`: this package never imports the simulator. The
``Rig`` protocol itself is in :mod:`pendulab.contracts` (re-exported here).
"""

from ..contracts import Rig, RigRanges, RigState, command_array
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
from .emulator import DriveEvent, Fault, MotorEmulator, emulated_rig
from .firmware import DEFAULT_FIRMWARE, FIRMWARES, Firmware, get_firmware
from .loop import LoopOptions, run
from .motor import MASTER_ID, MotorConfig, TurnCounter, check_motor_pair
from .recorder import Recorder, timing_stats
from .result import STOP_REASONS, RunResult, load_run
from .safety import SafetyLimits, SafetyMonitor
from .simulated import SimulatedRig

__all__ = [
    "CanRig", "DEFAULT_FIRMWARE", "DISABLE", "DriveEvent", "ENABLE", "ERROR_CODES", "FIRMWARES",
    "Fault", "Firmware", "LoopOptions", "MASTER_ID", "MotorCommand", "MotorConfig",
    "MotorEmulator", "MotorReply", "Recorder", "Rig", "RigRanges", "RigState", "RunResult",
    "SET_ZERO", "STOP_REASONS", "SafetyLimits", "SafetyMonitor", "SimulatedRig", "TurnCounter",
    "check_motor_pair", "command_array", "decode_command", "decode_reply",
    "emulated_rig", "encode_command", "encode_reply", "get_firmware", "impedance_torque",
    "load_run", "open_bus", "position_period", "run", "special_kind", "timing_stats",
]
