"""The unscented Kalman filter: a non-affine filter in the simulation's Python stage."""

import numpy as np
import pytest

from pendulab import params as P
from pendulab.control import LQRController
from pendulab.filters import KalmanFilter, UnscentedKalmanFilter, is_affine, make_filter
from pendulab.sim import simulate

NOISE = np.array([0.002, 0.002, 0.05, 0.05])


def _rms(a) -> float:
    return float(np.sqrt(np.mean(np.square(a))))


@pytest.fixture(scope="module")
def plant():
    return P.load("M2.1", robot="pendubot")


def test_ukf_reduces_velocity_noise_and_matches_the_kalman_filter_near_the_top(plant):
    dt, x0 = 2e-3, [np.pi - 0.03, 0.03, 0.0, 0.0]
    runs = {}
    for name, f in (("raw", None), ("kalman", KalmanFilter(plant, dt, R_meas=NOISE ** 2)),
                    ("ukf", UnscentedKalmanFilter(plant, dt, R_meas=NOISE ** 2))):
        runs[name] = simulate(plant, LQRController(plant), x0, 3.0, dt, meas_noise=NOISE,
                              filter=f, seed=3)
    assert not is_affine(UnscentedKalmanFilter(plant, dt)) and not runs["ukf"].meta["compiled"]
    raw = _rms(runs["raw"].x_meas[:, 2:] - runs["raw"].x[:, 2:])
    err = {n: _rms(r.x_est[:, 2:] - r.x[:, 2:]) for n, r in runs.items()}
    assert raw == pytest.approx(0.05, rel=0.05)
    assert err["ukf"] < 0.4 * raw
    assert err["ukf"] <= 1.02 * err["kalman"]  # as good as the linear filter where it is exact
    assert all(r.ends_at() for r in runs.values())


def test_ukf_tracks_a_large_swing_where_the_linear_filter_is_wrong():
    # a free swing from 1 rad: far from the Kalman filter's linearisation point
    from pendulab.control.builtin import ZeroTorque

    plant = P.load("M1.1", robot="acrobot")
    dt = 2e-3
    err = {}
    for name in ("kalman", "ukf"):
        f = make_filter(name, dt=dt, params=plant, R_meas=NOISE ** 2)
        res = simulate(plant, ZeroTorque(), [1.0, 0.0, 0.0, 0.0], 2.0, dt, meas_noise=NOISE,
                       filter=f, seed=1)
        err[name] = _rms(res.x_est[:, 2:] - res.x[:, 2:])
    assert err["ukf"] < 0.5 * 0.05 and err["ukf"] < 0.5 * err["kalman"]


def test_ukf_follows_the_measured_turn_and_starts_at_the_reset_state(plant):
    f = UnscentedKalmanFilter(plant, 2e-3)
    x0 = np.array([np.pi, 0.0, 0.0, 0.0])
    f.reset(x0)
    np.testing.assert_allclose(f(x0), x0, atol=1e-15)  # the first call only corrects
    shifted = f(x0 - [2 * np.pi, 0, 0, 0])  # the same state, one turn lower
    assert abs(shifted[0] - (np.pi - 2 * np.pi)) < 1e-3


def test_ukf_on_the_rig_path_is_the_simulation_filter_stage(plant):
    # Filtered(controller, ukf), as `pendulab rig run --filter ukf` runs it, and the
    # simulation's Python filter stage: the same run (process noise, so that the first reading
    # at which Filtered starts the filter is the start state)
    from pendulab.control import Filtered

    dt, x0 = 2e-3, [np.pi - 0.05, 0.05, 0.0, 0.0]
    noise = {"process_noise": [0.0, 0.0, 0.005, 0.005], "seed": 5}
    staged = simulate(plant, LQRController(plant), x0, 1.0, dt,
                      filter=UnscentedKalmanFilter(plant, dt), **noise)
    wrapped = simulate(plant, Filtered(LQRController(plant), UnscentedKalmanFilter(plant, dt)),
                       x0, 1.0, dt, **noise)
    assert np.max(np.abs(staged.x_est - staged.x)) > 1e-5  # the filter matters here
    np.testing.assert_allclose(wrapped.x, staged.x, rtol=0, atol=1e-9)
    assert staged.ends_at()
