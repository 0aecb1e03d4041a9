import numba
import numpy as np
import pytest

from pendulab import params as P
from pendulab.dynamics import energy
from pendulab.dynamics import integrators as I
from pendulab.dynamics.kernels import energy_nb


@numba.njit
def _run(method, pv, x0, u, dt, n, every, energies):
    x = (x0[0], x0[1], x0[2], x0[3])
    for k in range(n):
        x = I.step_by_id(method, pv, x, (u[0], u[1]), dt)
        if every > 0 and (k + 1) % every == 0:
            energies[(k + 1) // every - 1] = energy_nb(pv, x)
    return np.array(x)


def integrate(method, p, x0, t_final, dt, u=(0.0, 0.0), every=0):
    n = int(round(t_final / dt))
    energies = np.zeros(n // every if every else 0)
    pv = p.as_array()
    x = _run(I.method_id(method), pv, np.asarray(x0, float), np.asarray(u, float), dt, n, every,
             energies)
    return x, energies


LARGE_SWING = np.array([np.pi / 2, 0.8, 0.0, 0.0])


def test_rk4_energy_drift_over_10s():
    """Released at 86 deg: relative energy drift below 1e-8 at dt = 1 ms over 10 s."""
    p = P.load("M1").ideal()
    x0 = np.array([1.5, 0.0, 0.0, 0.0])
    E0 = energy(p, x0)
    x, E = integrate("rk4", p, x0, 10.0, 1e-3, every=10)
    drift = np.max(np.abs(E - E0)) / abs(E0)
    assert drift < 1e-8, drift


@pytest.mark.parametrize("x0", [[2.5, 0.0, 0.0, 0.0], [-2.0, 1.5, 0.0, 0.0]])
def test_rk4_energy_drift_of_chaotic_swings_scales_with_dt4(x0):
    """High-energy (chaotic) swings drift more (about 1e-7 at 1 ms); halving dt gains ~2^4."""
    p = P.load("M1").ideal()
    E0 = energy(p, np.array(x0))
    drifts = [np.max(np.abs(integrate("rk4", p, x0, 10.0, dt, every=int(0.01 / dt))[1] - E0))
              / abs(E0) for dt in (1e-3, 5e-4)]
    assert drifts[0] < 3e-7
    assert drifts[0] / drifts[1] > 10.0


def test_midpoint_energy_error_stays_bounded_over_1000s():
    p = P.load("M1").ideal()
    E0 = energy(p, LARGE_SWING)
    _, E = integrate("midpoint", p, LARGE_SWING, 1000.0, 5e-3, every=200)
    err = np.abs(E - E0) / p.goal_energy
    # bounded oscillating error (symplectic): no secular growth between first and last 100 s
    assert err.max() < 5e-3
    assert err[-100:].max() < 2.0 * err[:100].max() + 1e-6
    # RK4 at the same step drifts away secularly
    _, E_rk4 = integrate("rk4", p, LARGE_SWING, 1000.0, 5e-3, every=200)
    assert np.abs(E_rk4[-1] - E0) / p.goal_energy > 10 * err[-100:].mean()


@pytest.mark.parametrize("method", I.INTEGRATORS)
def test_convergence_order(method):
    p = P.load("M2").replace(cf1=0.0, cf2=0.0)  # smooth: viscous friction and rotor inertia
    x0, u, T = np.array([1.0, -0.5, 0.5, 1.0]), (0.3, -0.2), 0.5
    ref, _ = integrate("rk4", p, x0, T, 1e-5, u)
    dts = np.array([0.02, 0.01, 0.005]) if method != "euler" else np.array([2e-3, 1e-3, 5e-4])
    errs = np.array([np.linalg.norm(integrate(method, p, x0, T, dt, u)[0] - ref) for dt in dts])
    orders = np.log2(errs[:-1] / errs[1:])
    assert np.all(np.abs(orders - I.ORDER[method]) < 0.3), (errs, orders)


def test_numpy_batched_steps_match_compiled():
    p = P.load("M1")
    pv = p.as_array()
    rng = np.random.default_rng(0)
    X = rng.uniform(-2, 2, (50, 4))
    U = rng.uniform(-3, 3, (50, 2))
    for name, fn in (("euler", I.euler), ("rk4", I.rk4)):
        batched = np.stack(fn(pv, tuple(X.T), tuple(U.T), 0.01), axis=-1)
        single = np.array([I.step(name, pv, x, u, 0.01) for x, u in zip(X, U)])
        np.testing.assert_allclose(batched, single, rtol=1e-13, atol=1e-13)


def test_unknown_integrator():
    from pendulab.errors import OptionError

    with pytest.raises(OptionError, match="unknown integrator 'rk5'"):
        I.method_id("rk5")
