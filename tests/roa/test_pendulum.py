"""The three estimators on the paper's models M1 and M2 (ideal variants, Q = I, R = 1)."""

import numpy as np
import pytest

from pendulab.params import load
from pendulab.roa import ellipsoid_volume, lqr_closed_loop, najafi, simulation

CASES = [("M1.1", "acrobot"), ("M1.1", "pendubot"), ("M2.1", "acrobot"), ("M2.1", "pendubot")]


@pytest.mark.parametrize("name,robot", CASES)
def test_three_methods_are_consistent(name, robot):
    pytest.importorskip("pydrake")
    from pendulab.roa.sos import sos

    loop = lqr_closed_loop(load(name, robot=robot))
    lyap = najafi(loop, 50_000, seed=0, n_verify=100)
    sim = simulation(loop, 800, seed=0, n_verify=100)
    cert = sos(loop, "clarabel", "saturation", n_verify=100, seed=0)
    # the verified SOS level is a lower bound of what the closed loop achieves ...
    assert cert.status == "verified" and cert.verification.fraction == 1.0
    assert 0 < cert.rho <= sim.rho
    # ... and, up to the error of its Taylor model, of the Lyapunov level Najafi bounds above
    assert cert.rho <= 1.05 * lyap.rho
    # the level on which V decreases lies inside the region of attraction
    assert lyap.rho <= 1.05 * sim.rho
    for est in (lyap, sim, cert):
        assert est.volume == pytest.approx(ellipsoid_volume(loop.S, est.rho))
        assert est.volume == pytest.approx(np.pi ** 2 / 2 * est.rho ** 2
                                           / np.sqrt(np.linalg.det(loop.S)), rel=1e-9)


def test_solvers_and_forms_agree_below_saturation():
    pytest.importorskip("pydrake")
    from pendulab.roa.sos import sos

    loop = lqr_closed_loop(load("M1.1", robot="pendubot"))
    results = [sos(loop, solver, form, n_verify=20).rho
               for solver in ("clarabel", "csdp") for form in ("plain", "saturation")]
    # the certified level is below the saturation level, where both forms coincide
    assert max(results) < loop.saturation_level()
    np.testing.assert_allclose(results, results[0], rtol=0.011)


def test_sos_model_is_the_taylor_series_of_our_dynamics():
    pytest.importorskip("pydrake")
    from pendulab.roa.sos import PolynomialModel

    loop = lqr_closed_loop(load("M2.1", robot="acrobot"))
    model = PolynomialModel(loop, "plain", taylor_degree=3)
    region = model.regions[0]
    L = np.linalg.cholesky(loop.S)
    rng = np.random.default_rng(0)
    for scale in (1e-2, 2e-2):
        z = rng.normal(size=4) * scale
        e = np.linalg.solve(L.T, z)[None, :]
        env = dict(zip(model.z, z))
        approx = sum(p.Evaluate(env) for p in region.vdot_parts)
        # the closed loop without saturation (|K e| is far below the limit here)
        exact = loop.Vdot(e)[0]
        assert abs(approx - exact) <= 50 * scale ** 5 + 1e-12 * abs(exact)
