import dataclasses
import json

import numpy as np
import pytest

from pendulab import params as P
from pendulab import sysid
from pendulab.dynamics import REGRESSOR_KEYS, composed_parameters
from pendulab.errors import OptionError, ParameterError
from pendulab.filters.offline import zero_phase

from .conftest import DURATION, FS, TAU_NOISE, VEL_NOISE

WELL_EXCITED = {"m1r1", "m2r2", "I1", "I2", "cf1", "cf2"}


def test_noise_free_data_give_the_exact_parameters(m1, reference):
    rec = sysid.synthetic_recording(m1, reference, 30.0, FS, vel_noise=0.0,
                                    tau_noise=0.0, quantisation=None)
    result = sysid.fit(sysid.preprocess(rec), m1)
    true = dict(zip(REGRESSOR_KEYS, composed_parameters(m1), strict=True))
    # exact but for the numerical derivative (the viscous b, 0.006 N m at most, the least
    # determined at 2e-4); the filter's start-up at the recording's ends acts on torque and
    # regressor alike (it biased b1 by -2.7 % when only the regressor had it)
    for key in result.free:
        assert result.values[key] == pytest.approx(true[key], rel=1e-3), key
    assert np.all(result.rmse < 1e-4)  # 2e-6 N m


def test_recovers_every_well_excited_parameter_within_2_percent(synthetic_fit, m1):
    result = synthetic_fit
    assert result.n_samples > 0.99 * 239 * FS
    # well excited = relative standard error below 1 %; the friction slopes b1, b2 of
    # 0.001 N m s/rad add less than 0.01 N m, far below the noise, and are not
    assert set(result.well_determined(0.01)) == WELL_EXCITED
    comparison = result.compare(m1)
    for key in WELL_EXCITED:
        assert abs(comparison[key]["difference"]) < 0.02, (key, comparison[key])
    # the rotor inertia (1.4 % standard error) is within 2 standard errors
    assert abs(result.values["Ir"] - m1.Ir) < 2 * result.std_error["Ir"]
    assert result.condition_number < 10
    assert np.all(result.r2 > 0.999)


def test_rmse_is_at_the_noise_floor(synthetic_fit, synthetic_data, m1):
    result = synthetic_fit
    # against the raw torque: the 0.05 N m noise (plus quantisation and the small error
    # that velocity noise brings into the accelerations)
    assert np.all(result.rmse_raw > TAU_NOISE)
    assert np.all(result.rmse_raw < 1.2 * TAU_NOISE)
    # against the filtered torque: no worse than the true model itself
    truth = sysid.evaluate(synthetic_data, m1)
    assert np.all(result.rmse <= 1.01 * truth["rmse"])
    floor = np.std(zero_phase(TAU_NOISE * np.random.default_rng(0).standard_normal(10**5),
                              synthetic_data.settings["cutoff"], FS))
    assert np.all(result.rmse > floor) and np.all(result.rmse < 4 * floor)


def test_truncated_readings_bias_the_coulomb_friction(m1, reference, synthetic_fit):
    # the drives truncate: read without the half quantum, velocities are 0.019 rad/s low
    # on average, every velocity reversal of the Coulomb columns comes late or early and
    # cf comes out about 2 % low (4 standard errors); the centred readings are unbiased
    plain = sysid.Quantisation.from_firmware("AK80-6-V2", centre=False)
    rec = sysid.synthetic_recording(m1, reference, DURATION, FS, vel_noise=VEL_NOISE,
                                    tau_noise=TAU_NOISE, quantisation=plain, seed=1)
    truncated = sysid.fit(sysid.preprocess(rec), m1)
    for key in ("cf1", "cf2"):
        true = getattr(m1, key)
        assert truncated.values[key] < true - 3 * truncated.std_error[key], key
        assert abs(synthetic_fit.values[key] - true) < 2 * synthetic_fit.std_error[key], key


def test_a_wrong_fixed_parameter_gives_a_worse_fit(synthetic_fit, synthetic_data, m1):
    free = [k for k in sysid.DEFAULT_FREE if k != "I2"]
    right = sysid.fit(synthetic_data, m1, free)
    wrong = sysid.fit(synthetic_data, m1, free, fixed={"I2": 1.3 * m1.I2})
    assert np.all(right.rmse < 1.01 * synthetic_fit.rmse)
    assert wrong.rmse[1] > 1.5 * right.rmse[1]
    assert wrong.rmse_raw[1] > right.rmse_raw[1]
    assert wrong.values["I2"] == pytest.approx(1.3 * m1.I2)
    assert wrong.fixed["I2"] == pytest.approx(1.3 * m1.I2)


def test_a_fixed_m1r1_enters_the_identified_model(synthetic_data, m1):
    free = [k for k in sysid.DEFAULT_FREE if k != "m1r1"]
    result = sysid.fit(synthetic_data, m1, free, fixed={"m1r1": 0.2})
    assert result.params.m1 * result.params.r1 == pytest.approx(0.2, rel=1e-12)
    kept = sysid.fit(synthetic_data, m1, free)  # fixed at the base's value: base m1 and r1
    assert (kept.params.m1, kept.params.r1) == (m1.m1, m1.r1)


def test_subsets_and_bounds(synthetic_data, m1):
    result = sysid.fit(synthetic_data, m1, "m2r2 I2", bounds={"I2": (0.0, 0.02)})
    assert result.free == ("m2r2", "I2")
    assert result.values["I2"] == pytest.approx(0.02)
    assert result.at_bounds == ["I2"] and "bounds" in result.warnings[0]
    assert result.values["m1r1"] == pytest.approx(m1.m1 * m1.r1)


def test_standard_errors(synthetic_fit, synthetic_data, m1):
    iid = sysid.fit(synthetic_data, m1, block=0.0)
    np.testing.assert_allclose([iid.values[k] for k in REGRESSOR_KEYS],
                               [synthetic_fit.values[k] for k in REGRESSOR_KEYS])
    # filtered residuals are correlated over time: the block estimate is the larger one
    for key in synthetic_fit.free:
        assert synthetic_fit.std_error[key] > iid.std_error[key]
    cov = synthetic_fit.covariance
    assert cov.shape == (9, 9)
    np.testing.assert_allclose(np.sqrt(np.diag(cov)), list(synthetic_fit.std_error.values()))


def test_result_is_independent_of_the_chunk_size(synthetic_data, m1, synthetic_fit):
    small = sysid.fit(synthetic_data, m1, chunk=30000)
    for key in REGRESSOR_KEYS:
        assert small.values[key] == pytest.approx(synthetic_fit.values[key], rel=1e-6, abs=1e-12)


def test_filtering_the_regressor_removes_the_coulomb_bias(synthetic_data, m1):
    plain = sysid.fit(synthetic_data, m1, filter_regressor=False)
    assert abs(plain.values["cf2"] / m1.cf2 - 1) > 0.04  # smeared torque steps at reversals


def test_report_files(tmp_path, synthetic_fit, m1):
    result = synthetic_fit
    yml = result.to_yaml(tmp_path / "model.yml")
    model = P.load(yml)
    assert model.l1 == m1.l1 and model.r1 == m1.l1  # SPEC 2.2: r1 = l1, m1 = m1r1 / l1
    assert model.m1 == pytest.approx(result.values["m1r1"] / m1.l1)
    assert model.m2 * model.r2 == pytest.approx(result.values["m2r2"])
    np.testing.assert_allclose(composed_parameters(model),
                               [result.values[k] for k in REGRESSOR_KEYS])
    data = json.loads(result.to_json(tmp_path / "result.json").read_text())
    assert data["parameters"]["I1"]["free"] and not data["parameters"]["m2"]["free"]
    assert data["parameters"]["m2"]["std_error"] is None
    assert set(data["rmse"]) == {"joint1", "joint2", "total"}
    assert "m1r1" in result.summary() and "(fixed)" in result.summary()


def test_unidentifiable_and_bad_choices_are_refused(synthetic_data, m1):
    with pytest.raises(OptionError, match=r"not identifiable.*fix m2"):
        sysid.fit(synthetic_data, m1, ["m1r1", "m2", "I1"])
    with pytest.raises(OptionError, match="unknown free parameters"):
        sysid.fit(synthetic_data, m1, ["m1", "I1"])
    with pytest.raises(OptionError, match="both free and fixed"):
        sysid.fit(synthetic_data, m1, ["I1"], fixed={"I1": 0.1})
    with pytest.raises(OptionError, match="not free"):
        sysid.fit(synthetic_data, m1, ["I1"], bounds={"I2": (0, 1)})
    with pytest.raises(OptionError, match="must be below the upper bounds"):
        sysid.fit(synthetic_data, m1, ["I1"], bounds={"I1": (0.1, 0.1)})
    with pytest.raises(OptionError, match="no free parameters"):
        sysid.fit(synthetic_data, m1, [])
    bare = dataclasses.replace(synthetic_data, settings={})  # not from preprocess()
    with pytest.raises(OptionError, match="filter_regressor=False"):
        sysid.fit(bare, m1)
    assert sysid.fit(bare, m1, filter_regressor=False).params is not None


def test_a_joint_that_never_moves(m1):
    t = np.arange(0, 20, 0.002)
    z = np.zeros((t.size, 2))
    q = np.column_stack([0.3 * np.sin(t), 0 * t])
    rec = sysid.Recording(t, q, np.column_stack([0.3 * np.cos(t), 0 * t]), z)
    with pytest.raises(OptionError, match="do not enter these data"):
        sysid.fit(sysid.preprocess(rec), m1, ["m1r1", "b2"])


def test_values_that_are_not_a_valid_model_still_give_a_report(tmp_path, synthetic_data, m1):
    result = sysid.fit(synthetic_data, m1, ["m1r1", "I1"], bounds={"m1r1": (-1.0, 0.0)})
    assert result.params is None and "m1 must be positive" in result.invalid_model
    assert any("no parameter file" in w for w in result.warnings)
    assert result.to_dict()["model"] is None and np.all(np.isfinite(result.rmse))
    with pytest.raises(ParameterError, match="m1 must be positive"):
        result.to_yaml(tmp_path / "m.yml")
