"""Trajectory CSV files: round trip, the community's files, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab.errors import DataFormatError, ShapeError
from pendulab.trajopt import Trajectory


def _traj(n=11, gains=True, rng=None):
    rng = rng or np.random.default_rng(0)
    return Trajectory(t=0.01 * np.arange(n), X=rng.normal(size=(n, 4)),
                      U=rng.normal(size=(n, 2)),
                      K=rng.normal(size=(n, 2, 4)) if gains else None,
                      k=rng.normal(size=(n, 2)) if gains else None)


@pytest.mark.parametrize("gains", [True, False])
def test_csv_round_trip(tmp_path, gains):
    traj = _traj(gains=gains)
    path = traj.to_csv(tmp_path / "trajectory.csv")
    back = Trajectory.from_csv(path)
    for name in ("t", "X", "U") + (("K", "k") if gains else ()):
        np.testing.assert_array_equal(getattr(back, name), getattr(traj, name))
    assert (back.K is None) == (not gains)
    header = path.read_text().splitlines()[0].split(",")
    assert header[:7] == ["time", "pos1", "pos2", "vel1", "vel2", "tau1", "tau2"]
    if gains:
        assert header[7:] == ["K11", "K12", "K13", "K14", "K21", "K22", "K23", "K24", "k1", "k2"]


@pytest.mark.parametrize("name,active", [("design_C.0_model_3.1_acrobot", 1),
                                         ("design_A.0_model_2.1_pendubot", 0)])
def test_reads_community_files(shared_data, name, active):
    traj = Trajectory.from_csv(shared_data / "trajectories" / name / "trajectory.csv")
    assert traj.t.shape == (5999,) and traj.dt == pytest.approx(0.001)
    assert traj.K.shape == (5999, 2, 4) and traj.has_gains
    assert np.all(traj.K[:, 1 - active] == 0.0) and np.any(traj.K[:, active] != 0.0)
    assert np.all(traj.U[:, 1 - active] == 0.0)
    assert abs(abs(traj.X[-1, 0]) - np.pi) < 0.01


def _write(path, text):
    path.write_text(text)
    return path


def test_missing_columns(tmp_path):
    path = _write(tmp_path / "a.csv", "time,pos1,pos2,vel1,vel2,tau1\n0,0,0,0,0,0\n0.1,0,0,0,0,0\n")
    with pytest.raises(DataFormatError, match="tau2"):
        Trajectory.from_csv(path)


def test_incomplete_gains(tmp_path):
    path = _write(tmp_path / "a.csv", "time,pos1,pos2,vel1,vel2,tau1,tau2,K11\n"
                  "0,0,0,0,0,0,0,1\n0.1,0,0,0,0,0,0,1\n")
    with pytest.raises(DataFormatError, match="K12"):
        Trajectory.from_csv(path)


def test_non_uniform_time(tmp_path):
    rows = "\n".join(f"{t},0,0,0,0,0,0" for t in (0.0, 0.1, 0.2, 0.4, 0.5))
    path = _write(tmp_path / "a.csv", "time,pos1,pos2,vel1,vel2,tau1,tau2\n" + rows + "\n")
    with pytest.raises(DataFormatError, match="not uniform"):
        Trajectory.from_csv(path)


def test_bad_arrays():
    with pytest.raises(ShapeError, match="X"):
        Trajectory(t=np.arange(3.0), X=np.zeros((3, 3)), U=np.zeros((3, 2)))
    with pytest.raises(DataFormatError, match="increasing"):
        Trajectory(t=np.array([0.0, 0.0, 1.0]), X=np.zeros((3, 4)), U=np.zeros((3, 2)))
    with pytest.raises(DataFormatError, match="non-finite"):
        Trajectory(t=np.arange(2.0), X=np.full((2, 4), np.nan), U=np.zeros((2, 2)))
    for t in ([0.0, np.nan, 0.2], [0.0, np.inf]):
        with pytest.raises(DataFormatError, match="time sample .* is not finite"):
            Trajectory(t=np.array(t), X=np.zeros((len(t), 4)), U=np.zeros((len(t), 2)))
