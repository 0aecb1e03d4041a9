import numpy as np
import pytest
import scipy.signal

from pendulab import params as P
from pendulab.errors import OptionError
from pendulab.filters import Butterworth, KalmanFilter, LowPass, NoFilter, make_filter


def _run(f, X, U=None):
    f.reset(X[0])
    U = np.zeros((len(X), 2)) if U is None else U
    return np.array([f(x, u) for x, u in zip(X, U)])


def test_lowpass_is_the_spec_recursion(rng):
    X = rng.normal(size=(50, 4))
    alpha = np.array([1.0, 1.0, 0.3, 0.3])
    y = _run(LowPass(alpha), X)
    ref = np.empty_like(X)
    prev = X[0]
    for k, x in enumerate(X):
        prev = (1 - alpha) * prev + alpha * x
        ref[k] = prev
    np.testing.assert_allclose(y, ref, rtol=1e-14, atol=1e-14)


def test_butterworth_matches_scipy_lfilter(rng):
    dt, cutoff = 0.002, 20.0
    X = rng.normal(size=(400, 4))
    X[0] = 0.0
    y = _run(Butterworth(cutoff, dt, order=3, components=(2, 3)), X)
    b, a = scipy.signal.butter(3, cutoff, fs=1 / dt)
    for c in (2, 3):
        np.testing.assert_allclose(y[:, c], scipy.signal.lfilter(b, a, X[:, c]), atol=1e-10)
    np.testing.assert_array_equal(y[:, :2], X[:, :2])


def test_filters_pass_constant_signal_after_reset():
    x = np.array([3.0, -0.2, 0.5, -0.5])
    for f in (NoFilter(), LowPass(0.2), Butterworth(10.0, 1e-3)):
        np.testing.assert_allclose(_run(f, np.tile(x, (30, 1)))[-1], x, atol=1e-9)


def test_kalman_filter_reduces_velocity_noise_near_the_top(rng):
    from pendulab.control import LQRController
    from pendulab.sim import simulate

    plant = P.load("M2.1", robot="pendubot")
    dt = 2e-3
    noise = [0.002, 0.002, 0.2, 0.2]
    x0 = [np.pi - 0.03, 0.03, 0, 0]
    ctrl = LQRController(plant)
    kf = KalmanFilter(plant, dt, R_meas=np.square(noise), Q_proc=[1e-8, 1e-8, 1e-4, 1e-4])
    res = simulate(plant, ctrl, x0, 4.0, dt, meas_noise=noise, filter=kf, seed=3)
    raw = np.std(res.x_meas[:, 2:] - res.x[:, 2:])
    filt = np.std(res.x_est[:, 2:] - res.x[:, 2:])
    assert filt < 0.5 * raw
    assert res.ends_at()


def test_bad_filter_options():
    with pytest.raises(OptionError, match="alpha"):
        LowPass(0.0)
    with pytest.raises(OptionError, match="cutoff"):
        Butterworth(600.0, 1e-3)
    with pytest.raises(OptionError, match="unknown filter"):
        make_filter("median", dt=1e-3)
