import numpy as np
import pytest

from pendulab.control.lqr import LQRController
from pendulab.dynamics import linearize, state_derivative
from pendulab.dynamics.angles import UPRIGHT
from pendulab.errors import OptionError
from pendulab.params import load
from pendulab.roa import Plant, lqr_closed_loop, stable_step
from pendulab.sim import simulate


@pytest.fixture(scope="module")
def m2_pendubot():
    params = load("M2.1", robot="pendubot")
    return params, lqr_closed_loop(params), LQRController(params, Q=np.ones(4), R=1.0)


def test_batched_runs_equal_simulate(m2_pendubot, rng):
    params, loop, ctrl = m2_pendubot
    E0 = rng.normal(size=(5, 4)) * [0.3, 0.3, 1.0, 1.0]
    E0[0, 0] += 2 * np.pi  # a whole turn away is the same goal
    E, alive = loop.simulate(E0, 1.0, 0.01)
    assert alive.all()
    for e0, e in zip(E0, E):
        run = simulate(params, ctrl, UPRIGHT + e0, 1.0, 0.01)
        np.testing.assert_allclose(run.x[-1] - UPRIGHT, e, rtol=0, atol=1e-12)
    # the generic numpy integration (any plant) agrees with the compiled pendulum loop
    E_np, _ = Plant.run_feedback(loop.plant, E0, loop.K, loop.u_max, 100, 0.01)
    np.testing.assert_allclose(E_np, E, atol=1e-9)


def test_field_is_the_saturated_lqr_vector_field(m2_pendubot, rng):
    params, loop, ctrl = m2_pendubot
    E = rng.normal(size=(50, 4)) * [0.5, 0.5, 2.0, 2.0]
    u = np.array([ctrl(0.0, UPRIGHT + e) for e in E])
    assert np.max(np.abs(u[:, 0])) == pytest.approx(params.tl1)  # some saturate
    np.testing.assert_allclose(loop.field(E), state_derivative(params, UPRIGHT + E, u),
                               atol=1e-12)
    np.testing.assert_allclose(loop.Vdot(E), 2 * np.einsum("ni,ij,nj->n", E, loop.S,
                                                           loop.field(E)))
    A, B = linearize(params, UPRIGHT, np.zeros(2))
    np.testing.assert_allclose(loop.linearization(), A - B @ ctrl.K, rtol=1e-6, atol=1e-5)


def test_runs_judge_convergence_and_divergence(m2_pendubot):
    _, loop, _ = m2_pendubot
    ok = loop.converges(np.array([[0.01, -0.01, 0.0, 0.0], [1.2, -1.0, 6.0, -6.0]]), 5.0, 0.01)
    assert ok.tolist() == [True, False]
    cubic = Plant(lambda e, u: (e[0] ** 3 + u[0],), 1, 1)
    _, alive = cubic.run_feedback(np.array([[0.5], [3.0]]), np.array([[1.0]]),
                                  np.array([np.inf]), 1000, 0.01)
    assert alive.tolist() == [True, False]  # finite-time blow-up is caught


def test_integration_step_respects_rk4_stability():
    assert stable_step(141.0) == 0.01
    assert stable_step(811.0) == 0.001
    with pytest.raises(OptionError, match="stability limit"):
        stable_step(811.0, 0.01)
    stiff = lqr_closed_loop(load("M1", robot="acrobot"))  # Coulomb slope 100 cf: stiff
    assert stiff.fastest_rate() > 500


def test_design_model_must_match_the_plant():
    with pytest.raises(OptionError, match="design model"):
        lqr_closed_loop(load("M1.1", robot="acrobot"), design=load("M1.1", robot="pendubot"))
    loop = lqr_closed_loop(load("M1", robot="acrobot"), design=load("M1.1", robot="acrobot"))
    np.testing.assert_allclose(loop.K, LQRController(load("M1.1", robot="acrobot"),
                                                     Q=np.ones(4), R=1.0).K[[1]])
