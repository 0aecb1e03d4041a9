import numpy as np
import pytest

from pendulab import sysid
from pendulab.errors import OptionError
from pendulab.hardware.codec import float_to_uint, half_quanta, uint_to_float
from pendulab.hardware.firmware import get_firmware


def test_quantize_is_the_motor_codec_vectorised():
    x = np.random.default_rng(0).uniform(-90.0, 90.0, 2000)
    codec = [uint_to_float(float_to_uint(v, -76.0, 76.0, 12), -76.0, 76.0, 12) for v in x]
    np.testing.assert_array_equal(sysid.quantize(x, -76.0, 76.0, 12), codec)
    step = 152.0 / 4095
    inside = np.abs(x) < 76.0
    q = sysid.quantize(x, -76.0, 76.0, 12)
    assert np.all((q[inside] <= x[inside]) & (q[inside] > x[inside] - step - 1e-12))
    with pytest.raises(OptionError):
        sysid.quantize(x, 1.0, 0.0, 12)


def test_ak80_6_v2_resolution_and_positions_keep_their_turns():
    quant = sysid.AK80_6_V2
    assert quant.position == (-12.5, 12.5) and quant.velocity == (-76.0, 76.0)
    assert quant.position_bits == 16 and quant.field_bits == 12
    q = np.array([[30.0, -40.0]])
    qq, dq, tau = quant.apply(q, np.array([[100.0, 0.0]]), np.array([[-20.0, 1.0]]))
    np.testing.assert_allclose(qq, q, atol=25 / 65535)
    half = np.array(half_quanta(get_firmware("AK80-6-V2")))
    # clamped, read at the centre of the end quanta (as the host reads them)
    assert dq[0, 0] == pytest.approx(76.0 + half[1]) and tau[0, 0] == pytest.approx(-12.0 + half[2])


def test_readings_at_the_quantum_centres_are_unbiased():
    x = np.random.default_rng(0).uniform(-3.0, 3.0, (20000, 2))
    plain = sysid.Quantisation.from_firmware("AK80-6-V2", centre=False)
    for quant, bias in ((sysid.AK80_6_V2, 0.0), (plain, -0.5 * 152 / 4095)):
        _, dq, _ = quant.apply(x, x, x)
        assert np.mean(dq - x) == pytest.approx(bias, abs=1e-3)
        assert np.all(np.abs(dq - x - bias) <= 0.5 * 152 / 4095 + 1e-12)
    np.testing.assert_array_equal(plain.apply(x, x, x)[1], sysid.quantize(x, -76.0, 76.0, 12))


def test_synthetic_recording_is_seeded_and_noisy(m1, reference):
    a, b, c = (sysid.synthetic_recording(m1, reference, 5.0, 200.0, seed=s)
               for s in (1, 1, 2))
    np.testing.assert_array_equal(a.tau, b.tau)
    assert not np.array_equal(a.tau, c.tau)
    exact = sysid.synthetic_recording(m1, reference, 5.0, 200.0, vel_noise=0.0,
                                      tau_noise=0.0, quantisation=None)
    assert np.std(a.dq - exact.dq) == pytest.approx(0.05, rel=0.1)
    assert np.std(a.tau - exact.tau) == pytest.approx(0.05, rel=0.1)
    assert len(a) == 1001 and a.torque == "measured"
