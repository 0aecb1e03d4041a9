import numpy as np
import pytest

from pendulab.design import (
    BLAS_THREAD_VARIABLES,
    DesignMap,
    DesignStudy,
    WorkerPool,
    length_grid,
    optimize,
    volume_map,
)
from pendulab.errors import OptionError
from pendulab.roa import RunSettings

#: Small estimates keep the tests fast.
FAST = {"n_samples": 3_000, "n_verify": 20, "runs": RunSettings(t_final=3.0)}


def _blas_threads():
    import os

    return {name: os.environ.get(name) for name in BLAS_THREAD_VARIABLES}


def test_study_uses_the_spec7_design_model():
    study = DesignStudy("pendubot", options=FAST)
    p = study.model(0.25, 0.3)
    assert (p.m1, p.m2, p.r1, p.r2, p.tl1, p.tl2) == (0.6, 0.6, 0.25, 0.3, 6.0, 0.0)
    assert p.I2 == pytest.approx(0.6 * 0.3 ** 2) and p.Ir == p.cf1 == p.b2 == 0.0
    a, b = study.evaluate(0.25, 0.3), study.evaluate(0.25, 0.3)
    assert a.volume == b.volume > 0 and a.status == "verified"  # common random numbers
    with pytest.raises(OptionError, match="acrobot or the pendubot"):
        DesignStudy("full")
    with pytest.raises(OptionError, match="unknown ROA method"):
        DesignStudy("acrobot", "guess")


def test_volume_map_is_the_same_serial_and_parallel(tmp_path):
    study = DesignStudy("acrobot", options=FAST)
    grid1, grid2 = length_grid(3, 0.15, 0.35), length_grid(2, 0.2, 0.3)
    before = _blas_threads()
    serial = volume_map(study, grid1, grid2, workers=1, progress=False)
    parallel = volume_map(study, grid1, grid2, workers=2, progress=False)
    assert _blas_threads() == before  # the parent's environment is restored
    assert serial.volume.shape == (3, 2)
    np.testing.assert_array_equal(serial.volume, parallel.volume)
    np.testing.assert_array_equal(serial.rho, parallel.rho)
    l1, l2, vol = serial.best()
    assert vol == serial.volume[serial.status == "verified"].max()
    assert l1 in grid1 and l2 in grid2
    assert serial.best(verified_only=False)[2] == serial.volume.max()
    back = DesignMap.from_json(serial.to_json(tmp_path / "map.json"))
    np.testing.assert_array_equal(back.volume, serial.volume)
    assert back.study == study and back.best() == serial.best()


def _worker_threads():
    import os

    return os.environ.get("OMP_NUM_THREADS"), os.environ.get("OPENBLAS_NUM_THREADS")


def test_workers_run_with_one_blas_thread():
    with WorkerPool(2, progress=False) as pool:
        assert pool.map(_worker_threads, [()] * 2) == [("1", "1")] * 2
    with pytest.raises(OptionError, match="positive integer"):
        WorkerPool(0)


def test_cmaes_stays_in_the_box_and_is_seeded(tmp_path):
    study = DesignStudy("pendubot", options=FAST)
    runs = [optimize(study, (0.2, 0.3), max_evals=12, seed=3, progress=False)
            for _ in range(2)]
    opt = runs[0]
    assert opt.best == runs[1].best
    assert opt.evaluations >= 12
    assert opt.best.volume == max(p.volume for p in opt.history if p.status != "refuted")
    for p in opt.history:
        assert 0.2 <= p.l1 <= 0.3 and 0.2 <= p.l2 <= 0.3
    data = opt.to_dict()
    assert data["best"]["l1"] == opt.best.l1 and len(data["history"]) == opt.evaluations
    assert opt.to_json(tmp_path / "opt.json").stat().st_size > 100


class _RefutedAtLongLinks:
    """A stand-in study: volume grows with l1 + l2, but estimates with l1 > 0.27 are
    refuted by their check (as too-large SOS levels would be)."""

    robot = "pendubot"

    @staticmethod
    def evaluate(l1, l2):
        from pendulab.design.study import DesignPoint

        status = "refuted" if l1 > 0.27 else "verified"
        return DesignPoint(l1, l2, 1.0, 10.0 * (l1 + l2), 1.0, status)


def test_cmaes_credits_no_volume_to_refuted_estimates():
    opt = optimize(_RefutedAtLongLinks(), (0.2, 0.3), max_evals=60, seed=1, progress=False)
    assert any(p.status == "refuted" for p in opt.history)  # the search went there
    assert opt.best.status == "verified" and opt.best.l1 <= 0.27
    assert opt.best.l1 > 0.25 and opt.best.l2 > 0.27  # and went towards the verified edge
