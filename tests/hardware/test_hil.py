"""Hardware in the loop: the real-time loop, the CAN rig and the motor emulator on a virtual
bus. Every fault ends with the damping brake, then zero torque and disable (confirmed by the
emulator), within a bounded time, with every cycle up to the fault in the CSV.

The end-to-end test swings the pendubot up with TVLQR along the paper's iLQR nominal
(computed once, then cached by ``pendulab.control.swingup``) and balances it with LQR.
"""

from __future__ import annotations

import os
import re
import signal
import threading

import numpy as np
import pytest

from pendulab import params as P
from pendulab.control import LQRController
from pendulab.control.registry import make_controller
from pendulab.dynamics.angles import HANGING, state_error
from pendulab.errors import OptionError
from pendulab.hardware import LoopOptions, MotorConfig, SafetyLimits, load_run, run
from pendulab.sim import DEFAULT_EPS

from .conftest import NEAR_TOP, RELAXED
from .test_loop import Failing

pytest.importorskip("can")
from pendulab.hardware.emulator import Fault, emulated_rig  # noqa: E402

BRAKE = 0.15
OPTIONS = LoopOptions(rate=500, t_final=0.6, brake_time=BRAKE)
#: Time from the fault to the disable frame: the brake plus a generous margin (loaded CI).
DISABLE_BOUND = BRAKE + 2.0


def _hil(plant, motors, tmp_path, controller=None, faults=(), limits=None, options=OPTIONS,
         x0=NEAR_TOP, on_start=None, **rig_options):
    rig_options.setdefault("reply_timeout", 0.003)
    with emulated_rig(plant, motors, x0=x0, emulator={"faults": faults, "seed": 1},
                      **rig_options) as (rig, emu):
        result = run(rig, controller or LQRController(plant),
                     limits or SafetyLimits.for_params(plant, **RELAXED), options, params=plant,
                     out=tmp_path, on_start=on_start)
    return result, emu


def _assert_safe_ending(result, emu, motors, tmp_path, confirmed: bool | None = True):
    """Brake (kd = 1) for about BRAKE s, then zero gains, then disable (retried for a silent
    motor), on both drives; the CSV holds every control cycle. ``confirmed``: the rig saw
    both drives answer the disable (not so when a drive is silent; ``None``: either)."""
    assert confirmed is None or result.disabled == confirmed
    for m in motors:
        events = emu.events_of(m.motor_id)
        while len(events) > 1 and events[-2].kind == "disable":  # retries
            events.pop()
        assert [e.kind for e in events][-3:] == ["gains", "gains", "disable"], events[-4:]
        brake, zero, disable = events[-3:]
        assert brake.kd == pytest.approx(1.0, abs=0.01) and brake.kp == 0.0
        assert zero.kd == 0.0 and zero.kp == 0.0 and abs(zero.torque) < 0.01
        assert 0.8 * BRAKE <= disable.t - brake.t <= DISABLE_BOUND
        if result.fault is not None and result.fault["time"] is not None:
            assert disable.t - (result.recording.t0 + result.fault["time"]) <= DISABLE_BOUND
    summary, columns = load_run(tmp_path)
    assert summary["cycles"] == result.recording.n == len(columns["time"])
    assert np.all(np.diff(columns["time"]) > 0)
    if result.fault is not None:
        assert columns["time"][-1] == pytest.approx(result.fault["time"])
        assert summary["fault"]["cycle"] == result.recording.n - 1


@pytest.mark.slow
def test_swingup_and_balance_through_the_emulator(motors, tmp_path):
    model = P.load("M1", robot="pendubot")
    controller = make_controller("tvlqr", model)
    options = LoopOptions(rate=500, t_final=7.0, brake_time=BRAKE)
    result, emu = _hil(model, motors, tmp_path, controller=controller, x0=HANGING,
                       options=options)
    assert result.stop_reason == "completed", result.message
    _assert_safe_ending(result, emu, motors, tmp_path)
    rec = result.recording
    inside = np.all(np.abs(state_error(rec.x[:rec.n])) < DEFAULT_EPS, axis=1)
    assert inside[-1] and rec.time[np.flatnonzero(~inside)[-1] + 1] < 6.5  # up and stays


def test_balance_through_the_emulator(plant, motors, tmp_path):
    options = LoopOptions(rate=500, t_final=2.0, brake_time=BRAKE)
    result, emu = _hil(plant, motors, tmp_path, options=options)
    assert result.stop_reason == "completed", result.message
    _assert_safe_ending(result, emu, motors, tmp_path)
    n = result.recording.n
    assert result.recording.time[n - 1] > 1.9  # slots may be skipped on a loaded machine
    final = result.recording.x[n - 1]
    assert np.all(np.abs(state_error(final)) < DEFAULT_EPS), final
    stats = result.stats
    assert stats["achieved_rate"] > 200 and stats["compute"]["median"] < 0.002


@pytest.mark.parametrize("fault,match", [
    (Fault("drop", motor_id=2, start=0.2), "no reply from the joint 2 motor"),
    (Fault("late", motor_id=1, start=0.2, value=1.0), "no reply from the joint 1 motor"),
    (Fault("error", motor_id=1, start=0.2, value=1), "joint 1 motor reports error 1 "
                                                     r"\(over-temperature\)"),
    (Fault("jump", motor_id=2, start=0.2, value=2.0), "joint 2 position jumped by \\+2.0"),
], ids=["drop", "late", "error", "jump"])
def test_fault_brakes_then_disables(plant, motors, tmp_path, fault, match):
    # watchdog and velocity limit leave room for stalls of a loaded machine: a jump hides
    # only behind a gap of (2.0 - 0.2) / 5 = 0.36 s, longer than the watchdog
    limits = SafetyLimits.for_params(plant, watchdog=0.3, velocity=5.0, max_overruns=1000)
    result, emu = _hil(plant, motors, tmp_path, faults=[fault], limits=limits,
                       options=LoopOptions(rate=500, t_final=5.0, brake_time=BRAKE))
    assert result.stop_reason == "safety"
    assert re.search(match, result.message), result.message
    assert 0.15 < result.fault["time"] < 2.0
    # a dropping drive cannot confirm; a late one may, with a late reply
    confirmed = {"drop": False, "late": None}.get(fault.kind, True)
    _assert_safe_ending(result, emu, motors, tmp_path, confirmed=confirmed)


def test_occasional_late_or_lost_replies_are_survived(plant, motors, tmp_path):
    faults = [Fault("late", start=0.1, probability=0.05, value=0.004),
              Fault("drop", start=0.1, probability=0.03)]
    result, emu = _hil(plant, motors, tmp_path, faults=faults)
    assert result.stop_reason == "completed", result.message
    counts = result.metadata["rig"]["counts"]
    assert sum(counts["missed"]) >= 1 and sum(counts["late"]) >= 1
    assert emu.counts["dropped"] >= 1 and emu.counts["late"] >= 1
    _assert_safe_ending(result, emu, motors, tmp_path)


@pytest.mark.parametrize("mode", ["raise", "nan"])
def test_bad_controller_on_the_rig(plant, motors, tmp_path, mode):
    controller = Failing(plant, mode, t_fail=0.2)
    result, emu = _hil(plant, motors, tmp_path, controller=controller)
    assert result.stop_reason == "controller"
    assert result.recording.n == controller.fail_cycle + 1
    _assert_safe_ending(result, emu, motors, tmp_path)


def test_sigint_in_mid_run(plant, motors, tmp_path):
    timer = threading.Timer(0.25, os.kill, (os.getpid(), signal.SIGINT))
    options = LoopOptions(rate=500, t_final=20.0, brake_time=BRAKE)
    try:
        result, emu = _hil(plant, motors, tmp_path, options=options, on_start=timer.start)
    finally:
        timer.cancel()
    assert result.stop_reason == "SIGINT"
    assert 0.2 < result.recording.time[result.recording.n - 1] < 5.0
    _assert_safe_ending(result, emu, motors, tmp_path)


def test_bad_configuration_never_enables_a_motor(plant, motors):
    acrobot_lqr = LQRController(P.load("design_C.1/model_1.0", robot="acrobot"))
    with emulated_rig(plant, motors) as (rig, emu):
        with pytest.raises(OptionError, match="designed for the acrobot"):
            run(rig, acrobot_lqr, SafetyLimits.for_params(plant), OPTIONS, params=plant)
        with pytest.raises(OptionError, match="joint 1 velocity limit 80 rad/s is beyond"):
            run(rig, LQRController(plant), SafetyLimits.for_params(plant, velocity=80),
                OPTIONS, params=plant)
        assert emu.events == [] and emu.counts["commands"] == 0
    offset = (MotorConfig(1), MotorConfig(2, zero_offset=0.5))
    with emulated_rig(plant, offset) as (rig, emu):
        with pytest.raises(OptionError, match=r"joint 2 position limit 12.3 rad is beyond the "
                                              r"motor's range \+-12 rad"):
            run(rig, LQRController(plant), SafetyLimits.for_params(plant, position=12.3),
                OPTIONS, params=plant)
        assert emu.events == []


@pytest.mark.parametrize("reply_timeout", [0.0018, 0.0025])
def test_a_silent_motor_is_named_when_its_waits_make_the_cycles_late(
        plant, motors, tmp_path, reply_timeout):
    # a reply timeout near (or beyond) the period: waiting for the silent motor makes the
    # cycles late, so the overrun limit comes before the watchdog; the cause must be named
    # (100 late cycles: a loaded machine's stall at the start is not mistaken for the fault)
    limits = SafetyLimits.for_params(plant, watchdog=5.0, max_overruns=100)
    result, emu = _hil(plant, motors, tmp_path, faults=[Fault("drop", motor_id=2, start=1.0)],
                       limits=limits, options=LoopOptions(rate=500, t_final=4.0,
                                                          brake_time=BRAKE),
                       reply_timeout=reply_timeout)
    assert result.stop_reason == "safety"
    assert "no reply from the joint 2 motor" in result.message, (result.message, result.fault)
    assert "--realtime" not in result.message


def test_late_cycles_with_replying_motors_are_a_timing_problem(plant):
    from pendulab.contracts import RigState
    from pendulab.errors import SafetyError
    from pendulab.hardware import SafetyMonitor

    monitor = SafetyMonitor(SafetyLimits.for_params(plant, max_overruns=3))
    with pytest.raises(SafetyError, match="missed their deadline.*--realtime-priority"):
        for k in range(3):
            stamp = np.full(2, 0.002 * k)
            monitor.check_state(RigState(np.zeros(4), np.zeros(2), stamp, stamp))
            monitor.note_cycle(True)
