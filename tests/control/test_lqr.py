import numpy as np
import pytest

from pendulab import params as P
from pendulab.control import LQRController, dlqr, lqr, riccati_residual
from pendulab.errors import OptionError, ShapeError


def test_scalar_lqr_matches_analytic_solution():
    # dx = u: S = sqrt(Q R), K = S / R
    K, S = lqr([[0.0]], [[1.0]], [[4.0]], [[9.0]])
    assert S[0, 0] == pytest.approx(6.0) and K[0, 0] == pytest.approx(6.0 / 9.0)


def test_discrete_lqr_satisfies_its_riccati_equation():
    A = np.array([[1.0, 0.01], [0.0, 1.0]])
    B = np.array([[0.0], [0.01]])
    Q, R = np.diag([1.0, 0.1]), np.array([[0.01]])
    K, S = dlqr(A, B, Q, R)
    res = A.T @ S @ A - S - A.T @ S @ B @ np.linalg.solve(R + B.T @ S @ B, B.T @ S @ A) + Q
    assert np.abs(res).max() < 1e-9 * np.abs(S).max()


@pytest.mark.parametrize("robot", ["acrobot", "pendubot", "full"])
@pytest.mark.parametrize("name", ["M1", "M2", "design_C.1/model_1.1"])
def test_upright_lqr_riccati_residual_and_stability(robot, name):
    p = P.load(name, robot=robot)
    c = LQRController(p, Q=[10, 10, 1, 1], R=np.eye(len(p.active_joints)) * 0.5)
    act = list(p.active_joints)
    assert riccati_residual(c.A, c.B[:, act], c.Q, c.R, c.S) < 1e-8
    assert np.all(np.linalg.eigvalsh(c.S) > 0)
    assert np.all(np.linalg.eigvals(c.A - c.B @ c.K).real < 0)
    passive = [j for j in range(2) if j not in act]
    assert np.all(c.K[passive] == 0)


def test_controller_wraps_angles_and_saturates():
    p = P.load("M2", robot="pendubot")
    c = LQRController(p)
    x = np.array([np.pi + 0.01, 0.02, 0.0, 0.0])
    np.testing.assert_allclose(c(0.0, x), c(0.0, x + [2 * np.pi, -4 * np.pi, 0, 0]))
    assert c.cost_to_go(x) == pytest.approx(c.cost_to_go(x - [2 * np.pi, 0, 0, 0]))
    u = c(0.0, [np.pi + 1.0, 1.0, 5.0, 5.0])
    assert abs(u[0]) == pytest.approx(6.0) and u[1] == 0.0


def test_compiled_policy_matches_python(rng):
    p = P.load("M1", robot="acrobot")
    c = LQRController(p, torque_limit=3.0)
    pol = c.compiled()
    for x in rng.uniform(-4, 4, (100, 4)):
        np.testing.assert_allclose(pol.fn(0.0, tuple(x), pol.data), c(0.0, x), rtol=1e-12,
                                   atol=1e-12)


def test_bad_weights():
    p = P.load("M1", robot="acrobot")
    with pytest.raises(ShapeError, match="R must be"):
        LQRController(p, R=np.eye(2))
    with pytest.raises(OptionError, match="R must be symmetric positive definite"):
        LQRController(p, R=-1.0)
    with pytest.raises(ShapeError, match="Q must be"):
        LQRController(p, Q=[1, 1, 1])


def test_scalar_R_weights_every_active_input():
    p = P.load("M1", robot="full")
    a, b = LQRController(p, R=0.5), LQRController(p, R=np.eye(2) * 0.5)
    np.testing.assert_allclose(a.K, b.K)


def test_commissioning_controllers():
    from pendulab.control.registry import make_controller

    p = P.load("M1", robot="full")
    x = np.array([0.1, 0.2, 1.0, -2.0])
    np.testing.assert_allclose(make_controller("damping", p, kd=0.5)(0.0, x), [-0.5, 1.0])
    pd = make_controller("pd", p, goal=[1.0, 0, 0, 0], kp=5.0, kd=0.5)
    np.testing.assert_allclose(pd(0.0, x), [4.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("Q,R,names,error,message", [
    ([1, 1, 1], 1.0, ("Qf", "R"), ShapeError, r"^Qf must be \(4, 4\) or \(4,\)"),
    (-np.eye(4), 1.0, ("Qf", "R"), OptionError, "^Qf must be symmetric positive semi"),
    ("abc", 1.0, ("Q", "R"), OptionError, "^Q must be a number or an array of numbers, got 'abc'"),
    ([1, 1, np.nan, 1], 1.0, ("Q", "R"), OptionError, r"^Q must be finite, got \[1.0, 1.0, nan"),
    ([1, 1, 1, 1], [[1, "x"]], ("Q", "R"), OptionError, "^R must be a number"),
])
def test_bad_weights_are_named_in_the_error(Q, R, names, error, message):
    from pendulab.control.lqr import check_weights

    with pytest.raises(error, match=message):
        check_weights(Q, R, 4, 1, names)
