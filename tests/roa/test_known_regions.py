"""Each estimator on systems whose region of attraction is known exactly."""

import numpy as np
import pytest

from pendulab.errors import MissingExtraError
from pendulab.roa import level_in_box, najafi, simulation, verify

from .conftest import SLOW_RUNS


def _sos():
    pytest.importorskip("pydrake")
    from pendulab.roa.sos import sos

    return sos


def test_linear_plant_is_bounded_only_by_the_search_box(linear4):
    rho_box = level_in_box(linear4.S, linear4.plant.box)
    for est in (najafi(linear4, 20_000, seed=1), simulation(linear4, 300, seed=1)):
        assert est.rho == rho_box
        assert est.status == "verified"
    est = _sos()(linear4, form="saturation", n_verify=50)  # no limit: one region
    assert est.rho == rho_box and est.status == "verified" and est.info["regions"] == 1


def test_saturated_scalar_sampling_estimates_converge_from_above(saturated_scalar):
    loop, rho_true = saturated_scalar
    est = najafi(loop, 20_000, seed=2, runs=SLOW_RUNS)
    assert rho_true <= est.rho <= 1.001 * rho_true
    est = simulation(loop, 400, seed=2, runs=SLOW_RUNS)
    assert rho_true * (1 - 1e-9) <= est.rho <= 1.02 * rho_true
    # an upper bound this tight has part of its boundary outside |e| < 1: the check may
    # refute it, but only through states that really are outside the true region
    assert np.all(np.abs(est.verification.failures) >= 1.0)
    inside = verify(loop, 0.99 * rho_true, 40, runs=SLOW_RUNS, seed=0)
    outside = verify(loop, 1.05 * rho_true, 40, runs=SLOW_RUNS, seed=0)
    assert inside.passed and outside.n_converged < 40
    # in 1-D, V decreases exactly where the runs converge
    assert inside.n_decreasing == 40 and outside.n_decreasing == outside.n_converged


def test_saturation_aware_sos_is_inside_the_true_region(saturated_scalar):
    loop, rho_true = saturated_scalar
    est = _sos()(loop, form="saturation", runs=SLOW_RUNS, n_verify=60, seed=3)
    assert 0.95 * rho_true <= est.rho <= rho_true
    assert est.info["regions"] == 3 and est.status == "verified"


def test_degree_four_multipliers_do_not_shrink_the_level(saturated_scalar):
    loop, rho_true = saturated_scalar
    sos = _sos()
    low = sos(loop, multiplier_degree=2, n_verify=0)
    high = sos(loop, multiplier_degree=4, n_verify=0)
    assert low.status == high.status == "unverified"
    assert 0.99 * low.rho <= high.rho <= rho_true


def test_plain_sos_ignores_saturation_and_the_check_refutes_it(saturated_scalar):
    loop, rho_true = saturated_scalar
    est = _sos()(loop, form="plain", runs=SLOW_RUNS, n_verify=40)
    assert est.rho == level_in_box(loop.S, loop.plant.box) > rho_true
    assert est.status == "refuted" and est.verification.fraction < 0.5


@pytest.mark.parametrize("solver", ["clarabel", "csdp", "scs"])
def test_cubic_sos_is_inside_unless_refuted(cubic, solver):
    loop, rho_true = cubic
    est = _sos()(loop, solver=solver, form="plain", runs=SLOW_RUNS, n_verify=40, seed=4)
    assert est.rho > 0.9 * rho_true
    # an SDP solver may overshoot; the simulation check must then say so
    assert est.rho <= rho_true or est.status == "refuted"
    if solver != "scs":
        assert est.rho <= rho_true and est.status == "verified"


def test_cubic_sampling_estimates(cubic):
    loop, rho_true = cubic
    assert rho_true <= najafi(loop, 20_000, seed=5, runs=SLOW_RUNS).rho <= 1.001 * rho_true
    est = simulation(loop, 300, seed=5, runs=SLOW_RUNS)
    assert 0.999 * rho_true <= est.rho <= 1.02 * rho_true


def test_estimates_are_reproducible(saturated_scalar):
    loop, _ = saturated_scalar
    a, b = najafi(loop, 5_000, seed=9), najafi(loop, 5_000, seed=9)
    assert a.rho == b.rho and a.seed == b.seed == 9
    assert najafi(loop, 5_000, seed=10).rho != a.rho
    fresh = najafi(loop, 5_000)  # no seed: the drawn entropy is recorded and replays
    assert najafi(loop, 5_000, seed=fresh.seed).rho == fresh.rho


def test_sos_without_pydrake_names_the_extra(monkeypatch, saturated_scalar):
    import sys

    from pendulab.roa import estimate

    monkeypatch.setitem(sys.modules, "pydrake", None)
    with pytest.raises(MissingExtraError, match=r'pip install "pendulab\[sos\]"'):
        estimate(saturated_scalar[0], "sos")
