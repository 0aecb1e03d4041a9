import json

import numpy as np
import pytest

from pendulab import params as P
from pendulab.cli.main import main
from pendulab.io import read_csv


def test_excite_writes_a_trajectory(tmp_path):
    out = tmp_path / "exc"
    assert main(["sysid", "excite", "--period", "4", "--harmonics", "3", "--repeats", "2",
                 "--tau-max", "2,1.5", "--seed", "5", "--out", str(out)]) == 0
    result = json.loads((out / "result.json").read_text())
    assert result["seed"] == 5 and result["limits"]["tau"] == [2.0, 1.5]
    cols = read_csv(out / "excitation.csv")
    assert cols["time"][-1] == pytest.approx(8.0) and "acc2" in cols and "tau1" in cols
    assert np.abs(cols["tau2"]).max() <= 1.5 * 1.001
    assert (out / "excitation.png").stat().st_size > 1000


def test_excite_with_a_simulated_tracking_run(tmp_path):
    out = tmp_path / "track"
    assert main(["sysid", "excite", "--period", "4", "--harmonics", "3", "--repeats", "2",
                 "--track", "--plant", "M1", "--out", str(out)]) == 0
    result = json.loads((out / "result.json").read_text())
    assert result["tracking"]["duration"] == 8.0
    assert max(result["tracking"]["rms_tracking_error"][:2]) < 0.05
    cols = read_csv(out / "recording.csv")
    assert {"pos_meas1", "vel_meas2", "tau_con1", "tau_meas2", "pos_des1"} <= set(cols)


@pytest.fixture(scope="module")
def recording_csv(tmp_path_factory, synthetic_recording):
    return synthetic_recording.to_csv(tmp_path_factory.mktemp("rec") / "synthetic.csv")


def test_fit_writes_result_yaml_and_plots(tmp_path, recording_csv, capsys):
    out = tmp_path / "fit"
    assert main(["sysid", "fit", str(recording_csv), "--fixed", "b1", "--fixed", "b2=0.001",
                 "--out", str(out)]) == 0
    result = json.loads((out / "result.json").read_text())
    assert "b1" not in result["free"] and "b2" not in result["free"] and "I1" in result["free"]
    assert result["rmse"]["joint1"] < 0.05 and result["base_rmse"]["joint1"] < 0.05
    assert abs(result["comparison_with_base"]["I2"]["difference"]) < 0.02
    model = P.load(out / "model.yml")
    assert model.I1 == pytest.approx(result["parameters"]["I1"]["value"])
    for name in ("torque_fit.png", "torque_scatter.png"):
        assert (out / name).stat().st_size > 1000
    assert "condition number" in capsys.readouterr().out


def test_fit_errors_are_one_line(tmp_path, recording_csv, capsys):
    assert main(["sysid", "fit", str(recording_csv), "--free", "m1r1 m2 I1",
                 "--out", str(tmp_path / "o")]) == 2
    assert "fix m2" in capsys.readouterr().err
    assert main(["sysid", "fit", str(tmp_path / "missing.csv"), "--out", str(tmp_path)]) == 2
    assert "cannot read" in capsys.readouterr().err
    assert main(["sysid", "fit", str(recording_csv), "--fixed", "m9=1",
                 "--out", str(tmp_path / "o")]) == 2
    assert "unknown fixed parameters" in capsys.readouterr().err
    assert main(["sysid", "fit", str(recording_csv), "--free", "m1r1 m2r2 m2 I2",
                 "--fixed", "m2", "--out", str(tmp_path / "o")]) == 2
    assert "parameters ['m2'] are both free and fixed" in capsys.readouterr().err
    for option in ("--cutoff", "--fs"):
        assert main(["sysid", "fit", str(recording_csv), option, "0",
                     "--out", str(tmp_path / "o")]) == 2
        assert "must be a positive frequency" in capsys.readouterr().err
    binary = tmp_path / "data.xlsx"
    binary.write_bytes(b"PK\x03\x04\xff\xfe\x00\x81")
    assert main(["sysid", "fit", str(binary), "--out", str(tmp_path / "o")]) == 2
    assert "not a text (UTF-8) CSV file" in capsys.readouterr().err


def test_friction_command(tmp_path, m1):
    from pendulab import sysid

    true = m1.replace(b2=0.01)
    ref = sysid.VelocitySteps([1.0, -1.0, 3.0, -3.0], joint=1, hold=2.0, ramp=0.5)
    path = sysid.synthetic_recording(true, ref, ref.duration, 500.0, seed=3).to_csv(
        tmp_path / "steps.csv")
    out = tmp_path / "fr"
    assert main(["sysid", "friction", str(path), "--joints", "2", "--out", str(out)]) == 0
    result = json.loads((out / "result.json").read_text())
    assert result["values"]["cf2"] == pytest.approx(0.078, rel=0.05)
    assert (out / "friction.png").stat().st_size > 1000
