"""The six real sys-id recordings of the M1 rig (design_A.0, 2022-08-15), friction fixed at
b = 0.001, cf = (0.093, 0.078) as their README says, m2 fixed at M1's value.

Measured with the defaults (6 Hz cutoff, measured torque): RMSE 0.117 / 0.071 N m
(M1 itself: 0.131 / 0.070 N m on the same data); m1r1 -12.6 %, m2r2 -1.8 %, I1 -11.5 %,
I2 -1.5 %, Ir -4.9 % from M1; the combinations joint 1 determines, m1r1 + l1 m2 and
I1 + l1^2 m2, -6.0 % and -5.7 %.
"""

import numpy as np
import pytest

from pendulab import sysid

FREE = ("m1r1", "m2r2", "I1", "I2", "Ir")


@pytest.fixture(scope="module")
def real_data(real_files):
    return sysid.preprocess(sysid.load_recordings(real_files, torque="measured"))


@pytest.fixture(scope="module")
def real_fit(real_data, m1):
    return sysid.fit(real_data, m1, FREE)


def test_torque_rmse(real_fit, real_data, m1):
    assert real_fit.n_samples == pytest.approx(6 * 9 * 500, rel=0.01)
    assert np.all(real_fit.rmse < 0.2) and np.all(real_fit.rmse_raw < 0.2)
    assert np.all(real_fit.r2 > 0.85)
    # the least-squares optimum fits no worse than M1 (its values are feasible)
    base = sysid.evaluate(real_data, m1)
    assert np.sum(real_fit.rmse ** 2) <= np.sum(base["rmse"] ** 2)
    assert np.all(base["rmse"] < 0.2)


def test_parameters_near_m1(real_fit, m1):
    diff = {k: v["difference"] for k, v in real_fit.compare(m1).items()}
    assert abs(diff["m2r2"]) < 0.05 and abs(diff["I2"]) < 0.05
    assert abs(diff["m1r1"]) < 0.2 and abs(diff["I1"]) < 0.2
    assert abs(diff["m1r1 + l1 m2"]) < 0.1 and abs(diff["I1 + l1^2 m2"]) < 0.1
    assert abs(diff["Ir"]) < 0.5
    assert real_fit.fixed["cf1"] == 0.093 and real_fit.fixed["b2"] == 0.001
    assert real_fit.condition_number < 20


def test_commanded_torque_gives_a_similar_fit(real_files, real_fit, m1):
    data = sysid.preprocess(sysid.load_recordings(real_files, torque="commanded"))
    fit = sysid.fit(data, m1, FREE)
    assert np.all(fit.rmse < 0.2)
    for key in ("m1r1", "m2r2", "I1", "I2"):
        assert fit.values[key] == pytest.approx(real_fit.values[key], rel=0.05)
