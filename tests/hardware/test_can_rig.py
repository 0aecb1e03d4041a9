"""The CAN rig against the motor emulator over python-can's virtual bus (no loop)."""

from __future__ import annotations

import contextlib
import time
import uuid

import numpy as np
import pytest

from pendulab.errors import OptionError, SafetyError
from pendulab.hardware import CanRig, MotorConfig
from pendulab.hardware import codec as C

can = pytest.importorskip("can")
from pendulab.hardware.emulator import Fault, MotorEmulator, emulated_rig  # noqa: E402

#: Quantisation of V2 positions (rad); V1.1's is smaller.
Q_POS = C.quantum(-12.5, 12.5, 16)
#: Simulated time per command of a lockstep emulator (s): a 500 Hz loop.
STEP = 0.002


def _hold(rig: CanRig, seconds: float, period: float = 0.002, **command) -> None:
    """Send the same command every ``period`` s for ``seconds``."""
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        rig.command(**command)
        time.sleep(period)


def test_enable_read_disable(plant, motors):
    x0 = np.array([0.3, -0.2, 0.0, 0.0])
    with emulated_rig(plant, motors, x0=x0) as (rig, emu):
        state = rig.start()
        np.testing.assert_allclose(state.x[:2], x0[:2], atol=2 * Q_POS)
        assert state.temperature.tolist() == [30.0, 30.0] and state.error == (0, 0)
        assert [e.kind for e in emu.events] == ["enable", "enable"]
        assert emu.enabled(1) and emu.enabled(2)
        rig.stop()
        assert rig.disable_confirmed == [True, True]
        assert not emu.enabled(1) and not emu.enabled(2)
        assert [e.kind for e in emu.events_of(2)] == ["enable", "disable"]


@pytest.mark.parametrize("firmware", ["AK80-6-V1", "AK80-6-V1.1", "AK80-6-V2"])
def test_axis_sign_and_offsets_give_the_joint_frame(plant, firmware):
    motors = (MotorConfig(1, firmware, direction=1, zero_offset=0.4),
              MotorConfig(2, firmware, direction=-1, zero_offset=-1.1))
    with emulated_rig(plant, motors, x0=[0.0, 0.0, 0.0, 0.0]) as (rig, emu):
        rig.start()
        # a positive joint torque moves its joint positively, the other one held at its zero
        _hold(rig, 0.15, tau=[1.0, 0.0], kp=[0.0, 30.0], kd=[0.0, 1.0])
        state, truth = rig.read(), emu.x
        assert state.x[0] > 0.01 and abs(state.x[1]) < 0.05
        # readings lag the moving truth by about a cycle; a wrong sign or offset is >= 0.4 rad
        np.testing.assert_allclose(state.x[:2], truth[:2], atol=0.1)
        assert state.tau[0] == pytest.approx(1.0, abs=0.02)
        _hold(rig, 0.15, tau=[0.0, 1.0], kp=[30.0, 0.0], kd=[1.0, 0.0])
        state, truth = rig.read(), emu.x
        assert state.x[1] > 0.01 and abs(state.x[0]) < 0.05
        np.testing.assert_allclose(state.x[:2], truth[:2], atol=0.1)


def test_impedance_command_holds_a_pose(plant, motors):
    with emulated_rig(plant, motors) as (rig, emu):
        rig.start()
        _hold(rig, 1.0, tau=0.0, kp=50.0, kd=1.5, q_des=[0.3, -0.2])
        np.testing.assert_allclose(emu.x[:2], [0.3, -0.2], atol=0.05)
        np.testing.assert_allclose(rig.read().x[:2], emu.x[:2], atol=0.01)


def test_both_commands_go_out_before_the_replies_are_awaited(plant, motors):
    channel = f"sniff-{uuid.uuid4().hex[:8]}"
    sniffer = can.Bus(interface="virtual", channel=channel)
    try:
        with emulated_rig(plant, motors, channel=channel, emulator={"latency": 0.005},
                          reply_timeout=0.2) as (rig, _):
            rig.start()
            while sniffer.recv(0.05) is not None:
                pass
            t0 = time.perf_counter()
            rig.command([0.0, 0.0])
            elapsed = time.perf_counter() - t0
            frames = []
            while (msg := sniffer.recv(0.05)) is not None:
                frames.append((msg.arbitration_id, msg.data[0]))
    finally:
        sniffer.shutdown()
    # commands carry the motor id as CAN id; replies come from the host id 0 with the id in b0
    assert [f[0] for f in frames] == [1, 2, 0, 0]
    assert sorted(f[1] for f in frames[2:]) == [1, 2]
    assert elapsed < 2 * 0.005 + 0.2  # both latencies overlap (bounded loosely: loaded CI)


def test_missing_reply_times_out_and_ages(plant, motors):
    # lockstep (simulated time, STEP per command): motor 2 stops answering at 0.05 s, after
    # the 25th command; its next 3 replies are missed, whatever the machine's load
    faults = [Fault("drop", motor_id=2, start=0.05)]
    with emulated_rig(plant, motors, emulator={"faults": faults, "step": STEP},
                      reply_timeout=0.01) as (rig, _):
        rig.start()
        for _ in range(24):
            rig.command([0.0, 0.0])
        assert rig.counts["missed"] == [0, 0]
        t0 = time.perf_counter()
        for _ in range(3):
            rig.command([0.0, 0.0])
        assert time.perf_counter() - t0 < 1.0  # 3 x 10 ms waits, loosely bounded
        assert rig.counts["missed"] == [0, 3]
        state = rig.read()
        assert state.age[0] == 0.0 and state.age[1] == pytest.approx(3 * STEP)


def test_silent_motor_fails_the_enable(plant, motors):
    faults = [Fault("drop", motor_id=2)]
    with emulated_rig(plant, motors, emulator={"faults": faults}, enable_timeout=0.05) as (
            rig, emu):
        with pytest.raises(SafetyError, match=r"motor\(s\) \[2\] did not answer the enable"):
            rig.start()
        assert rig.disable_confirmed == [True, False]
        assert emu.events_of(2)[-1].kind == "disable"  # the frames reach it; it just is silent


def test_late_reply_is_used_at_the_next_exchange(plant, motors):
    faults = [Fault("late", motor_id=1, start=0.05, stop=0.5, value=0.03)]
    with emulated_rig(plant, motors, emulator={"faults": faults}, reply_timeout=0.005) as (
            rig, _):
        rig.start()
        time.sleep(0.06)
        t0 = time.perf_counter()
        rig.command([0.0, 0.0])
        assert time.perf_counter() - t0 < 0.5
        assert rig.counts["missed"] == [1, 0]
        time.sleep(0.05)
        assert rig.read().age[0] > 0.04
        rig.command([0.0, 0.0])
        assert rig.counts["late"][0] >= 1


def test_error_codes_reach_the_reading(plant, motors):
    faults = [Fault("error", motor_id=2, value=2)]
    with emulated_rig(plant, motors, emulator={"faults": faults}) as (rig, _):
        assert rig.start().error == (0, 2)


def test_error_codes_need_8_byte_replies(plant):
    motors = (MotorConfig(1, "AK80-6-V1.1"), MotorConfig(2, "AK80-6-V1.1"))
    with emulated_rig(plant, motors, emulator={"faults": [Fault("error", value=2)]}) as (
            rig, _):
        state = rig.start()
        assert state.error == (0, 0) and np.isnan(state.temperature).all()


@contextlib.contextmanager
def _mismatched(plant, drive_motors, host_motors, emulator=None, **rig_options):
    """An emulator and a rig on one channel that disagree about the motors."""
    channel = f"mismatch-{uuid.uuid4().hex[:8]}"
    drive_bus = can.Bus(interface="virtual", channel=channel)
    host_bus = can.Bus(interface="virtual", channel=channel)
    try:
        with MotorEmulator(drive_bus, plant, drive_motors, **(emulator or {})) as emu:
            yield CanRig(host_bus, host_motors, **rig_options), emu
    finally:
        host_bus.shutdown()
        drive_bus.shutdown()


def test_set_zero_and_its_silent_period(plant, motors):
    # the drives are mounted 0.7 and -0.4 rad off; the host does not know it: set-zero fixes it
    mounted = (MotorConfig(1, zero_offset=0.7), MotorConfig(2, zero_offset=-0.4))
    with _mismatched(plant, mounted, motors) as (rig, emu):
        np.testing.assert_allclose(rig.start().x[:2], [0.7, -0.4], atol=2 * Q_POS)
    # (replies given 50 ms, not the 3 ms default: a loaded machine may delay the emulator)
    with _mismatched(plant, mounted, motors, {"zero_silence": 0.05}, set_zero=True,
                     zero_silence=0.12, reply_timeout=0.05) as (rig, emu):
        state = rig.start()
        np.testing.assert_allclose(state.x[:2], 0.0, atol=2 * Q_POS)
        assert [e.kind for e in emu.events_of(1)][:2] == ["enable", "set_zero"]
        assert rig.motors[0].zero_offset == 0.0
    with _mismatched(plant, mounted, motors, {"zero_silence": 0.5}, set_zero=True,
                     zero_silence=0.05, reply_timeout=0.05) as (rig, _):
        with pytest.raises(SafetyError, match="no reply 0.05 s after set-zero"):
            rig.start()


def test_positions_unwrap_across_the_range_limit(plant):
    # the elbow's zero sits 0.2 rad below the wrap: moving it 0.5 rad crosses +12.5 rad
    motors = (MotorConfig(1), MotorConfig(2, zero_offset=12.3))
    with emulated_rig(plant, motors) as (rig, emu):
        rig.start()
        worst, highest = 0.0, 0.0
        end = time.perf_counter() + 0.6
        while time.perf_counter() < end:
            rig.command(tau=[0.0, 1.2], kp=[30.0, 0.0], kd=[1.0, 0.3])
            q2 = rig.read().x[1]
            worst = max(worst, abs(q2 - emu.x[1]))
            highest = max(highest, q2)
            time.sleep(0.002)
        assert highest > 0.25  # crossed the wrap (0.2 rad)
        assert worst < 1.0  # readings lag a moving joint, but never by a period (25 rad)
        assert rig.read().x[1] == pytest.approx(emu.x[1], abs=0.02)  # settled


def test_a_foreign_frame_is_ignored(plant, motors):
    channel = f"foreign-{uuid.uuid4().hex[:8]}"
    other = can.Bus(interface="virtual", channel=channel)
    try:
        with emulated_rig(plant, motors, channel=channel) as (rig, _):
            rig.start()
            fw = motors[0].firmware
            other.send(can.Message(arbitration_id=0, data=C.encode_reply(fw, 9, 1, 0, 0),
                                   is_extended_id=False))
            other.send(can.Message(arbitration_id=0x123, data=bytes(8), is_extended_id=False))
            time.sleep(0.01)
            rig.command([0.0, 0.0])
            assert rig.counts["ignored"] == 2
            assert abs(rig.read().x[0]) < 0.01
    finally:
        other.shutdown()


def test_an_unknown_motor_fails_the_enable_and_disables_the_other(plant, motors):
    with _mismatched(plant, (MotorConfig(1), MotorConfig(3)), motors,
                     enable_timeout=0.05) as (rig, emu):
        with pytest.raises(SafetyError, match=r"motor\(s\) \[2\] did not answer"):
            rig.start()
        assert emu.events_of(1)[-1].kind == "disable"


def test_bad_rig_configuration(plant):
    with pytest.raises(OptionError, match="different CAN ids"):
        with emulated_rig(plant, (MotorConfig(1), MotorConfig(1))):
            pass
    bus = can.Bus(interface="virtual", channel=f"cfg-{uuid.uuid4().hex[:8]}")
    try:
        with pytest.raises(OptionError, match="reply_timeout must be a positive"):
            CanRig(bus, (MotorConfig(1), MotorConfig(2)), reply_timeout=0)
    finally:
        bus.shutdown()
    with pytest.raises(OptionError, match="cannot open CAN interface"):
        CanRig.open("socketcan", "no-such-can9", (MotorConfig(1), MotorConfig(2)))


def test_a_refused_send_counts_as_a_missing_reply(plant, motors, monkeypatch):
    with emulated_rig(plant, motors, reply_timeout=0.01) as (rig, _):
        rig.start()
        send = rig.bus.send

        def flaky_send(msg, timeout=None):
            if msg.arbitration_id == 2:
                raise can.CanOperationError("Transmit buffer full")
            send(msg, timeout)

        monkeypatch.setattr(rig.bus, "send", flaky_send)
        rig.command([0.0, 0.0])
        assert rig.counts["bus_errors"] == 1 and rig.counts["missed"] == [0, 1]
        monkeypatch.setattr(rig.bus, "send", send)
        rig.command([0.0, 0.0])
        assert rig.counts["missed"] == [0, 1] and rig.read().age[1] < 0.5


def test_a_late_reply_does_not_confirm_a_disable_nobody_answered():
    # drives that answer commands 20 ms late and never answer DISABLE: the late reply to
    # the stop's zero-torque command must not pass for the answer to the disable
    import threading

    channel = f"deaf-{uuid.uuid4().hex[:8]}"
    host, drive = (can.Bus(interface="virtual", channel=channel) for _ in range(2))
    motors = (MotorConfig(1), MotorConfig(2))
    firmware = motors[0].firmware
    running = threading.Event()
    running.set()

    def reply(motor_id, delay):
        time.sleep(delay)
        drive.send(can.Message(arbitration_id=0, is_extended_id=False,
                               data=C.encode_reply(firmware, motor_id, 0, 0, 0)))

    def serve():
        while running.is_set():
            msg = drive.recv(0.05)
            if msg is None:
                continue
            kind = C.special_kind(msg.data) or "command"
            if kind != "disable":
                delay = 0.02 if kind == "command" else 0.0
                threading.Thread(target=reply, args=(msg.arbitration_id, delay)).start()

    server = threading.Thread(target=serve, daemon=True)
    server.start()
    try:
        rig = CanRig(host, motors, reply_timeout=0.003, enable_timeout=0.5)
        rig.start()
        rig.stop()
        assert rig.disable_confirmed == [False, False]
        assert rig.counts["late"] == [1, 1]
    finally:
        running.clear()
        server.join()
        time.sleep(0.05)
        host.shutdown()
        drive.shutdown()


def test_lost_replies_do_not_age_the_later_readings(plant):
    # a few replies of motor 2 are lost; afterwards its readings are paired with the send
    # times of their own frames again, as motor 1's are (not with older, lost ones). In
    # lockstep (simulated time, STEP per command) the lost replies are those of the commands
    # at 0.05 to 0.08 s, whatever the machine's load, and a reading paired with an older
    # send would look one STEP older per lost frame
    faults = [Fault("drop", motor_id=2, start=0.05, stop=0.08)]
    with emulated_rig(plant, (MotorConfig(1), MotorConfig(2)),
                      emulator={"faults": faults, "step": STEP}, reply_timeout=0.003) as (
            rig, emu):
        rig.start()
        for _ in range(125):  # 0.25 s
            rig.command([0.0, 0.0])
        assert rig.counts["missed"] == [0, 15]  # detected: 0.03 s of 2 ms commands
        assert emu.counts["dropped"] == 15 and rig.counts["late"] == [0, 0]
        for _ in range(5):
            rig.command([0.0, 0.0])
            lag = rig.clock() - rig.read().sampled
            assert lag[1] == lag[0] == 0.0, lag
        assert rig.counts["missed"] == [0, 15]  # nothing lost after the window
        rig.stop()
        assert rig.disable_confirmed == [True, True]  # both drives answer the disable
