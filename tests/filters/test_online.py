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


@pytest.mark.parametrize("turns", [-1, 1])
def test_kalman_filter_balances_at_every_equivalent_upright(turns):
    # q1 = pi - 2 pi = -pi is the upright too: the filter runs in the frame of its
    # linearisation point, so the run is the one at q1 = pi shifted by whole turns
    from pendulab.control import LQRController
    from pendulab.sim import simulate

    plant = P.load("M2.1", robot="pendubot")
    dt, noise = 2e-3, [0.002, 0.002, 0.2, 0.2]
    ctrl = LQRController(plant)
    runs = []
    for q1 in (np.pi - 0.03, np.pi - 0.03 + 2 * np.pi * turns):
        kf = KalmanFilter(plant, dt, R_meas=np.square(noise))
        runs.append(simulate(plant, ctrl, [q1, 0.03, 0, 0], 2.0, dt, meas_noise=noise,
                             filter=kf, seed=3))
    base, shifted = runs
    assert shifted.ends_at()
    offset = np.array([2 * np.pi * turns, 0, 0, 0])
    np.testing.assert_allclose(shifted.x_est - offset, base.x_est, atol=1e-9)
    np.testing.assert_allclose(shifted.x - offset, base.x, atol=1e-9)


def test_centred_filter_call_matches_the_simulation_loop():
    # a free swing through the bottom crosses the edge of the Kalman filter's frame
    # (q1 = 0, pi from its centre): the Python call and the compiled loop agree there
    from pendulab.control.builtin import ZeroTorque
    from pendulab.sim import simulate

    plant = P.load("M1.1", robot="acrobot")
    dt = 2e-3
    kf = KalmanFilter(plant, dt)
    res = simulate(plant, ZeroTorque(), [1.0, 0.0, 0.0, 0.0], 2.0, dt,
                   meas_noise=[0.01, 0.01, 0.1, 0.1], filter=kf, seed=1)
    assert np.any(res.x[:, 0] > 0) and np.any(res.x[:, 0] < 0)
    assert any(kf.matrices().shift(x)[0] != 0 for x in res.x_meas)  # the frame moved
    f = KalmanFilter(plant, dt)
    f.reset(res.x[0])  # the loop starts the filter at the true initial state
    est = np.array([f(x) for x in res.x_meas])  # (zero torque: u_prev = 0)
    np.testing.assert_allclose(est, res.x_est, rtol=0, atol=1e-9)


def test_bad_filter_options():
    with pytest.raises(OptionError, match="alpha"):
        LowPass(0.0)
    with pytest.raises(OptionError, match="cutoff"):
        Butterworth(600.0, 1e-3)
    with pytest.raises(OptionError, match="unknown filter"):
        make_filter("median", dt=1e-3)


def test_cut_low_pass_reads_slow_velocities_as_zero():
    from pendulab.filters import CutLowPass, is_affine

    f = CutLowPass([1.0, 1.0, 0.5, 0.5], velocity_cut=0.1)
    f.reset(np.zeros(4))
    np.testing.assert_allclose(f(np.array([0.3, -0.2, 0.09, -0.5])), [0.3, -0.2, 0.0, -0.25])
    np.testing.assert_allclose(f(np.array([0.3, -0.2, 0.2, -0.05])), [0.3, -0.2, 0.1, -0.125])
    assert not is_affine(f)  # the dead zone: the Python filter stage
    with pytest.raises(OptionError, match="velocity_cut"):
        CutLowPass(velocity_cut=-1.0)
