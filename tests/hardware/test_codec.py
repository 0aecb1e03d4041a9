"""MIT-mode codec: bit layout, round trips at every range and edge, clamping, wrap-around."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab.errors import DataFormatError
from pendulab.hardware import codec as C
from pendulab.hardware.firmware import FIRMWARES

FW = list(FIRMWARES.values())
#: (field, bits, index in the decoded command)
COMMAND_FIELDS = [("position", 16, 0), ("velocity", 12, 1), ("kp", 12, 2), ("kd", 12, 3),
                  ("torque", 12, 4)]


def _edge_values(low: float, high: float, bits: int, rng) -> np.ndarray:
    q = C.quantum(low, high, bits)
    return np.concatenate([[low, high, 0.5 * (low + high), low + 0.5 * q, high - 0.5 * q,
                            low + q, high - q], rng.uniform(low, high, 300)])


def _command_values(fw, field: str, value: float) -> list[float]:
    """A command with ``field`` set to ``value`` and the other fields mid-range."""
    mids = [0.5 * sum(getattr(fw, f)) for f, _, _ in COMMAND_FIELDS]
    mids[[f for f, _, _ in COMMAND_FIELDS].index(field)] = value
    return mids


def test_command_bit_layout_matches_spec():
    fw = FIRMWARES["AK80-6-V2"]
    p, v, kp, kd, t = 0xABCD, 0x123, 0x456, 0x789, 0xFED
    values = [C.uint_to_float(p, *fw.position, 16), C.uint_to_float(v, *fw.velocity, 12),
              C.uint_to_float(kp, *fw.kp, 12), C.uint_to_float(kd, *fw.kd, 12),
              C.uint_to_float(t, *fw.torque, 12)]
    # decode->encode of exact grid points can land one below through rounding: nudge up
    values = [x + 1e-9 for x in values]
    frame = C.encode_command(fw, *values)
    assert frame == bytes([0xAB, 0xCD, 0x12, 0x34, 0x56, 0x78, 0x9F, 0xED])


def test_reply_bit_layout_matches_spec():
    fw = FIRMWARES["AK80-6-V2"]
    data = bytes([7, 0x12, 0x34, 0xAB, 0xCD, 0xEF, 41, 2])
    reply = C.decode_reply(fw, data)
    assert reply.motor_id == 7
    assert reply.position == pytest.approx(C.uint_to_float(0x1234, *fw.position, 16))
    assert reply.velocity == pytest.approx(C.uint_to_float(0xABC, *fw.velocity, 12))
    assert reply.torque == pytest.approx(C.uint_to_float(0xDEF, *fw.torque, 12))
    assert (reply.temperature, reply.error) == (41.0, 2)


@pytest.mark.parametrize("fw", FW, ids=lambda f: f.name)
@pytest.mark.parametrize("field,bits,index", COMMAND_FIELDS)
def test_command_round_trip_within_one_quantum(fw, field, bits, index, rng):
    low, high = getattr(fw, field)
    q = C.quantum(low, high, bits)
    for x in _edge_values(low, high, bits, rng):
        decoded = C.decode_command(fw, C.encode_command(fw, *_command_values(fw, field, x)))
        got = decoded.__getattribute__(field)
        assert x - q - 1e-9 * abs(high) < got <= x + 1e-9 * abs(high), (field, x, got)
        assert low <= got <= high
    assert C.decode_command(fw, C.encode_command(fw, *_command_values(fw, field, low))
                            ).__getattribute__(field) == pytest.approx(low, abs=1e-12)


@pytest.mark.parametrize("fw", FW, ids=lambda f: f.name)
@pytest.mark.parametrize("field,bits,index", COMMAND_FIELDS)
def test_nearest_command_encoding_is_within_half_a_quantum(fw, field, bits, index, rng):
    low, high = getattr(fw, field)
    q = C.quantum(low, high, bits)
    errors = []
    for x in list(_edge_values(low, high, bits, rng)) + list(rng.uniform(low, high, 200)):
        frame = C.encode_command(fw, *_command_values(fw, field, x), nearest=True)
        got = getattr(C.decode_command(fw, frame), field)
        assert abs(got - x) <= 0.5 * q * (1 + 1e-9) + 1e-12 and low <= got <= high, (x, got)
        errors.append(got - x)
    assert abs(np.mean(errors)) < 0.1 * q  # no bias, unlike truncation (-q/2)
    if field == "torque":  # small torques (a compensated passive joint's): no bias either
        small = rng.uniform(-0.1, 0.1, 400)
        for nearest, bias in ((True, 0.0), (False, -0.5 * q)):
            got = [C.decode_command(fw, C.encode_command(fw, 0, 0, 0, 0, u, nearest)).torque
                   for u in small]
            assert np.mean(got - small) == pytest.approx(bias, abs=0.1 * q)


@pytest.mark.parametrize("fw", FW, ids=lambda f: f.name)
@pytest.mark.parametrize("field,bits,index", COMMAND_FIELDS)
def test_command_clamps_out_of_range(fw, field, bits, index):
    low, high = getattr(fw, field)
    span = high - low
    for x, expected in ((low - 0.3 * span, low), (high + 5 * span, high), (-np.inf, low),
                        (np.inf, high)):
        decoded = C.decode_command(fw, C.encode_command(fw, *_command_values(fw, field, x)))
        assert getattr(decoded, field) == pytest.approx(expected, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("fw", FW, ids=lambda f: f.name)
def test_reply_round_trip_and_edges(fw, rng):
    for j, (field, bits) in enumerate((("velocity", 12), ("torque", 12))):
        low, high = getattr(fw, field)
        q = C.quantum(low, high, bits)
        for x in _edge_values(low, high, bits, rng):
            args = [0.0, 0.0]
            args[j] = x
            reply = C.decode_reply(fw, C.encode_reply(fw, 3, 0.0, *args))
            got = getattr(reply, field)
            assert x - q - 1e-9 < got <= x + 1e-9
        # clamped beyond the range
        args = [0.0, 0.0]
        args[j] = 10 * high
        assert getattr(C.decode_reply(fw, C.encode_reply(fw, 3, 0.0, *args)), field) == \
            pytest.approx(high)


@pytest.mark.parametrize("fw", FW, ids=lambda f: f.name)
def test_reply_position_wraps_with_the_period(fw, rng):
    low, high = fw.position
    q = C.quantum(low, high, 16)
    period = C.position_period(fw)
    assert period == pytest.approx(65536 * q)
    for x in rng.uniform(-4 * period, 4 * period, 300):
        got = C.decode_reply(fw, C.encode_reply(fw, 1, x, 0.0, 0.0)).position
        assert low <= got <= high
        k = np.round((x - got) / period)
        assert -1e-9 <= x - got - k * period < q + 1e-9


@pytest.mark.parametrize("fw", FW, ids=lambda f: f.name)
def test_reply_length_and_optional_bytes(fw):
    frame = C.encode_reply(fw, 9, 1.0, -2.0, 0.5, temperature=47.4, error=5)
    assert len(frame) == fw.reply_bytes
    reply = C.decode_reply(fw, frame)
    assert reply.motor_id == 9
    if fw.reply_bytes == 8:
        assert (reply.temperature, reply.error) == (47.0, 5)
    else:
        assert (reply.temperature, reply.error) == (None, 0)


def test_special_frames_and_no_collision():
    assert C.special_kind(C.ENABLE) == "enable"
    assert C.special_kind(C.DISABLE) == "disable"
    assert C.special_kind(C.SET_ZERO) == "set_zero"
    fw = FIRMWARES["AK80-6-V2"]
    assert C.special_kind(C.encode_command(fw, 0, 0, 0, 0, 0)) is None
    # every field at its top, torque on the codes FC..FE: would read as a special frame
    for t_int in (0xFFC, 0xFFD, 0xFFE):
        torque = C.uint_to_float(t_int, *fw.torque, 12) + 1e-9
        frame = C.encode_command(fw, 99.0, 99.0, 999.0, 99.0, torque)
        assert C.special_kind(frame) is None
        assert C.decode_command(fw, frame).kd == pytest.approx(fw.kd[1], abs=2 * C.quantum(
            *fw.kd, 12))


def test_malformed_frames_are_refused():
    fw = FIRMWARES["AK80-6-V2"]
    with pytest.raises(DataFormatError, match="8 bytes"):
        C.decode_command(fw, bytes(6))
    with pytest.raises(DataFormatError, match="6 or 8 bytes"):
        C.decode_reply(fw, bytes(7))
    with pytest.raises(DataFormatError, match="one byte"):
        C.encode_reply(fw, 300, 0.0, 0.0, 0.0)


def test_error_names():
    assert C.error_name(0) == "none"
    assert C.error_name(2) == "over-current"
    assert C.error_name(99) == "unknown (99)"
