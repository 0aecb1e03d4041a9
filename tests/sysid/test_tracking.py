import numpy as np
import pytest

from pendulab import sysid
from pendulab.errors import OptionError
from pendulab.io import read_csv
from pendulab.sysid.tracking import tracking_run


@pytest.fixture(scope="module")
def run(m1, reference):
    nominal = m1.replace(I1=1.1 * m1.I1, m2=0.9 * m1.m2)  # the feed-forward model is off
    return tracking_run(m1, reference, duration=60.0, model=nominal,
                        vel_noise=0.05, tau_noise=0.05, seed=4)


def test_run_is_recorded_in_the_experiment_layout(tmp_path, run):
    cols = read_csv(run.to_csv(tmp_path / "run.csv"))
    for name in ("time", "pos1", "vel2", "pos_meas1", "vel_meas2", "pos_des1", "vel_des2",
                 "tau_con1", "tau_meas2", "tau_des1"):
        assert name in cols
    assert cols["time"][1] - cols["time"][0] == pytest.approx(0.002)
    assert cols["time"][-1] == pytest.approx(60.0)
    # PD + feed-forward tracks the reference closely despite the wrong nominal model
    assert np.all(run.tracking_error[:2] < 0.05)
    rec = sysid.load_recording(tmp_path / "run.csv", torque="commanded")
    assert rec.torque == "commanded" and len(rec) == cols["time"].size


def test_fit_on_the_tracking_run(run, m1):
    result = sysid.fit(sysid.preprocess(run.recording()), m1)
    for key, row in result.compare(m1).items():
        if key in ("m1r1", "m2r2", "I1", "I2", "cf1", "cf2"):
            assert abs(row["difference"]) < 0.03, (key, row)
    assert np.all(result.rmse_raw < 0.08)


def test_needs_full_actuation(m1, reference):
    with pytest.raises(OptionError, match="both joints actuated"):
        tracking_run(m1.with_robot("acrobot"), reference, duration=1.0)
