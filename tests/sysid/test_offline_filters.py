import numpy as np
import pytest

from pendulab.errors import DataFormatError, OptionError
from pendulab.filters.offline import butter_sos, derivative, edge_samples, zero_phase

FS = 500.0


def test_zero_phase_keeps_slow_signals_without_lag_and_removes_fast_ones():
    t = np.arange(0, 20, 1 / FS)
    slow, fast = np.sin(2 * np.pi * 1.0 * t), 0.5 * np.sin(2 * np.pi * 60.0 * t)
    y = zero_phase(slow + fast, cutoff=6.0, fs=FS)
    inner = slice(edge_samples(6.0, FS), -edge_samples(6.0, FS))
    np.testing.assert_allclose(y[inner], slow[inner], atol=2e-3)  # no phase shift, no gain
    # two passes: -6 dB at the cutoff
    s = np.sin(2 * np.pi * 6.0 * t)
    gain = np.std(zero_phase(s, 6.0, FS)[inner]) / np.std(s[inner])
    assert gain == pytest.approx(0.5, rel=0.02)


def test_zero_phase_filters_along_the_given_axis():
    x = np.random.default_rng(0).standard_normal((400, 3))
    np.testing.assert_allclose(zero_phase(x, 10.0, FS)[:, 1], zero_phase(x[:, 1], 10.0, FS))
    np.testing.assert_allclose(zero_phase(x.T, 10.0, FS, axis=1).T, zero_phase(x, 10.0, FS))


def test_derivative_of_a_sine():
    t = np.arange(0, 2, 1 / FS)
    d = derivative(np.sin(3 * t), 1 / FS)
    np.testing.assert_allclose(d[1:-1], 3 * np.cos(3 * t[1:-1]), atol=1e-4)


@pytest.mark.parametrize("cutoff,fs,order", [(0.0, FS, 3), (250.0, FS, 3), (5.0, -1.0, 3),
                                             (5.0, FS, 0), (5.0, FS, 2.5)])
def test_bad_filter_options(cutoff, fs, order):
    with pytest.raises(OptionError):
        butter_sos(cutoff, fs, order)


def test_short_signals_are_reported():
    with pytest.raises(DataFormatError, match="too short"):
        zero_phase(np.zeros(5), 5.0, FS)
    with pytest.raises(DataFormatError, match="at least 2"):
        derivative(np.zeros(1), 0.01)
    with pytest.raises(OptionError):
        derivative(np.zeros(4), 0.0)
