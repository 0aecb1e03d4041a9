"""The filter registry: entries with declared options; unknown options refused."""

import numpy as np
import pytest

from pendulab import params as P
from pendulab.errors import OptionError, ShapeError
from pendulab.filters import (
    Butterworth,
    KalmanFilter,
    LowPass,
    NoFilter,
    UnscentedKalmanFilter,
    available_filters,
    filter_entry,
    make_filter,
    register_filter,
)
from pendulab.filters import registry as reg


@pytest.fixture
def plant():
    return P.load("M2.1", robot="pendubot")


def test_builtins_are_registered_with_their_options():
    assert available_filters()[:5] == ("none", "lowpass", "butterworth", "kalman", "ukf")
    assert list(filter_entry("lowpass").options) == ["alpha"]
    assert list(filter_entry("butterworth").options) == ["cutoff", "order", "components"]
    assert {"R_meas", "Q_proc"} <= set(filter_entry("kalman").options)
    assert {"R_meas", "Q_proc", "P0", "substeps"} <= set(filter_entry("ukf").options)
    assert filter_entry("kalman").needs_params and not filter_entry("lowpass").needs_params
    assert all(filter_entry(n).help for n in available_filters())


def test_make_filter_builds_what_the_classes_build(plant):
    dt = 2e-3
    assert isinstance(make_filter(None, dt=dt), NoFilter)
    lp = make_filter("LowPass", dt=dt, alpha=[1, 1, 0.2, 0.2])
    assert isinstance(lp, LowPass) and lp.alpha.tolist() == [1, 1, 0.2, 0.2]
    assert make_filter("lowpass", dt=dt).alpha.tolist() == [1, 1, 0.3, 0.3]
    bw = make_filter("butterworth", dt=dt, order=3)
    assert isinstance(bw, Butterworth) and bw.cutoff == 0.1 / dt and bw.order == 3
    R = [1e-6, 1e-6, 4e-4, 4e-4]
    kf = make_filter("kalman", dt=dt, params=plant, R_meas=R)
    np.testing.assert_array_equal(kf.gain, KalmanFilter(plant, dt, R_meas=R).gain)
    ukf = make_filter("ukf", dt=dt, params=plant, Q_proc=[0, 0, 1e-3, 1e-3])
    assert isinstance(ukf, UnscentedKalmanFilter) and ukf.Q[2, 2] == 1e-3


@pytest.mark.parametrize("name,options,error,message", [
    ("median", {}, OptionError, "unknown filter 'median'; expected one of none, lowpass"),
    ("lowpass", {"alfa": 0.2}, OptionError,
     r"unknown option\(s\) \['alfa'\] of filter 'lowpass'; known: alpha"),
    ("none", {"alpha": 0.2}, OptionError, "of filter 'none'; it takes none"),
    ("kalman", {}, OptionError, "the kalman filter needs the model parameters"),
    ("lowpass", {"alpha": "strong"}, OptionError, "bad options .* of filter 'lowpass'"),
    ("butterworth", {"order": [1, 2]}, OptionError, "of filter 'butterworth'"),
    ("lowpass", {"alpha": 0.0}, OptionError, "alpha must lie in"),
])
def test_bad_filter_names_and_options(name, options, error, message):
    with pytest.raises(error, match=message):
        make_filter(name, dt=1e-3, **options)


def test_bad_ukf_options(plant):
    with pytest.raises(ShapeError, match="R_meas must have 4 entries"):
        make_filter("ukf", dt=1e-3, params=plant, R_meas=[1e-3])
    with pytest.raises(OptionError, match="non-negative variances"):
        make_filter("ukf", dt=1e-3, params=plant, Q_proc=[0, 0, -1, 0])
    with pytest.raises(OptionError, match="substeps"):
        make_filter("ukf", dt=1e-3, params=plant, substeps=0)
    with pytest.raises(OptionError, match="alpha > 0"):
        make_filter("ukf", dt=1e-3, params=plant, alpha=0.0)


class _Hold:
    """Holds the first measurement of each joint's velocity for ``n`` steps (not affine in
    the registry's sense: no matrices)."""

    name = "hold"

    def __init__(self, dt: float, n: int = 2) -> None:
        self.n = n

    def reset(self, x0) -> None:
        self.k, self.last = 0, np.asarray(x0, dtype=float)

    def __call__(self, x_meas, u_prev=(0.0, 0.0)):
        if self.k % self.n == 0:
            self.last = np.asarray(x_meas, dtype=float)
        self.k += 1
        return self.last.copy()


def test_a_registered_filter_runs_in_simulate_with_its_options():
    from pendulab.control import LQRController
    from pendulab.sim import simulate

    register_filter("hold", _Hold)
    try:
        assert list(filter_entry("hold").options) == ["n"]
        assert filter_entry("hold").help.startswith("Holds the first measurement")
        with pytest.raises(OptionError, match="already registered"):
            register_filter("hold", _Hold)
        plant = P.load("M2.1", robot="pendubot")
        f = make_filter("hold", dt=2e-3, n=3)
        res = simulate(plant, LQRController(plant), [np.pi - 0.05, 0.05, 0, 0], 0.5, 2e-3,
                       filter=f)
        assert res.meta["filter"] == "hold" and not res.meta["compiled"]
        np.testing.assert_array_equal(res.x_est[1:3], res.x_meas[[0, 0]])
        np.testing.assert_array_equal(res.x_est[3], res.x_meas[3])
    finally:
        reg._REGISTRY.pop("hold", None)
