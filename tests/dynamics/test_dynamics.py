import numpy as np
import pytest

from pendulab import dynamics as dyn
from pendulab import params as P
from pendulab.dynamics import equations as eq
from pendulab.dynamics import kernels
from pendulab.errors import ShapeError

from . import sympy_model


def random_params(rng, robot="full"):
    """Random physically valid parameters around the shipped sets (with friction, Ir)."""
    base = P.load("M1" if rng.random() < 0.5 else "M2")
    scale = lambda: rng.uniform(0.7, 1.3)  # noqa: E731
    m1, m2, r1, r2 = base.m1 * scale(), base.m2 * scale(), base.r1 * scale(), base.r2 * scale()
    # physically consistent: inertia about the joint at least m r^2 (Steiner)
    I1 = max(base.I1 * scale(), 1.05 * m1 * r1 ** 2)
    I2 = max(base.I2 * scale(), 1.05 * m2 * r2 ** 2)
    return base.replace(m1=m1, m2=m2, r1=r1, r2=r2, I1=I1, I2=I2,
                        Ir=rng.uniform(0, 2e-4), b1=rng.uniform(-0.05, 0.1),
                        b2=rng.uniform(-0.05, 0.1), cf1=rng.uniform(0, 0.2),
                        cf2=rng.uniform(0, 0.2)).with_robot(robot, torque_limit=6.0)


def random_states(rng, n):
    return np.column_stack([rng.uniform(-np.pi, np.pi, (n, 2)), rng.uniform(-8, 8, (n, 2))])


@pytest.mark.parametrize("robot", ["full", "acrobot", "pendubot"])
def test_numpy_numba_sympy_agree(rng, robot):
    for _ in range(5):
        p = random_params(rng, robot)
        pv = p.as_array()
        X, U = random_states(rng, 20), rng.uniform(-6, 6, (20, 2))
        batch = dyn.state_derivative(p, X, U)
        compiled = kernels.xdot_array(pv, X, U, np.empty((20, 4)))
        np.testing.assert_allclose(compiled, batch, rtol=1e-12, atol=1e-10)
        for x, u, xd in zip(X, U, batch):
            ref = sympy_model.forward_dynamics(pv, x, u)
            np.testing.assert_allclose(xd[2:], ref, rtol=1e-10, atol=1e-10)
            np.testing.assert_allclose(dyn.mass_matrix(p, x), sympy_model.mass_matrix(pv, x),
                                       rtol=1e-12, atol=1e-14)
            assert dyn.energy(p, x) == pytest.approx(sympy_model.energy(pv, x), rel=1e-12,
                                                     abs=1e-12)


def test_mass_matrix_symmetric_positive_definite(rng):
    for _ in range(10):
        p = random_params(rng)
        M = dyn.mass_matrix(p, rng.uniform(-10, 10, (200, 2)))
        np.testing.assert_array_equal(M, np.swapaxes(M, -1, -2))
        assert np.all(np.linalg.eigvalsh(M) > 0)


def test_mass_matrix_matches_spec_formula():
    p = P.load("M1")
    q2 = 0.7
    M = dyn.mass_matrix(p, [0.3, q2])
    c2 = np.cos(q2)
    m11 = p.I1 + p.I2 + p.m2 * p.l1 ** 2 + 2 * p.m2 * p.l1 * p.r2 * c2 + p.gr ** 2 * p.Ir + p.Ir
    m12 = p.I2 + p.m2 * p.l1 * p.r2 * c2 - p.gr * p.Ir
    m22 = p.I2 + p.gr ** 2 * p.Ir
    np.testing.assert_allclose(M, [[m11, m12], [m12, m22]], rtol=1e-15)


def _central_difference(f, z, h):
    cols = []
    for i in range(z.size):
        dz = np.zeros_like(z)
        dz[i] = h * max(1.0, abs(z[i]))
        cols.append((f(z + dz) - f(z - dz)) / (2 * dz[i]))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("robot", ["full", "acrobot", "pendubot"])
def test_analytic_jacobians_match_finite_differences(rng, robot):
    for _ in range(20):
        p = random_params(rng, robot)
        x = random_states(rng, 1)[0]
        x[2:] = rng.choice([-1, 1], 2) * rng.uniform(0.2, 8, 2)  # keep away from the atan kink
        u = rng.uniform(-6, 6, 2)
        A, B = dyn.linearize(p, x, u)
        A_fd = _central_difference(lambda z, p=p, u=u: dyn.state_derivative(p, z, u), x, 1e-6)
        B_fd = _central_difference(lambda v, p=p, x=x: dyn.state_derivative(p, x, v), u, 1e-6)
        scale = max(1.0, np.abs(A_fd).max())
        assert np.abs(A - A_fd).max() / scale < 1e-6
        assert np.abs(B - B_fd).max() / max(1.0, np.abs(B_fd).max()) < 1e-6
        Ak, Bk = kernels.jacobian_array(p.as_array(), x, u)
        np.testing.assert_allclose(Ak, A, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(Bk, B, rtol=1e-13, atol=1e-13)


def test_linearize_batch_shapes_and_passive_columns():
    p = P.load("M2", robot="acrobot")
    A, B = dyn.linearize(p, np.zeros((3, 5, 4)), np.zeros((3, 5, 2)))
    assert A.shape == (3, 5, 4, 4) and B.shape == (3, 5, 4, 2)
    assert np.all(B[..., 0] == 0.0) and np.all(B[..., 2:, 1] != 0.0)


def test_inverse_dynamics_inverts_forward_dynamics(rng):
    p = random_params(rng)
    X, U = random_states(rng, 100), rng.uniform(-6, 6, (100, 2))
    ddq = dyn.forward_dynamics(p, X, U)
    np.testing.assert_allclose(dyn.inverse_dynamics(p, X, ddq), U, rtol=1e-9, atol=1e-9)


def test_regressor_times_composed_parameters_is_inverse_dynamics(rng):
    for _ in range(5):
        p = random_params(rng)
        X, ddq = random_states(rng, 50), rng.uniform(-30, 30, (50, 2))
        Y = dyn.regressor(p, X, ddq)
        assert Y.shape == (50, 2, 10)
        np.testing.assert_allclose(Y @ dyn.composed_parameters(p),
                                   dyn.inverse_dynamics(p, X, ddq), rtol=1e-10, atol=1e-10)


def test_energy_components_and_goal():
    p = P.load("M2")
    up = np.array([np.pi, 0, 0, 0])
    assert dyn.energy(p, up) == pytest.approx(p.goal_energy, rel=1e-14)
    assert dyn.potential_energy(p, np.zeros(4)) == pytest.approx(-p.goal_energy)
    x = np.array([0.3, -0.4, 1.2, -2.0])
    M = dyn.mass_matrix(p, x)
    assert dyn.kinetic_energy(p, x) == pytest.approx(0.5 * x[2:] @ M @ x[2:], rel=1e-14)


def test_forward_kinematics():
    p = P.load("M1")
    pts = dyn.forward_kinematics(p, [[np.pi, 0.0], [np.pi / 2, -np.pi / 2]])
    np.testing.assert_allclose(pts[0], [[0, 0.3], [0, 0.5]], atol=1e-12)
    np.testing.assert_allclose(pts[1], [[0.3, 0], [0.3, -0.2]], atol=1e-12)


def test_friction_and_gravity_terms_follow_spec():
    p = P.load("M1")
    np.testing.assert_allclose(dyn.friction_torque(p, [1.0, -2.0]),
                               [p.b1 + p.cf1 * np.arctan(100), -2 * p.b2 - p.cf2 * np.arctan(200)])
    q = np.array([0.4, 0.9])
    s1, s12 = np.sin(q[0]), np.sin(q.sum())
    np.testing.assert_allclose(dyn.gravity_vector(p, q),
                               [-p.m1 * p.g * p.r1 * s1 - p.m2 * p.g * (p.l1 * s1 + p.r2 * s12),
                                -p.m2 * p.g * p.r2 * s12])
    C = dyn.coriolis_matrix(p, [0.1, 0.5, 1.0, 2.0])
    np.testing.assert_allclose(C @ [1.0, 2.0], dyn.coriolis_vector(p, [0.1, 0.5, 1.0, 2.0]))


@pytest.mark.parametrize("bad", [np.zeros(3), np.zeros((2, 5)), 1.0])
def test_wrong_shapes_are_rejected(bad):
    with pytest.raises(ShapeError, match="x must have shape"):
        dyn.forward_dynamics(P.load("M1"), bad, np.zeros(2))


@pytest.mark.parametrize("function", [dyn.gravity_vector, dyn.potential_energy,
                                      dyn.forward_kinematics, dyn.mass_matrix])
@pytest.mark.parametrize("bad", [np.zeros(3), 1.0])
def test_angle_functions_reject_wrong_shapes(function, bad):
    with pytest.raises(ShapeError, match="must have shape \\(\\.\\.\\., 2\\) or"):
        function(P.load("M1"), bad)


def test_bad_parameter_vector_rejected():
    with pytest.raises(ShapeError, match="parameter vector"):
        dyn.energy(np.zeros(5), np.zeros(4))


def test_scalar_equations_accept_floats():
    pv = P.load("M1").as_array()
    a = eq.acceleration(pv, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
    np.testing.assert_allclose(a, dyn.forward_dynamics(pv, [0.1, 0.2, 0.3, 0.4], [0.5, 0.6]))
