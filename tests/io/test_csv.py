import numpy as np
import pytest

from pendulab.errors import DataFormatError
from pendulab.io import check_time, group, read_csv, write_csv


def test_every_community_csv_loads_unchanged(shared_data):
    files = sorted(shared_data.rglob("*.csv"))
    assert len(files) == 11
    for f in files:
        cols = read_csv(f)
        n = len(cols["time"])
        assert n > 4000
        assert all(len(v) == n for v in cols.values())
        check_time(cols["time"], str(f))
        if "pos1" in cols:
            assert group(cols, "x").shape == (n, 4)
            assert group(cols, "K").shape == (n, 8)
        else:
            assert group(cols, "x_meas").shape == (n, 4)
            assert group(cols, "tau_meas").shape == (n, 2)


def test_round_trip_in_spec_order(tmp_path):
    t = np.linspace(0, 1, 11)
    path = write_csv(tmp_path / "a.csv", {"tau_con": np.ones((11, 2)), "x": np.zeros((11, 4)),
                                          "time": t})
    header = path.read_text().splitlines()[0]
    assert header == "time,pos1,pos2,vel1,vel2,tau_con1,tau_con2"
    cols = read_csv(path)
    np.testing.assert_array_equal(cols["time"], t)


@pytest.mark.parametrize("text,match", [
    ("", "empty file"),
    ("time,pos1\n", "no data rows"),
    ("pos1,pos2\n1,2\n", "missing required columns \\['time'\\]"),
    ("time,pos1\n0,1\n0.1,abc\n", "malformed data"),
    ("time,pos1\n0,1\n0.1,nan\n", "non-finite value in column 'pos1' at data row 2"),
    ("time,pos1\n0,1,2\n", "malformed data|values per row"),
    ("time,time\n0,1\n", "duplicate column"),
])
def test_malformed_csv(tmp_path, text, match):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(DataFormatError, match=match):
        read_csv(f)


def test_time_checks():
    with pytest.raises(DataFormatError, match="not strictly increasing at sample 2"):
        check_time(np.array([0.0, 0.1, 0.1, 0.3]))
    with pytest.raises(DataFormatError, match="not uniform"):
        check_time(np.array([0.0, 0.1, 0.2, 0.35]), uniform=True)
    assert check_time(np.array([0.0, 0.1, 0.2])) == pytest.approx(0.1)


def test_missing_file(tmp_path):
    with pytest.raises(DataFormatError, match="cannot read"):
        read_csv(tmp_path / "nope.csv")


def test_interrupted_json_write_keeps_the_previous_file(tmp_path, monkeypatch):
    import pathlib

    from pendulab.io import read_json, write_json

    path = write_json(tmp_path / "result.json", {"score": 0.5})
    original = pathlib.Path.write_text

    def torn(self, text, *args, **kwargs):  # killed after writing a few bytes
        original(self, text[:5], *args, **kwargs)
        raise KeyboardInterrupt

    monkeypatch.setattr(pathlib.Path, "write_text", torn)
    with pytest.raises(KeyboardInterrupt):
        write_json(path, {"score": 0.9, "more": list(range(100))})
    monkeypatch.undo()
    assert read_json(path) == {"score": 0.5}
