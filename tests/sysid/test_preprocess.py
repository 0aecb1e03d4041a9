import numpy as np
import pytest

from pendulab import sysid
from pendulab.errors import DataFormatError, OptionError


def _sine_recording(duration=20.0, fs=500.0, jitter=0.0, seed=0, name="sine", torque="measured"):
    rng = np.random.default_rng(seed)
    n = int(duration * fs)
    t = np.arange(n) / fs + jitter * rng.uniform(0, 1 / fs, n) * (np.arange(n) > 0)
    w = np.array([2 * np.pi * 0.5, 2 * np.pi * 0.8])
    q = np.sin(np.outer(t, w))
    return sysid.Recording(t, q, np.cos(np.outer(t, w)) * w, np.cos(np.outer(t, w)), name,
                           torque)


def test_accelerations_of_a_known_motion():
    data = sysid.preprocess(_sine_recording(jitter=0.5))
    w = np.array([2 * np.pi * 0.5, 2 * np.pi * 0.8])
    t = data.time
    np.testing.assert_allclose(data.ddq, -np.sin(np.outer(t, w)) * w ** 2, atol=2e-3)
    np.testing.assert_allclose(data.x[:, :2], np.sin(np.outer(t, w)), atol=1e-3)
    np.testing.assert_allclose(data.tau, data.tau_raw, atol=1e-3)


def test_uniform_grid_trimming_and_segments():
    recs = [_sine_recording(10.0, jitter=0.8, name="a"), _sine_recording(12.0, name="b")]
    data = sysid.preprocess(recs, cutoff=6.0)
    assert data.fs == pytest.approx(500.0, rel=1e-3)
    assert data.settings["trim"] == pytest.approx(0.5, abs=0.01)  # 3 / 6 Hz
    assert data.names == ("a", "b")
    for seg, rec in enumerate(recs):
        t = data.time[data.segment == seg]
        np.testing.assert_allclose(np.diff(t), 1 / data.fs)
        assert t[0] == pytest.approx(rec.time[0] + 0.5, abs=0.01)
        assert t[-1] == pytest.approx(rec.time[-1] - 0.5, abs=0.01)
    explicit = sysid.preprocess(recs, fs=250.0, trim=1.0, acc_cutoff=3.0)
    assert explicit.fs == 250.0 and explicit.settings["acc_cutoff"] == 3.0
    assert len(explicit) == pytest.approx(len(data) / 2 - 2 * 250, abs=6)


def test_filtering_removes_noise():
    rec = _sine_recording()
    rng = np.random.default_rng(1)
    noisy = sysid.Recording(rec.time, rec.q, rec.dq + 0.05 * rng.standard_normal(rec.dq.shape),
                            rec.tau + 0.05 * rng.standard_normal(rec.tau.shape))
    data, clean = sysid.preprocess(noisy), sysid.preprocess(rec)
    assert np.std(data.tau - clean.tau) < 0.01
    assert np.std(data.x[:, 2:] - clean.x[:, 2:]) < 0.01
    assert np.std(data.ddq - clean.ddq) < 0.3


def test_bad_inputs():
    rec = _sine_recording(1.0)
    with pytest.raises(DataFormatError, match=r"too short; 0.5 s are trimmed"):
        sysid.preprocess(rec)
    with pytest.raises(OptionError, match="mix torque sources"):
        sysid.preprocess([_sine_recording(), _sine_recording(torque="commanded")])
    with pytest.raises(OptionError, match="cutoff must be between"):
        sysid.preprocess(_sine_recording(), cutoff=300.0)
    with pytest.raises(OptionError, match="no recordings"):
        sysid.preprocess([])
    with pytest.raises(OptionError, match="trim must be non-negative"):
        sysid.preprocess(_sine_recording(), trim=-1.0)
