"""A pair of simulated AK80-6 drives answering MIT-mode frames on a python-can bus.

The :class:`MotorEmulator` listens on a bus (e.g. python-can's ``virtual`` interface) in a
thread, integrates the pendulum model on the wall clock under the drives' impedance law
(:func:`~pendulab.hardware.simulated.advance_drives`), and answers every frame after
``latency`` s with a quantised reply of the firmware's layout, as the real drives do: so the
CAN rig, the loop and the CLI run end to end without hardware. Faults (:class:`Fault`) drop or delay
replies, report error codes or make the position jump, at seeded random.
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
import uuid
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._typing import ArrayLike
from ..dynamics.angles import HANGING
from ..dynamics.integrators import method_id
from ..errors import OptionError, require
from ..params import ModelParams
from .can_rig import CanRig
from .codec import decode_command, encode_reply, special_kind
from .drive import impedance_torque
from .motor import MASTER_ID, MotorConfig, check_motor_pair
from .simulated import advance_drives

__all__ = ["DriveEvent", "Fault", "FAULT_KINDS", "MotorEmulator", "emulated_rig"]

#: ``drop``: no reply; ``late``: reply ``value`` s later; ``error``: error code ``value`` in
#: the replies; ``jump``: the encoder reads ``value`` rad more.
FAULT_KINDS = ("drop", "late", "error", "jump")


@dataclass(frozen=True)
class Fault:
    """A fault of motor ``motor_id`` (``None``: both), hitting each reply with ``probability``.

    Active from ``start`` to ``stop`` s after the first enable frame; ``value`` as
    :data:`FAULT_KINDS` says (s, error code or rad).
    """

    kind: str
    motor_id: int | None = None
    start: float = 0.0
    stop: float = math.inf
    probability: float = 1.0
    value: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise OptionError(f"unknown fault {self.kind!r}; expected one of {FAULT_KINDS}")
        if not 0.0 <= self.probability <= 1.0:
            raise OptionError(f"fault probability must be in [0, 1], got {self.probability}")
        if not self.start < self.stop:
            raise OptionError(f"fault needs start < stop, got {self.start} and {self.stop}")
        if self.kind == "late" and not self.value > 0:
            raise OptionError(f"a late fault needs a delay value > 0 s, got {self.value}")
        if self.kind == "error" and not 1 <= self.value <= 255:
            raise OptionError(f"an error fault needs a code in 1..255, got {self.value}")

    def active(self, motor_id: int, t: float) -> bool:
        """Whether the fault concerns ``motor_id`` at ``t`` s after the first enable."""
        return (self.motor_id is None or self.motor_id == motor_id) and \
            self.start <= t < self.stop


@dataclass(frozen=True)
class DriveEvent:
    """A special frame or a change of gains received by ``motor_id`` at ``t``.

    ``kind`` is ``enable``, ``disable``, ``set_zero`` or ``gains`` (a command whose kp or kd
    differs from the drive's previous one; ``kp`` N m/rad, ``kd`` N m s/rad and ``torque``
    N m are that command's). ``t`` is in s, on the emulator's :meth:`~MotorEmulator.clock`.
    """

    t: float
    motor_id: int
    kind: str
    kp: float = 0.0
    kd: float = 0.0
    torque: float = 0.0


class _Drive:
    """The state of one emulated drive (motor frame: ``p = sign q + zero``)."""

    def __init__(self, config: MotorConfig) -> None:
        self.config = config
        self.zero = config.zero_offset
        self.enabled = False
        self.command = (0.0, 0.0, 0.0, 0.0, 0.0)  # p_des, v_des, kp, kd, tau_ff
        self.silent_until = -math.inf


class MotorEmulator:
    """Two AK80-6 drives on ``bus`` moving the pendulum ``params`` from ``x0``.

    ``motors`` give ids, firmware and mounting (the same as the host's). ``latency`` (s)
    from a frame to its reply; ``dt_sim`` (s) the largest integration substep;
    ``zero_silence`` (s) the silent period after set-zero; ``velocity_noise`` (rad/s) and
    ``torque_noise`` (N m) standard deviations of the replies; ``faults`` a sequence of
    :class:`Fault` drawn with ``seed``. ``events`` lists the :class:`DriveEvent` received.
    ``step`` (s) runs the pendulum in lockstep instead of on the wall clock: each command
    frame to the first drive advances it by ``step`` under the drives' previous commands
    (a reply is then the state at its command's arrival, as on the wall clock), so a
    loaded machine changes nothing (run the loop unpaced, ``LoopOptions(pace=False)``).
    In lockstep no thread serves the bus: :meth:`pump` handles the frames waiting on it
    and sends the replies due before it returns (:func:`emulated_rig` calls it from each
    frame the host sends), every time is simulated (:meth:`clock`: the faults' windows,
    ``late`` delays, the events' times), replies are due at once (``latency`` is a wall
    clock matter) and set-zero has no silent period. The same seed then gives the same
    frames, bit for bit, however loaded the machine is.
    """

    def __init__(self, bus: Any, params: ModelParams, motors: Sequence[MotorConfig], *,
                 x0: ArrayLike = HANGING, latency: float = 1e-4, dt_sim: float = 1e-4,
                 integrator: str = "rk4", zero_silence: float = 1.0,
                 velocity_noise: float = 0.0, torque_noise: float = 0.0,
                 temperature: float = 30.0, faults: Sequence[Fault] = (), seed: int = 0,
                 reply_id: int = MASTER_ID, step: float | None = None) -> None:
        self._can = require("can", "hardware", "the motor emulator")
        for name, value in (("latency", latency), ("zero_silence", zero_silence),
                            ("velocity_noise", velocity_noise), ("torque_noise", torque_noise)):
            if not (math.isfinite(value) and value >= 0):
                raise OptionError(f"{name} must be >= 0, got {value}")
        if not dt_sim > 0:
            raise OptionError(f"dt_sim must be positive, got {dt_sim}")
        if step is not None and not (math.isfinite(step) and step > 0):
            raise OptionError(f"step must be a positive time in s, got {step}")
        self.step = step
        self.bus = bus
        self.params = params
        self._drives = [_Drive(m) for m in check_motor_pair(motors)]
        self._index = {d.config.motor_id: j for j, d in enumerate(self._drives)}
        self._pv = params.plant_array()
        self._method = method_id(integrator)
        self.latency, self.dt_sim, self.zero_silence = latency, dt_sim, zero_silence
        self.velocity_noise, self.torque_noise = velocity_noise, torque_noise
        self.temperature = temperature
        self.faults = tuple(faults)
        self.reply_id = reply_id
        self._rng = np.random.default_rng(seed)
        self._x = np.array(x0, dtype=np.float64).reshape(4)
        self._law = np.zeros((6, 2))  # joint-frame drive array of advance_drives
        self._applied = advance_drives(self._method, self._pv, self._x.copy(), self._law, 0.0,
                                       dt_sim)  # compiles or loads the kernel now, not mid-run
        self._t_sim: float | None = None  # clock time the state refers to
        self._clock = 0.0  # simulated time of a lockstep emulator (s)
        self._t_enable: float | None = None
        self._pending: list[tuple[float, int, bytes]] = []  # (due time, motor index, data)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.events: list[DriveEvent] = []
        self.counts = {"commands": 0, "replies": 0, "dropped": 0, "late": 0, "ignored": 0}

    # --- life cycle ---------------------------------------------------------------------
    @property
    def lockstep(self) -> bool:
        """Whether the pendulum advances by ``step`` per command (no thread, simulated time)."""
        return self.step is not None

    def clock(self) -> float:
        """The emulator's time (s): simulated in lockstep, else ``time.perf_counter()``."""
        return self._clock if self.lockstep else time.perf_counter()

    def start(self) -> MotorEmulator:
        """Start answering frames (in a daemon thread; in lockstep, by :meth:`pump`)."""
        if self.lockstep:
            self._t_sim = self._clock
            return self
        if self._thread is None:
            self._t_sim = time.perf_counter()
            self._thread = threading.Thread(target=self._serve, name="ak80-emulator",
                                            daemon=True)
            self._thread.start()
        return self

    def stop(self) -> None:
        """Stop the thread (pending replies are discarded)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None

    def __enter__(self) -> MotorEmulator:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # --- observations for tests ---------------------------------------------------------
    @property
    def x(self) -> np.ndarray:
        """The true pendulum state (4,) now."""
        with self._lock:
            self._advance(self.clock())
            return self._x.copy()

    def enabled(self, motor_id: int) -> bool:
        """Whether the drive ``motor_id`` is in motor mode."""
        return self._drives[self._index[motor_id]].enabled

    def events_of(self, motor_id: int) -> list[DriveEvent]:
        """The events of one drive, in order."""
        return [e for e in self.events if e.motor_id == motor_id]

    # --- the drives ---------------------------------------------------------------------
    def _serve(self) -> None:
        while not self._stop.is_set():
            now = time.perf_counter()
            due = min((p[0] for p in self._pending), default=now + 0.02)
            msg = self.bus.recv(max(0.0, min(due - now, 0.02)))
            now = time.perf_counter()
            if msg is not None:
                self._handle(msg, now)
            self._send_due(time.perf_counter())

    def pump(self) -> None:
        """Lockstep: handle every frame waiting on the bus, in order, then send the replies due.

        The replies go at once, on the same call: nothing waits on the wall clock.
        """
        if not self.lockstep:
            raise OptionError("pump() serves a lockstep emulator (step=...); this one runs "
                              "its own thread on the wall clock")
        while (msg := self.bus.recv(0.0)) is not None:
            self._handle(msg, self._clock)
        self._send_due(self._clock)

    def _send_due(self, now: float) -> None:
        due = [p for p in self._pending if p[0] <= now]
        if not due:
            return
        self._pending = [p for p in self._pending if p[0] > now]
        for _, _, data in sorted(due, key=lambda p: p[0]):
            self.bus.send(self._can.Message(arbitration_id=self.reply_id, data=data,
                                            is_extended_id=False))
            self.counts["replies"] += 1

    def _handle(self, msg: Any, now: float) -> None:
        j = self._index.get(msg.arbitration_id)
        if j is None or msg.is_extended_id or msg.is_remote_frame or msg.is_error_frame:
            self.counts["ignored"] += 1
            return
        drive = self._drives[j]
        kind = special_kind(msg.data)
        if self.step is not None and j == 0 and kind is None and len(msg.data) == 8:  # lockstep
            with self._lock:  # the pendulum moves one step per cycle, silent drive or not
                self._applied = advance_drives(self._method, self._pv, self._x, self._law,
                                               self.step, self.dt_sim)
                self._clock += self.step
            now = self._clock
        if now < drive.silent_until:
            return
        with self._lock:
            self._advance(now)
            if kind is not None:
                self._special(j, kind, now)
            elif len(msg.data) == 8:
                c = decode_command(drive.config.firmware, msg.data)
                if (c.kp, c.kd) != drive.command[2:4]:
                    self.events.append(DriveEvent(now, drive.config.motor_id, "gains", c.kp,
                                                  c.kd, c.torque))
                drive.command = (c.position, c.velocity, c.kp, c.kd, c.torque)
                self.counts["commands"] += 1
            else:
                self.counts["ignored"] += 1
                return
            self._update_law(j)
            reply_at = drive.silent_until if kind == "set_zero" else \
                now + (0.0 if self.lockstep else self.latency)
            self._schedule(j, reply_at, now)

    def _special(self, j: int, kind: str, now: float) -> None:
        drive = self._drives[j]
        self.events.append(DriveEvent(now, drive.config.motor_id, kind))
        if kind == "enable":
            drive.enabled = True
            if self._t_enable is None:
                self._t_enable = now
        elif kind == "disable":
            drive.enabled = False
        else:  # set_zero: the current position becomes 0
            drive.zero -= self._motor_position(j, now)
            drive.silent_until = now + (0.0 if self.lockstep else self.zero_silence)
        drive.command = (0.0, 0.0, 0.0, 0.0, 0.0)  # every mode change starts from rest

    def _update_law(self, j: int) -> None:
        """Joint-frame impedance law of drive ``j`` from its motor-frame command."""
        drive = self._drives[j]
        cfg = drive.config
        p_des, v_des, kp, kd, tau_ff = drive.command
        s = cfg.sign
        self._law[:, j] = (kp, kd, s * (p_des - drive.zero - self._jump(j, self._now)),
                           s * v_des, s * tau_ff,
                           cfg.firmware.max_torque if drive.enabled else 0.0)
        law = self._law[:, j]  # (the arguments one by one: mypy cannot count *law[:5])
        self._applied[j] = impedance_torque(law[0], law[1], law[2], law[3], law[4], self._x[j],
                                            self._x[2 + j], law[5])

    def _advance(self, now: float) -> None:
        """Integrate the pendulum from the last event to ``now`` (s; caller holds the lock).

        In lockstep the pendulum moves only by the commands to the first drive.
        """
        if self.step is not None:
            self._t_sim = now
            return
        if self._t_sim is not None and now > self._t_sim:
            self._applied = advance_drives(self._method, self._pv, self._x, self._law,
                                           now - self._t_sim, self.dt_sim)
        self._t_sim = now if self._t_sim is None else max(self._t_sim, now)

    @property
    def _now(self) -> float:
        return self._t_sim if self._t_sim is not None else self.clock()

    def _since_enable(self, now: float) -> float:
        return -math.inf if self._t_enable is None else now - self._t_enable

    def _active(self, kind: str, j: int, now: float) -> list[Fault]:
        motor_id = self._drives[j].config.motor_id
        t = self._since_enable(now)
        return [f for f in self.faults if f.kind == kind and f.active(motor_id, t)]

    def _jump(self, j: int, now: float) -> float:
        return sum(f.value for f in self._active("jump", j, now))

    def _motor_position(self, j: int, now: float) -> float:
        drive = self._drives[j]
        return drive.config.sign * self._x[j] + drive.zero + self._jump(j, now)

    def _schedule(self, j: int, reply_at: float, now: float) -> None:
        """Queue drive ``j``'s reply (sampled now), unless a fault drops it."""
        if any(self._rng.random() < f.probability for f in self._active("drop", j, now)):
            self.counts["dropped"] += 1
            return
        late = [f.value for f in self._active("late", j, now)
                if self._rng.random() < f.probability]
        if late:
            self.counts["late"] += 1
            reply_at += max(late)
        drive = self._drives[j]
        s = drive.config.sign
        errors = self._active("error", j, now)
        noise_v = self.velocity_noise * self._rng.standard_normal() if self.velocity_noise else 0.0
        noise_t = self.torque_noise * self._rng.standard_normal() if self.torque_noise else 0.0
        data = encode_reply(drive.config.firmware, drive.config.motor_id,
                            self._motor_position(j, now), s * self._x[2 + j] + noise_v,
                            s * self._applied[j] + noise_t, self.temperature,
                            int(errors[-1].value) if errors else 0)
        self._pending.append((reply_at, j, data))


class _PumpedBus:
    """The host's end of a lockstep emulator's channel.

    Each frame sent is handled by the emulator (:meth:`MotorEmulator.pump`) before ``send``
    returns, so its reply is waiting when the host reads; everything else is the python-can
    bus ``bus``.
    """

    def __init__(self, bus: Any, emulator: MotorEmulator) -> None:
        self._bus, self._emulator = bus, emulator

    def send(self, msg: Any, timeout: float | None = None) -> None:
        """Send ``msg`` on the bus, then let the emulator answer it."""
        self._bus.send(msg, timeout)
        self._emulator.pump()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._bus, name)


@contextlib.contextmanager
def emulated_rig(params: ModelParams, motors: Sequence[MotorConfig], *, x0: ArrayLike = HANGING,
                 channel: str | None = None, emulator: dict[str, Any] | None = None,
                 **rig_options: Any) -> Iterator[tuple[CanRig, MotorEmulator]]:
    """A :class:`~pendulab.hardware.CanRig` and a :class:`MotorEmulator`: hardware in the loop.

    Both are on one python-can ``virtual`` channel (a fresh one unless ``channel`` is
    given); ``x0`` (4,) (rad, rad/s) is the pendulum's initial state.

    ``emulator`` holds :class:`MotorEmulator` options, ``rig_options`` those of the rig.
    With ``emulator={"step": dt}`` (lockstep) the host's frames are handled as they are sent
    (no thread, no wait on the wall clock) and the rig reads the emulator's simulated
    clock (stamps, ages, the watchdog): the same seed gives the same run, bit for bit.
    Yields ``(rig, emulator)``; on exit disables the motors if still enabled and closes both.
    """
    can = require("can", "hardware", "the motor emulator")
    channel = channel or f"pendulab-{uuid.uuid4().hex[:12]}"
    drive_bus = can.Bus(interface="virtual", channel=channel)
    host_bus = can.Bus(interface="virtual", channel=channel)
    try:
        emu = MotorEmulator(drive_bus, params, motors, x0=x0, **(emulator or {}))
        if emu.lockstep:
            options: dict[str, Any] = {"clock": emu.clock, **rig_options}
            rig = CanRig(_PumpedBus(host_bus, emu), motors, **options)
        else:
            rig = CanRig(host_bus, motors, **rig_options)
        with emu:
            try:
                yield rig, emu
            finally:
                if rig.enabled:
                    rig.stop()
    finally:
        host_bus.shutdown()
        drive_bus.shutdown()
