"""Firmware table, motor frames (axis sign, zero offset) and multi-turn unwrapping."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab.errors import OptionError
from pendulab.hardware import codec as C
from pendulab.hardware.firmware import FIRMWARES, Firmware, get_firmware
from pendulab.hardware.motor import MotorConfig, TurnCounter, check_motor_pair


def test_firmware_table_matches_spec():
    v1, v11, v2 = (FIRMWARES[n] for n in ("AK80-6-V1", "AK80-6-V1.1", "AK80-6-V2"))
    assert (v1.max_position, v1.max_velocity, v1.max_torque, v1.axis_sign) == (95.5, 45, 18, -1)
    assert (v11.max_position, v11.max_velocity, v11.max_torque, v11.axis_sign) == \
        (12.5, 22.5, 12, -1)
    assert (v2.max_position, v2.max_velocity, v2.max_torque, v2.axis_sign) == (12.5, 76, 12, 1)
    assert all(fw.kp == (0, 500) and fw.kd == (0, 5) for fw in FIRMWARES.values())
    assert get_firmware("ak80-6-v2") is v2


def test_unknown_or_inconsistent_firmware_is_refused():
    with pytest.raises(OptionError, match="unknown motor firmware 'AK80-9'.*AK80-6-V2"):
        get_firmware("AK80-9")
    with pytest.raises(OptionError, match="low < high"):
        Firmware("bad", (1, -1), (-1, 1), (0, 1), (0, 1), (-1, 1), axis_sign=1)
    with pytest.raises(OptionError, match="axis_sign"):
        Firmware("bad", (-1, 1), (-1, 1), (0, 1), (0, 1), (-1, 1), axis_sign=0)


@pytest.mark.parametrize("fw", list(FIRMWARES), ids=str)
@pytest.mark.parametrize("direction", [1, -1])
def test_joint_motor_round_trip(fw, direction, rng):
    m = MotorConfig(5, fw, direction, zero_offset=0.7)
    assert m.sign == FIRMWARES[fw].axis_sign * direction
    for q, dq, tau in rng.normal(size=(20, 3)):
        p, v, t = m.to_motor(q, dq, tau)
        assert p == pytest.approx(m.sign * q + 0.7)
        assert (v, t) == pytest.approx((m.sign * dq, m.sign * tau))
        assert m.to_joint(p, v, t) == pytest.approx((q, dq, tau))
    assert m.max_joint_position == pytest.approx(FIRMWARES[fw].max_position - 0.7)


@pytest.mark.parametrize("kwargs,match", [
    ({"motor_id": 0}, "1..255"), ({"motor_id": 256}, "1..255"), ({"motor_id": 1.0}, "1..255"),
    ({"motor_id": 1, "direction": 2}, "direction"),
    ({"motor_id": 1, "zero_offset": 13.0}, "outside the AK80-6-V2 position range"),
    ({"motor_id": 1, "firmware": "V3"}, "unknown motor firmware"),
])
def test_bad_motor_configuration(kwargs, match):
    with pytest.raises(OptionError, match=match):
        MotorConfig(**kwargs)


def test_motor_pair_needs_two_distinct_ids():
    with pytest.raises(OptionError, match="different CAN ids, got 3 twice"):
        check_motor_pair([MotorConfig(3), MotorConfig(3)])
    with pytest.raises(OptionError, match="exactly two"):
        check_motor_pair([MotorConfig(3)])
    assert len(check_motor_pair([MotorConfig(1), MotorConfig(2)])) == 2


@pytest.mark.parametrize("fw", list(FIRMWARES.values()), ids=lambda f: f.name)
def test_turn_counter_unwraps_several_turns(fw):
    """A position sweeping over several wrap periods, encoded by the drive (wrapping),
    comes back continuous within one quantum."""
    period = C.position_period(fw)
    q = C.quantum(*fw.position, 16)
    truth = np.concatenate([np.linspace(0, 3.3 * period, 4000), np.linspace(3.3 * period,
                                                                            -2.1 * period, 6000)])
    counter = TurnCounter.for_firmware(fw)
    for x in truth:
        raw = C.decode_reply(fw, C.encode_reply(fw, 1, x, 0.0, 0.0)).position
        got = counter.update(raw)
        assert -1e-9 <= x - got < q + 1e-9
    counter.reset()
    assert counter.update(1.0) == 1.0


def test_turn_counter_needs_a_positive_period():
    with pytest.raises(OptionError, match="positive"):
        TurnCounter(0.0)
