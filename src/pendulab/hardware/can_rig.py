"""Two AK80-6 drives on a python-can bus behind the :class:`~pendulab.contracts.Rig` protocol.

Any python-can interface works (socketcan, pcan, virtual, ...). Every cycle sends both
command frames first and then awaits both replies (SPEC.md 10: USB adapters add latency),
until ``reply_timeout``. A missing reply leaves that motor's reading stale (its ``age``
grows; the loop's watchdog decides); a reply that arrives late is used at the next
exchange, counted as late; a frame the bus refuses to send counts as a bus error and its
reply as missing. python-can is the optional extra ``hardware``.
"""

from __future__ import annotations

import dataclasses
import time
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any, TypedDict

import numpy as np

from .._typing import ArrayLike
from ..contracts import RigRanges, RigState, command_array
from ..errors import DataFormatError, OptionError, SafetyError, require
from .codec import DISABLE, ENABLE, SET_ZERO, decode_reply, encode_command, half_quanta
from .motor import MASTER_ID, MotorConfig, TurnCounter, check_motor_pair

__all__ = ["CanRig", "open_bus"]


class _Counts(TypedDict):
    """The rig's traffic counters (``missed`` and ``late`` per motor)."""

    exchanges: int
    missed: list[int]
    late: list[int]
    ignored: int
    bus_errors: int


def open_bus(interface: str, channel: str | int | None = None, bitrate: int = 1_000_000,
             **options: Any) -> Any:
    """A python-can bus (classical CAN at ``bitrate`` bit/s; SPEC.md 10 uses 1 Mbit/s).

    ``options`` go to ``can.Bus``; a bus that cannot be opened is an :class:`OptionError`.
    """
    can = require("can", "hardware", "the CAN motor driver")
    kwargs = dict(options)
    if interface != "virtual":
        kwargs["bitrate"] = bitrate
    try:
        return can.Bus(interface=interface, channel=channel, **kwargs)
    except (can.CanError, OSError, ValueError, ImportError) as exc:
        raise OptionError(f"cannot open CAN interface {interface!r} channel {channel!r}: {exc}"
                          ) from exc


#: Longest wait (s) for replies, for the enable and after a set-zero.
MAX_WAIT = 10.0


class CanRig:
    """The two motors (shoulder, elbow) of the rig on one CAN bus.

    ``bus`` is an open python-can bus; ``motors`` two :class:`MotorConfig`.
    ``reply_timeout`` (s) bounds the wait for the replies of one exchange,
    ``enable_timeout`` (s) that for the enable/disable replies. ``set_zero`` makes
    :meth:`start` declare the current pose the joint zero (the drives are silent for
    ``zero_silence`` s after it). Replies are accepted from CAN id ``reply_id`` (the host's
    id; ``None`` accepts any id that is not a motor's). ``centre_readings`` reads each reply
    field at the centre of its quantum: the drives truncate (SPEC.md 10), so the plain
    inverse reads up to one quantum low, half a quantum on average (-0.019 rad/s at rest on
    V2), a bias the high velocity gains of a balancing LQR turn into torque (about 1.3 N m
    on the acrobot: it balanced 0.2 and 0.5 rad off the upright); ``False`` reads the plain
    inverse. ``centre_commands`` encodes each command field to the nearest quantum: a
    truncated one is half a torque quantum low on average (-2.9 mN m), a bias on a
    compensated passive joint that held the virtual acrobot about 0.1 rad off the upright
    (its balance's static gain is some 30 rad per N m of shoulder torque); ``False``
    truncates. ``clock()`` (s) stamps the readings and measures their age (default
    ``time.perf_counter``; a lockstep emulator's simulated clock); the waits for replies
    always run on the wall clock.
    """

    def __init__(self, bus: Any, motors: Sequence[MotorConfig], *, reply_timeout: float = 0.003,
                 enable_timeout: float = 0.1, set_zero: bool = False, zero_silence: float = 1.5,
                 reply_id: int | None = MASTER_ID, owns_bus: bool = False,
                 centre_readings: bool = True, centre_commands: bool = True,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        self._can = require("can", "hardware", "the CAN motor driver")
        self.motors = check_motor_pair(motors)
        for name, value in (("reply_timeout", reply_timeout), ("enable_timeout", enable_timeout),
                            ("zero_silence", zero_silence)):
            if not (np.isfinite(value) and 0 < value <= MAX_WAIT):
                raise OptionError(f"{name} must be a positive number of seconds, at most "
                                  f"{MAX_WAIT:g}, got {value}")
        self.bus = bus
        self.reply_timeout = float(reply_timeout)
        self.enable_timeout = float(enable_timeout)
        self.zero_silence = float(zero_silence)
        self.set_zero_on_start = bool(set_zero)
        self.reply_id = reply_id
        self.clock = clock
        self._owns_bus = owns_bus
        self._index = {m.motor_id: j for j, m in enumerate(self.motors)}
        self._turns = [TurnCounter.for_firmware(m.firmware) for m in self.motors]
        self.centre_readings = bool(centre_readings)
        self.centre_commands = bool(centre_commands)
        self._half = [half_quanta(m.firmware) if centre_readings else (0.0, 0.0, 0.0)
                      for m in self.motors]
        self._x = np.zeros(4)
        self._tau = np.zeros(2)
        self._temperature = np.full(2, np.nan)
        self._stamp = np.full(2, -np.inf)
        self._sampled = np.full(2, -np.inf)
        # send times of the frames not answered yet, per motor (replies come in order)
        self._unanswered: list[deque] = [deque(maxlen=16), deque(maxlen=16)]
        self._error = [0, 0]
        self.enabled = False
        self.disable_confirmed = [False, False]
        self.counts: _Counts = {"exchanges": 0, "missed": [0, 0], "late": [0, 0], "ignored": 0,
                       "bus_errors": 0}

    # --- construction -------------------------------------------------------------------
    @classmethod
    def open(cls, interface: str, channel: str | int | None, motors: Sequence[MotorConfig],
             *, bitrate: int = 1_000_000, bus_options: dict[str, Any] | None = None,
             **options: Any) -> CanRig:
        """Open the bus (see :func:`open_bus`) and build the rig, which then owns the bus."""
        motors = check_motor_pair(motors)  # refuse bad configuration before opening anything
        bus = open_bus(interface, channel, bitrate, **(bus_options or {}))
        try:
            return cls(bus, motors, owns_bus=True, **options)
        except BaseException:
            bus.shutdown()
            raise

    def close(self) -> None:
        """Shut the bus down if this rig opened it."""
        if self._owns_bus:
            self.bus.shutdown()
            self._owns_bus = False

    def __enter__(self) -> CanRig:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
        self.close()

    # --- Rig protocol -------------------------------------------------------------------
    def start(self) -> RigState:
        """Enable both motors (and set the zero if asked); return the first reading."""
        self.enable()
        if self.set_zero_on_start:
            self.set_zero()
        return self.read()

    def read(self) -> RigState:
        """The latest reading (joint frame); ``age`` is measured now."""
        if not np.all(np.isfinite(self._stamp)):
            missing = [m.motor_id for m, s in zip(self.motors, self._stamp, strict=True)
                       if not np.isfinite(s)]
            raise SafetyError(f"no reading yet from motor(s) {missing}; call start() first")
        return RigState(self._x.copy(), self._tau.copy(), self._stamp.copy(),
                        self._sampled.copy(), self.clock() - self._stamp,
                        (self._error[0], self._error[1]), self._temperature.copy())

    def command(self, tau: ArrayLike, kp: ArrayLike = 0.0, kd: ArrayLike = 0.0,
                q_des: ArrayLike = 0.0, dq_des: ArrayLike = 0.0) -> None:
        """Send the impedance command of both joints, then await both replies.

        Scalars or (2,) (joint frame): N m, N m/rad, N m s/rad, rad, rad/s.
        """
        cmd = command_array(tau, kp, kd, q_des, dq_des)
        frames = []
        for j, motor in enumerate(self.motors):
            p, v, t = motor.to_motor(cmd[3, j], cmd[4, j], cmd[0, j])
            frames.append(encode_command(motor.firmware, p, v, cmd[1, j], cmd[2, j], t,
                                         self.centre_commands))
        self._exchange(frames, self.reply_timeout)

    def stop(self) -> None:
        """Zero torque, then disable both motors (retried up to 3 times each). Never raises.

        A disable counts as confirmed by a reply that arrives after the DISABLE frame.
        Replies still due to earlier frames are first awaited (up to ``enable_timeout``) and
        then written off (as every exchange does), so only a reply later than that
        (indistinguishable on the bus) could still pass for the answer.
        """
        try:
            self.command(np.zeros(2))
            self._settle(self.enable_timeout)
        except Exception:  # noqa: BLE001 - stopping must go on whatever the bus says
            self.counts["bus_errors"] += 1
        confirmed = [False, False]
        for _ in range(3):
            todo = [j for j in range(2) if not confirmed[j]]
            if not todo:
                break
            try:
                got = self._exchange([DISABLE if j in todo else None for j in range(2)],
                                     self.enable_timeout)
            except Exception:  # noqa: BLE001
                self.counts["bus_errors"] += 1
                continue
            confirmed = [c or g for c, g in zip(confirmed, got, strict=True)]
        self.disable_confirmed = confirmed
        self.enabled = False

    def ranges(self) -> RigRanges:
        """Joint-frame bounds from the firmware ranges and the zero offsets."""
        m1, m2 = self.motors
        return RigRanges((m1.max_joint_position, m2.max_joint_position),
                         (m1.firmware.max_velocity, m2.firmware.max_velocity),
                         (m1.firmware.max_torque, m2.firmware.max_torque))

    def describe(self) -> dict[str, Any]:
        """Metadata for the run record."""
        return {
            "rig": "can",
            "channel": str(getattr(self.bus, "channel_info", "")),
            "motors": [{"motor_id": m.motor_id, "firmware": m.firmware.name,
                        "direction": m.direction, "zero_offset": m.zero_offset,
                        "sign": m.sign} for m in self.motors],
            "reply_timeout": self.reply_timeout, "centre_readings": self.centre_readings,
            "centre_commands": self.centre_commands,
            "counts": self.counts,
            "disable_confirmed": list(self.disable_confirmed),
        }

    # --- special frames -----------------------------------------------------------------
    def enable(self) -> None:
        """Enter motor mode on both drives; raises :class:`SafetyError` if one is silent."""
        got = self._exchange([ENABLE, ENABLE], self.enable_timeout)
        self.enabled = True
        if not all(got):
            missing = [m.motor_id for m, g in zip(self.motors, got, strict=True) if not g]
            self.stop()
            raise SafetyError(
                f"motor(s) {missing} did not answer the enable frame within "
                f"{self.enable_timeout * 1e3:.0f} ms; check power, wiring, bitrate and ids "
                f"(expected ids {[m.motor_id for m in self.motors]})")

    def set_zero(self) -> None:
        """Declare the current pose the joint zero (pendulum hanging at rest).

        The drives are silent for ``zero_silence`` s; afterwards a zero-torque exchange
        must be answered by both, else :class:`SafetyError`.
        """
        self._exchange([SET_ZERO, SET_ZERO], None)
        time.sleep(self.zero_silence)
        self._drain(count=False)
        for pending in self._unanswered:
            pending.clear()
        m1, m2 = (dataclasses.replace(m, zero_offset=0.0) for m in self.motors)
        self.motors = (m1, m2)
        for counter in self._turns:
            counter.reset()
        self._stamp[:] = -np.inf
        self.command(np.zeros(2))
        if not np.all(np.isfinite(self._stamp)):
            raise SafetyError(f"no reply {self.zero_silence:.2f} s after set-zero; the drives "
                              "may need a longer silent period (zero_silence)")

    # --- bus traffic --------------------------------------------------------------------
    def _exchange(self, payloads: Sequence[bytes | None], timeout: float | None) -> list[bool]:
        """Send one frame per motor (``None``: none), then await the replies.

        The wait lasts until ``timeout`` s (``None``: do not wait). Returns which motors
        answered.
        """
        self._drain()
        # Frames still unanswered now (their wait and the drain are over) count as lost: a
        # reply that comes after all is paired with a newer send time (its data then look a
        # few ms fresher than they are, well inside the jump tolerance), instead of every
        # later reply being paired with a send time one lost frame older.
        for pending in self._unanswered:
            pending.clear()
        can = self._can
        got = [data is None for data in payloads]
        for j, (motor, data) in enumerate(zip(self.motors, payloads, strict=True)):
            if data is None:
                continue
            try:
                self.bus.send(can.Message(arbitration_id=motor.motor_id, data=data,
                                          is_extended_id=False))
            except can.CanError:  # e.g. a full transmit queue: no reply will come
                self.counts["bus_errors"] += 1
                continue
            self._unanswered[j].append(self.clock())
        self.counts["exchanges"] += 1
        if timeout is None:
            return got
        deadline = time.perf_counter() + timeout
        while not all(got):
            # a reply already waiting is taken even past the deadline (the process may have
            # been descheduled since the sends): only the wait is bounded
            remaining = deadline - time.perf_counter()
            msg = self.bus.recv(max(0.0, remaining))
            if msg is None:
                break
            answered = self._accept(msg)
            if answered is not None:
                got[answered] = True
            elif remaining <= 0:
                break
        for j, (data, g) in enumerate(zip(payloads, got, strict=True)):
            if data is not None and not g:
                self.counts["missed"][j] += 1
        return [g and data is not None for data, g in zip(payloads, got, strict=True)]

    def _settle(self, timeout: float) -> None:
        """Take in the replies still due to frames sent, for at most ``timeout`` s."""
        deadline = time.perf_counter() + timeout
        while any(self._unanswered):
            remaining = deadline - time.perf_counter()
            if remaining <= 0:
                return
            j = self._accept(self.bus.recv(remaining))
            if j is not None:
                self.counts["late"][j] += 1

    def _drain(self, count: bool = True) -> None:
        """Take in replies that arrived since the last exchange (late ones)."""
        while True:
            msg = self.bus.recv(0.0)
            if msg is None:
                return
            j = self._accept(msg)
            if j is not None and count:
                self.counts["late"][j] += 1

    def _accept(self, msg: Any) -> int | None:
        """Update the reading from a reply frame; return the motor index (or ``None``)."""
        if msg is None:
            return None
        if msg.is_error_frame:
            self.counts["bus_errors"] += 1
            return None
        if (msg.is_extended_id or msg.is_remote_frame or msg.arbitration_id in self._index
                or (self.reply_id is not None and msg.arbitration_id != self.reply_id)
                or len(msg.data) not in (6, 8)):
            self.counts["ignored"] += 1
            return None
        j = self._index.get(msg.data[0])
        if j is None:
            self.counts["ignored"] += 1
            return None
        motor = self.motors[j]
        try:
            reply = decode_reply(motor.firmware, msg.data)
        except DataFormatError:
            self.counts["ignored"] += 1
            return None
        hp, hv, ht = self._half[j]
        position = self._turns[j].update(reply.position) + hp
        q, dq, tau = motor.to_joint(position, reply.velocity + hv, reply.torque + ht)
        self._x[j], self._x[2 + j], self._tau[j] = q, dq, tau
        self._temperature[j] = np.nan if reply.temperature is None else reply.temperature
        self._error[j] = reply.error
        self._stamp[j] = self.clock()
        self._sampled[j] = (self._unanswered[j].popleft() if self._unanswered[j]
                            else self._stamp[j])
        return j
