import numpy as np

from pendulab.roa import ROAEstimate, Verification


def _estimate(converged=20, n=20):
    fails = np.zeros((n - converged, 4)) + 0.3
    ver = Verification(n, converged, (0.9, 1.0), 5.0, 0.01, 0.01, fails, converged - 1)
    return ROAEstimate(0.5, np.diag([1.0, 2.0, 3.0, 4.0]), "sos", "clarabel", 123, ver,
                       {"estimate": 1.0, "verification": 0.2}, {"form": "saturation"})


def test_json_round_trip(tmp_path):
    est = _estimate(17)
    back = ROAEstimate.from_json(est.to_json(tmp_path / "e.json"))
    assert back.rho == est.rho and back.solver == "clarabel" and back.seed == 123
    np.testing.assert_array_equal(back.S, est.S)
    assert back.verification.n_converged == 17 and back.verification.n_decreasing == 16
    assert "dV/dt >= 0 at 4 of them" in back.summary()
    np.testing.assert_array_equal(back.verification.failures, est.verification.failures)
    assert back.volume == est.volume and back.info == est.info and back.status == "refuted"


def test_status_is_never_certain_without_a_passing_check():
    assert _estimate().status == "verified"
    refuted = _estimate(19)
    assert refuted.status == "refuted" and "REFUTED" in refuted.summary()
    assert refuted.verification.fraction == 0.95
    bare = ROAEstimate(0.5, np.eye(4), "sos", "csdp")
    assert bare.status == "unverified" and "NOT verified" in bare.summary()
