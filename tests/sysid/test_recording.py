import numpy as np
import pytest

from pendulab import sysid
from pendulab.errors import DataFormatError, OptionError
from pendulab.io import write_csv

HEADER = "time,pos_meas1,pos_meas2,vel_meas1,vel_meas2,tau_con1,tau_con2,tau_meas1,tau_meas2"


def _good(n=200, dt=0.002):
    t = np.arange(n) * dt
    x = np.column_stack([np.sin(t), np.cos(t), np.cos(t), -np.sin(t)])
    return {"time": t, "x_meas": x, "tau_con": 0.5 * x[:, :2], "tau_meas": 0.4 * x[:, :2]}


def test_load_picks_measured_or_commanded_torque(tmp_path):
    cols = _good()
    path = write_csv(tmp_path / "run.csv", cols)
    meas = sysid.load_recording(path, "measured")
    con = sysid.load_recording(path, "commanded")
    np.testing.assert_array_equal(meas.tau, cols["tau_meas"])
    np.testing.assert_array_equal(con.tau, cols["tau_con"])
    np.testing.assert_array_equal(meas.q, cols["x_meas"][:, :2])
    np.testing.assert_array_equal(meas.dq, cols["x_meas"][:, 2:])
    assert meas.name == "run.csv" and meas.torque == "measured"


def test_trajectory_files_fall_back_to_pos_vel_tau(tmp_path):
    t = np.arange(100) * 0.01
    path = write_csv(tmp_path / "traj.csv", {"time": t, "x": np.zeros((100, 4)),
                                             "u": np.ones((100, 2))})
    rec = sysid.load_recording(path, "commanded")
    np.testing.assert_array_equal(rec.tau, np.ones((100, 2)))
    with pytest.raises(DataFormatError, match=r"no measured torque columns.*commanded"):
        sysid.load_recording(path, "measured")


def test_round_trip(tmp_path):
    rec = sysid.Recording(*(_good()[k] for k in ("time",)), _good()["x_meas"][:, :2],
                          _good()["x_meas"][:, 2:], _good()["tau_meas"])
    back = sysid.load_recording(rec.to_csv(tmp_path / "r.csv"))
    np.testing.assert_allclose(back.tau, rec.tau)
    np.testing.assert_allclose(back.dq, rec.dq)


def test_the_real_recordings_load(real_files):
    recs = sysid.load_recordings(real_files)
    assert len(recs) == 6
    for rec in recs:
        assert len(rec) == 4997 and rec.duration == pytest.approx(10.0, abs=0.01)


def _write_text(tmp_path, rows):
    path = tmp_path / "bad.csv"
    path.write_text(HEADER + "\n" + "\n".join(",".join(str(v) for v in r) for r in rows) + "\n")
    return path


def _rows(n=100):
    return [[0.002 * i] + [0.1] * 8 for i in range(n)]


def test_nan_is_reported_with_its_place(tmp_path):
    rows = _rows()
    rows[10][3] = "nan"
    with pytest.raises(DataFormatError, match=r"non-finite value in column 'vel_meas1'"):
        sysid.load_recording(_write_text(tmp_path, rows))


def test_non_monotonic_time_is_reported(tmp_path):
    rows = _rows()
    rows[20][0], rows[21][0] = rows[21][0], rows[20][0]
    with pytest.raises(DataFormatError, match="not strictly increasing at sample 21"):
        sysid.load_recording(_write_text(tmp_path, rows))


def test_missing_columns_are_named(tmp_path):
    path = tmp_path / "m.csv"
    path.write_text("time,pos_meas1,pos_meas2,tau_meas1,tau_meas2\n0,0,0,0,0\n0.1,0,0,0,0\n")
    with pytest.raises(DataFormatError, match=r"no velocity columns \(vel_meas1, vel_meas2 or "
                                              r"vel1, vel2\)"):
        sysid.load_recording(path)


def test_missing_file(tmp_path):
    with pytest.raises(DataFormatError, match="cannot read"):
        sysid.load_recording(tmp_path / "nope.csv")


def test_gaps_are_reported_at_preprocessing(tmp_path):
    rows = _rows(3000)
    for r in rows[1500:]:
        r[0] += 0.5
    rec = sysid.load_recording(_write_text(tmp_path, rows))
    with pytest.raises(DataFormatError, match=r"gap of 0.502 s .* at t = 2.998 s"):
        sysid.preprocess(rec)
    assert len(sysid.preprocess(rec, max_gap=1.0)) > 0


def test_in_memory_recordings_are_validated():
    t = np.arange(10) * 0.1
    z = np.zeros((10, 2))
    with pytest.raises(DataFormatError, match=r"dq must have shape \(10, 2\)"):
        sysid.Recording(t, z, np.zeros((9, 2)), z)
    bad = z.copy()
    bad[4, 1] = np.inf
    with pytest.raises(DataFormatError, match="non-finite value in tau at sample 4"):
        sysid.Recording(t, z, z, bad)
    with pytest.raises(DataFormatError, match="not strictly increasing"):
        sysid.Recording(t[::-1], z, z, z)


def test_bad_torque_option(tmp_path):
    with pytest.raises(OptionError, match="torque must be one of"):
        sysid.load_recording(tmp_path / "x.csv", torque="motor")
    with pytest.raises(OptionError, match="no recordings"):
        sysid.load_recordings([])
