"""The real-time loop: any controller against any :class:`~pendulab.contracts.Rig`.

One cycle, on deadlines ``t0 + k / rate`` of the monotonic clock: wait, read both motors,
check the reading (:class:`~pendulab.hardware.safety.SafetyMonitor`), call the controller,
add the friction compensation (:mod:`pendulab.dynamics.compensation`), check and clip the
torque, send both commands and collect both replies, record (into
preallocated buffers, no I/O). However the run ends (``t_final`` reached, a safety limit,
a controller that raises or returns NaN, Ctrl-C, SIGTERM, any error), the loop then brakes
(``kp = 0, kd = brake_kd, tau = 0`` for ``brake_time``), sends zero torque and disables the
motors, and the recording up to the last cycle is kept (and written if ``out`` is given).
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime
import math
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from types import FrameType
from typing import Any

import numpy as np

from .._typing import ControllerLike, PathLike
from ..contracts import Rig, as_torque, check_fits_plant
from ..dynamics.angles import HANGING
from ..dynamics.compensation import NO_COMPENSATION, FrictionCompensation, compensation_torque
from ..errors import ControllerError, OptionError, PendulabError, SafetyError
from ..limits import MAX_SAMPLES, check_size
from ..params import ModelParams
from .realtime import realtime_context, wait_until
from .recorder import Recorder, timing_stats
from .result import RunResult
from .safety import SafetyLimits, SafetyMonitor, nominal_of

__all__ = ["LoopOptions", "run", "MIN_RATE", "MAX_RATE"]

MIN_RATE, MAX_RATE = 100.0, 1000.0
_NS = 1_000_000_000


@dataclass(frozen=True)
class LoopOptions:
    """How the loop runs.

    ``rate`` (Hz, 100..1000) and ``t_final`` (s); ``brake_time`` (s) and ``brake_kd``
    (N m s/rad) of the damping brake; ``pace`` false runs the cycles back to back with
    nominal times (for a simulated rig in lockstep); ``spin`` (s) is the busy wait before
    each deadline; ``priority`` (SCHED_FIFO 1..99) and ``cpu`` are tried, not required;
    ``handle_signals`` catches SIGINT/SIGTERM (main thread only) to stop cleanly.
    """

    rate: float = 500.0
    t_final: float = 10.0
    brake_time: float = 1.0
    brake_kd: float = 1.0
    pace: bool = True
    spin: float = 2e-4
    priority: int | None = None
    cpu: int | None = None
    handle_signals: bool = True

    def __post_init__(self) -> None:
        if not MIN_RATE <= self.rate <= MAX_RATE:
            raise OptionError(f"control rate must be in {MIN_RATE:g}..{MAX_RATE:g} Hz, "
                              f"got {self.rate}")
        if not (math.isfinite(self.t_final) and self.t_final > 0):
            raise OptionError(f"t_final must be a positive number of seconds, got {self.t_final}")
        if not (math.isfinite(self.brake_time) and self.brake_time >= 0):
            raise OptionError(f"brake_time must be >= 0 s, got {self.brake_time}")
        if not 0 < self.brake_kd <= 5:
            raise OptionError(f"brake_kd must be in (0, 5] N m s/rad (the kd range), "
                              f"got {self.brake_kd}")
        if not 0 <= self.spin < 1.0 / self.rate:
            raise OptionError(f"spin must be in [0, 1/rate) s, got {self.spin}")
        for name in ("t_final", "brake_time"):
            value = getattr(self, name)
            check_size(value * self.rate, MAX_SAMPLES, "control cycles",
                       f"{name} {value:g} s at {self.rate:g} Hz")
        if self.priority is not None and not 1 <= self.priority <= 99:
            raise OptionError(f"priority must be a SCHED_FIFO priority 1..99, got "
                              f"{self.priority}")
        if self.cpu is not None and not 0 <= self.cpu < (os.cpu_count() or 1):
            raise OptionError(f"cpu must be a CPU number 0..{(os.cpu_count() or 1) - 1}, "
                              f"got {self.cpu}")

    @property
    def period(self) -> float:
        """Control period (s)."""
        return 1.0 / self.rate


class _Interrupted(Exception):
    """A SIGINT/SIGTERM arrived (raised inside the loop only)."""


class _SignalFlag:
    def __init__(self) -> None:
        self.signum: int | None = None

    def handler(self, signum: int, frame: FrameType | None) -> None:
        if self.signum is None:
            self.signum = signum


@contextlib.contextmanager
def _signals(enabled: bool) -> Iterator[_SignalFlag]:
    flag = _SignalFlag()
    if not enabled or threading.current_thread() is not threading.main_thread():
        yield flag
        return
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    for s in previous:
        signal.signal(s, flag.handler)
    try:
        yield flag
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _warm_up(controller: ControllerLike) -> None:
    """Call ``controller`` once at the hanging rest before the motors are enabled.

    :func:`run` resets it after the start: compiled code compiles now (seconds, from a cold
    numba cache), not in the first control cycle. A controller that raises here is refused
    (:class:`OptionError`).
    """
    try:
        controller(0.0, HANGING.copy())
    except Exception as exc:  # noqa: BLE001 - user code: refuse it before anything moves
        raise OptionError(f"the controller failed on a trial call at the hanging rest, before "
                          f"the motors were enabled: {type(exc).__name__}: {exc}") from exc


def run(rig: Rig, controller: ControllerLike, limits: SafetyLimits, options: LoopOptions, *,
        params: ModelParams | None = None, metadata: dict[str, Any] | None = None,
        out: PathLike | None = None, on_start: Callable[[], object] | None = None,
        judge: Callable[[RunResult], Any] | None = None,
        friction_comp: FrictionCompensation = NO_COMPENSATION) -> RunResult:
    """Run ``controller`` on ``rig`` under ``limits``; always brake and disable at the end.

    Bad configuration (controller for another robot than ``params``, limits beyond the
    rig's ranges, a nominal trajectory that leaves the limits with their pre-flight
    margin, a controller failing a trial call at the hanging rest) raises
    :class:`OptionError` before the motors are enabled. Stops by
    safety, controller, signals and pendulab errors are returned in the
    :class:`RunResult`; any other exception is re-raised after the brake, the disable and
    the writing of ``out`` (a directory), if given. ``on_start()`` is called once the
    motors are enabled and the signal handlers installed, before the first cycle.
    ``judge(result)``, if given, returns the run's verdict (kept in ``result.verdict`` and
    written into ``result.json``); if it raises, the reason goes into the metadata
    (``judge_error``) and the files are written all the same.

    ``friction_comp`` (default none) is added to the controller's torque each cycle at the
    velocity the controller saw (the ``estimate`` of a filtered controller such as
    :class:`~pendulab.control.Filtered`, else the reading); a compensated passive joint of
    ``params`` gets the compensation alone, and the safety torque limit of such a joint
    must admit its bound. The recording holds ``tau_con``, ``tau_fric`` and the sum sent.
    """
    check_fits_plant(controller, params, "the rig")
    drive = _check_compensation(friction_comp, limits, params)
    limits.check_ranges(rig.ranges())
    preflight = limits.check_nominal(nominal_of(controller), rig.ranges())
    _warm_up(controller)
    monitor = SafetyMonitor(limits)
    period = options.period
    recording = Recorder(math.floor(options.t_final * options.rate + 1e-9) + 1)
    recording.compensated = friction_comp.enabled
    brake = Recorder(math.ceil(options.brake_time * options.rate) + 1)
    started = datetime.datetime.now(datetime.timezone.utc).isoformat()
    reason, message, fault, pending = "completed", "t_final reached", None, None
    disabled, started_ok, brake_error = False, False, None
    with _signals(options.handle_signals) as flag, \
            realtime_context(options.priority, options.cpu) as granted:
        try:
            rig.start()
            started_ok = True
            if hasattr(controller, "reset"):
                controller.reset()
            if on_start is not None:
                on_start()
            _control(rig, controller, monitor, recording, options, flag,
                     friction_comp.vector() if friction_comp.enabled else None, drive)
        except BaseException as exc:  # noqa: BLE001 - every ending must brake and disable
            reason, message = _classify(exc, flag)
            fault = _fault(recording, reason, message)
            if not isinstance(exc, (PendulabError, _Interrupted, KeyboardInterrupt)):
                pending = exc
        finally:
            # Without the loop's signal handlers a second Ctrl-C can land in the brake or the
            # disable: the brake ends there, the disable is retried, and the interrupt is
            # re-raised after the writing (an exception already pending wins).
            if started_ok:  # a rig that failed to start has nothing to brake
                cut = _brake(rig, brake, options)
                if cut is not None:
                    brake_error = f"{type(cut).__name__}: {cut}"
                    if not isinstance(cut, Exception):
                        pending = pending or cut
            disabled, interrupt = _stop(rig)
            pending = pending or interrupt
    meta = {"controller": _describe_controller(controller), "started": started,
            "params": None if params is None else {"name": params.name, "robot": params.robot,
                                                    **params.to_dict()},
            "rig": rig.describe(), "limits": limits.to_dict(),
            "options": dataclasses.asdict(options), "realtime": granted,
            "torque_clipped_cycles": monitor.clipped, "brake_error": brake_error,
            "preflight": preflight, "friction_comp": friction_comp.to_dict(),
            **(metadata or {})}
    result = RunResult(reason, message, recording, brake, timing_stats(recording, period),
                       meta, fault, disabled)
    if judge is not None:
        try:
            result.verdict = judge(result)
        except Exception as exc:  # noqa: BLE001 - the run's data must be written anyway
            meta["judge_error"] = f"{type(exc).__name__}: {exc}"
    if out is not None:
        result.write(out)
    if pending is not None:
        raise pending
    return result


def _check_compensation(comp: FrictionCompensation, limits: SafetyLimits,
                        params: ModelParams | None) -> np.ndarray:
    """The controller's share (2,) per motor: 1 on driven joints, 0 on passive ones.

    From ``params`` (none: both driven). Refuses (:class:`OptionError`) a compensated joint
    whose safety torque limit is below its compensation bound (a passive joint's limit is 0
    unless raised).
    """
    if not isinstance(comp, FrictionCompensation):
        raise OptionError(f"friction_comp must be a FrictionCompensation, got "
                          f"{type(comp).__name__}")
    for j in comp.joints:
        if math.isfinite(comp.limit[j]) and limits.torque[j] < comp.limit[j]:
            raise OptionError(f"joint {j + 1} compensates friction up to {comp.limit[j]:g} N m "
                              f"but its safety torque limit is {limits.torque[j]:g} N m; raise "
                              "the limit or lower the compensation limit")
    return np.ones(2) if params is None else params.selection.astype(np.float64)


def _seen_velocity(controller: ControllerLike, x: np.ndarray) -> np.ndarray:
    """The velocities (2,) (rad/s) the controller saw this cycle.

    A filtered controller's estimate, else the reading ``x`` (4,).
    """
    est = getattr(controller, "estimate", None)
    return x[2:] if est is None else np.asarray(est, dtype=np.float64)[2:]


def _control(rig: Rig, controller: ControllerLike, monitor: SafetyMonitor, rec: Recorder,
             options: LoopOptions, flag: _SignalFlag, comp: np.ndarray | None = None,
             drive: np.ndarray | None = None) -> None:
    period_ns = round(_NS / options.rate)
    spin_ns = round(options.spin * _NS)
    pace = options.pace
    t0 = deadline = time.perf_counter_ns()
    rec.t0 = t0 / _NS
    while not rec.full:
        wake = wait_until(deadline, spin_ns) if pace else time.perf_counter_ns()
        t = (wake - t0) / _NS if pace else rec.n / options.rate
        if flag.signum is not None:
            raise _Interrupted()
        if t > options.t_final + 0.5 / options.rate:
            return
        state = rig.read()
        k = rec.begin(t, (wake - deadline) / _NS if pace else 0.0, state)
        monitor.check_state(state)
        try:
            u = controller(t, state.x)
        except Exception as exc:
            raise ControllerError(f"the controller raised {type(exc).__name__}: {exc}") from exc
        u = as_torque(u)
        rec.tau_con[k] = u
        if comp is not None and drive is not None:  # given together
            dq = _seen_velocity(controller, state.x)
            fric = np.array(compensation_torque(comp, float(dq[0]), float(dq[1])))
            rec.tau_fric[k] = fric
            u = u * drive + fric
        u = monitor.limit_torque(u)
        rec.tau[k] = u
        sent = time.perf_counter_ns()
        rec.compute[k] = (sent - wake) / _NS
        rig.command(u)
        done = time.perf_counter_ns()
        rec.roundtrip[k] = (done - sent) / _NS
        deadline += period_ns
        if pace:
            rec.overrun[k] = done > deadline
            if done > deadline + period_ns:  # a whole slot lost: re-anchor the grid
                deadline = done
            monitor.note_cycle(bool(rec.overrun[k]))


def _classify(exc: BaseException, flag: _SignalFlag) -> tuple[str, str]:
    if isinstance(exc, (_Interrupted, KeyboardInterrupt)):
        name = signal.Signals(flag.signum).name if flag.signum is not None else "SIGINT"
        return name, f"interrupted by {name}"
    if isinstance(exc, SafetyError):
        return "safety", str(exc)
    if isinstance(exc, ControllerError):
        return "controller", str(exc)
    return "error", f"{type(exc).__name__}: {exc}"


def _fault(rec: Recorder, reason: str, message: str) -> dict[str, Any]:
    k = rec.n - 1
    if k < 0:
        return {"reason": reason, "message": message, "cycle": None, "time": None, "x": None}
    return {"reason": reason, "message": message, "cycle": k, "time": float(rec.time[k]),
            "x": rec.x[k].tolist()}


def _brake(rig: Rig, rec: Recorder, options: LoopOptions) -> BaseException | None:
    """Damping brake for ``brake_time``; returns what cut it short, if anything."""
    period_ns = round(_NS / options.rate)
    spin_ns = round(options.spin * _NS)
    zero = np.zeros(2)
    t0 = deadline = time.perf_counter_ns()
    rec.t0 = t0 / _NS
    try:
        while rec.n < rec.capacity - 1:
            wake = wait_until(deadline, spin_ns) if options.pace else time.perf_counter_ns()
            state = rig.read()
            t = (wake - t0) / _NS if options.pace else rec.n / options.rate
            k = rec.begin(t, (wake - deadline) / _NS if options.pace else 0.0, state)
            sent = time.perf_counter_ns()
            rig.command(zero, kp=0.0, kd=options.brake_kd)
            rec.roundtrip[k] = (time.perf_counter_ns() - sent) / _NS
            deadline += period_ns
    except BaseException as exc:  # noqa: BLE001 - the disable must follow whatever happens
        return exc
    return None


def _stop(rig: Rig) -> tuple[bool, BaseException | None]:
    """Disable the rig: ``(confirmed, interrupt)``.

    An interrupt (Ctrl-C without the loop's handlers) during ``rig.stop()`` is kept and the
    stop tried once more.
    """
    interrupt: BaseException | None = None
    for _ in range(2):
        try:
            rig.stop()
        except Exception:  # noqa: BLE001 - reported through RunResult.disabled
            return False, interrupt
        except BaseException as exc:  # noqa: BLE001
            interrupt = exc
            continue
        confirmed = getattr(rig, "disable_confirmed", None)
        return (bool(all(confirmed)) if confirmed is not None else True), interrupt
    return False, interrupt


def _describe_controller(controller: ControllerLike) -> dict[str, Any]:
    describe = getattr(controller, "describe", None)
    info = {"type": type(controller).__qualname__, "module": type(controller).__module__,
            "robot": getattr(controller, "robot", None)}
    if callable(describe):
        with contextlib.suppress(Exception):
            info["details"] = describe()
    return info
