"""Exact RK4 step derivatives and energy gradient against finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab.dynamics import energy
from pendulab.dynamics import equations as eq
from pendulab.dynamics.integrators import step
from pendulab.params import load
from pendulab.trajopt.derivatives import energy_gradient, rk4_jacobian_np


@pytest.fixture(params=["acrobot", "pendubot", "full"])
def pv(request):
    # the full identified model: rotor inertia and Coulomb friction included
    return load("M1", robot=request.param).as_array()


def _fd_jacobian(pv, x, u, dt, h=1e-6):
    z = np.concatenate([x, u])
    J = np.empty((4, 6))
    for c in range(6):
        dz = np.zeros(6)
        dz[c] = h
        hi = step("rk4", pv, (z + dz)[:4], (z + dz)[4:], dt)
        lo = step("rk4", pv, (z - dz)[:4], (z - dz)[4:], dt)
        J[:, c] = (hi - lo) / (2 * h)
    return J


def test_rk4_jacobian_matches_finite_differences(pv, rng):
    for _ in range(5):
        x = rng.normal(size=4) * [2.0, 2.0, 3.0, 3.0]
        u = rng.normal(size=2)
        xn, F = rk4_jacobian_np(pv, x, u, 0.01)
        np.testing.assert_allclose(xn, step("rk4", pv, x, u, 0.01), rtol=0, atol=1e-14)
        np.testing.assert_allclose(F, _fd_jacobian(pv, x, u, 0.01), rtol=1e-6, atol=1e-8)


def _chain_rule(pv, x, u, dt):
    """The RK4 step's Jacobian by the chain rule with 4 x 6 matrix products (numpy)."""
    E = np.eye(4, 6)
    F_sum, dk, k = np.zeros((4, 6)), np.zeros((4, 6)), np.zeros(4)
    for a, w in ((0.0, 1.0), (0.5 * dt, 2.0), (0.5 * dt, 2.0), (dt, 1.0)):
        y, dy = x + a * k, E + a * dk
        j = np.reshape(eq.jacobian(pv, *y, *u), (2, 6))
        k = np.array([y[2], y[3], *eq.acceleration(pv, *y, *u)])
        dk = np.vstack([dy[2:], j[:, :4] @ dy + np.hstack([np.zeros((2, 4)), j[:, 4:]])])
        F_sum += w * dk
    return E + dt / 6.0 * F_sum


def test_rk4_jacobian_matches_the_chain_rule_in_matrices(pv, rng):
    # the compiled stage loop and column-by-column chain rule against plain matrix products
    for dt in (0.001, 0.01, 0.05):
        for _ in range(20):
            x = rng.normal(size=4) * [3.0, 3.0, 8.0, 8.0]
            u = rng.normal(size=2) * 3.0
            _, F = rk4_jacobian_np(pv, x, u, dt)
            np.testing.assert_allclose(F, _chain_rule(pv, x, u, dt), rtol=1e-12, atol=1e-12)


def test_energy_gradient_matches_finite_differences(pv, rng):
    for _ in range(5):
        x = rng.normal(size=4) * 2.0
        grad = np.array(energy_gradient(pv, *x))
        fd = np.array([(energy(pv, x + h) - energy(pv, x - h)) / 2e-6
                       for h in 1e-6 * np.eye(4)])
        np.testing.assert_allclose(grad, fd, rtol=1e-6, atol=1e-8)
