"""TVLQR (SPEC.md 4.3): exact RK4 Jacobians, Riccati recursion, tracking and LQR handover."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab.control import dlqr
from pendulab.control.tvlqr import (
    TVLQRController,
    rk4_jacobians,
    tvlqr_preset,
    tvlqr_with_lqr,
)
from pendulab.dynamics.angles import UPRIGHT
from pendulab.errors import DataFormatError, OptionError, ShapeError
from pendulab.params import load
from pendulab.sim import DEFAULT_EPS, simulate, step
from pendulab.trajopt import Trajectory

COMMUNITY = [("design_C.0_model_3.1_acrobot", "acrobot"),
             ("design_A.0_model_2.1_pendubot", "pendubot")]


def _community(shared_data, folder, robot):
    path = shared_data / "trajectories" / folder
    return load(path / "model_parameters.yml", robot=robot), \
        Trajectory.from_csv(path / "trajectory.csv")


@pytest.mark.parametrize("folder, robot", COMMUNITY)
def test_stabilises_community_trajectory_then_lqr_keeps_it_up(shared_data, folder, robot):
    params, traj = _community(shared_data, folder, robot)
    controller = tvlqr_with_lqr(params, traj)
    run = simulate(params, controller, traj.X[0], 10.0, traj.dt)
    n = traj.t.size
    assert np.max(np.abs(run.x[:n, :2] - traj.X[:, :2])) < 1e-3  # tracks the nominal
    assert controller.switch_time == pytest.approx(traj.t[-1])
    t_up = run.stays_from(DEFAULT_EPS)
    assert t_up is not None and t_up < 7.0
    assert np.all(np.abs(run.error()[-1]) < 1e-2)
    assert controller.primary.riccati_residual() < 1e-12


def test_rejects_perturbation_along_the_trajectory(shared_data):
    params, traj = _community(shared_data, *COMMUNITY[1])
    controller = tvlqr_with_lqr(params, traj)
    run = simulate(params, controller, traj.X[0] + [0.05, -0.05, 0.0, 0.0], 8.0, traj.dt)
    assert run.stays_from() is not None


def test_rk4_jacobians_match_finite_differences(rng):
    params = load("M2", robot="acrobot", variant=0, torque_limit=5.0)
    pv, dt, h = params.as_array(), 0.01, 1e-6
    X = rng.uniform(-2, 2, (3, 4))
    U = rng.uniform(-2, 2, (3, 2))
    A, B = rk4_jacobians(params, X, U, dt)
    for i in range(3):
        for j in range(6):
            d = np.eye(6)[j] * h
            plus = step("rk4", pv, X[i] + d[:4], U[i] + d[4:], dt)
            minus = step("rk4", pv, X[i] - d[:4], U[i] - d[4:], dt)
            exact = A[i, :, j] if j < 4 else B[i, :, j - 4]
            np.testing.assert_allclose(exact, (plus - minus) / (2 * h), rtol=1e-6, atol=1e-8)


def test_long_horizon_at_the_upright_converges_to_dlqr():
    """Along a constant nominal at x*, S_0 and K_0 approach the discrete ARE solution."""
    params = load("M1", robot="pendubot", variant=1, torque_limit=5.0)
    dt, n = 0.01, 3001
    t = dt * np.arange(n)
    w = tvlqr_preset("pendubot")
    tv = TVLQRController(params, t, np.tile(UPRIGHT, (n, 1)), np.zeros((n, 2)), **w)
    Kd, Sd = dlqr(tv.A[0], tv.B[0], tv.Q * dt, tv.R * dt)
    np.testing.assert_allclose(tv.S[0], Sd, rtol=1e-6)
    np.testing.assert_allclose(tv.K[0, 0], Kd[0], rtol=1e-6)
    assert tv.riccati_residual() < 1e-12


def test_control_law_clamping_and_wrapping():
    params = load("M1", robot="pendubot", variant=1, torque_limit=5.0)
    t = 0.01 * np.arange(11)
    X = np.column_stack([np.linspace(0, 1, 11), np.zeros((11, 3))])
    U = np.column_stack([np.linspace(0.1, 0.2, 11), np.zeros(11)])
    tv = TVLQRController(params, t, X, U[:-1])  # (N, 2) inputs: the last is repeated
    np.testing.assert_allclose(tv(0.03, X[3]), U[3], atol=1e-14)
    np.testing.assert_allclose(tv(5.0, X[-1]), U[-2], atol=1e-14)  # clamped to the end
    np.testing.assert_allclose(tv(-1.0, X[0]), U[0], atol=1e-14)
    x = X[4] + [0.02, 0.0, 0.0, 0.0]
    np.testing.assert_allclose(tv(0.04, x + [2 * np.pi, -2 * np.pi, 0, 0]), tv(0.04, x))
    np.testing.assert_allclose(tv(0.04, x), U[4] - tv.K[4] @ (x - X[4]))
    assert tv.K[4, 1] @ np.ones(4) == 0.0  # passive row
    big = X[4] + [3.0, 0.0, 0.0, 0.0]
    assert abs(tv(0.04, big)[0]) <= 5.0
    assert tv.cost_to_go(0.04, X[4]) == 0.0


def test_arrays_and_trajectory_agree_and_compiled_matches(shared_data):
    params, traj = _community(shared_data, *COMMUNITY[1])
    a = TVLQRController(params, traj, **tvlqr_preset("pendubot"))
    b = TVLQRController(params, traj.t, traj.X, traj.U, **tvlqr_preset("pendubot"))
    np.testing.assert_array_equal(a.K, b.K)
    fast = simulate(params, a, traj.X[0], 1.0, traj.dt)
    slow = simulate(params, a, traj.X[0], 1.0, traj.dt, compiled=False)
    assert fast.meta["compiled"] and not slow.meta["compiled"]
    np.testing.assert_allclose(fast.x, slow.x, atol=1e-12)


def test_a_cached_design_is_the_computed_one(shared_data, tmp_path, monkeypatch):
    params, traj = _community(shared_data, *COMMUNITY[1])
    w = tvlqr_preset("pendubot")
    plain = TVLQRController(params, traj, **w)
    first = TVLQRController(params, traj, cache=tmp_path, **w)  # computes and writes
    (saved,) = tmp_path.glob("*.npz")
    import pendulab.control.tvlqr as tv

    def no_linearising(*args):
        raise AssertionError("the cached design was computed again")

    monkeypatch.setattr(tv, "rk4_jacobians", no_linearising)
    again = TVLQRController(params, traj, cache=tmp_path, **w)  # reads
    for a in (first, again):
        for name in ("A", "B", "K", "S"):
            np.testing.assert_array_equal(getattr(a, name), getattr(plain, name), err_msg=name)
        np.testing.assert_array_equal(a.compiled().data, plain.compiled().data)
    monkeypatch.undo()
    TVLQRController(params, traj, cache=tmp_path, **(w | {"R": 2 * np.asarray(w["R"])}))
    assert len(list(tmp_path.glob("*.npz"))) == 2  # other weights: another design
    saved.write_bytes(b"not a zip")  # unreadable: computed again (and written again)
    broken = TVLQRController(params, traj, cache=tmp_path, **w)
    np.testing.assert_array_equal(broken.K, plain.K)
    with np.load(saved) as data:
        np.testing.assert_array_equal(data["K"], plain.K[:-1, [0]])


def test_bad_input():
    params = load("M1", robot="acrobot", variant=1, torque_limit=5.0)
    t = np.array([0.0, 0.01, 0.03, 0.04])
    with pytest.raises(DataFormatError, match="not uniform"):
        TVLQRController(params, t, np.zeros((4, 4)), np.zeros((4, 2)))
    t = 0.01 * np.arange(4)
    with pytest.raises(ShapeError, match="X must have shape"):
        TVLQRController(params, t, np.zeros((4, 3)), np.zeros((4, 2)))
    with pytest.raises(ShapeError, match="U must have shape"):
        TVLQRController(params, t, np.zeros((4, 4)), np.zeros((2, 2)))
    with pytest.raises(OptionError, match="cannot act"):
        TVLQRController(params, t, np.zeros((4, 4)), torque_limit=0.0)
    with pytest.raises(ShapeError, match="R must be"):
        TVLQRController(params, t, np.zeros((4, 4)), R=np.eye(2))


def test_track_replaces_what_is_tracked_not_the_design():
    from pendulab import params as P
    from pendulab.control import TVLQRController
    from pendulab.errors import OptionError

    plant = P.load("M1", robot="acrobot")
    t = np.arange(6) * 0.01
    X = np.tile([np.pi, 0.0, 0.0, 0.0], (6, 1))
    tv = TVLQRController(plant, t, X, np.zeros((6, 2)))
    K0, res = tv.K.copy(), tv.riccati_residual()
    tv.track(X, np.ones((6, 2)), np.ones((6, 2, 4)))
    np.testing.assert_array_equal(tv.K, K0)
    assert tv.riccati_residual() == res
    # the passive shoulder gets nothing; the elbow u = U - K e
    np.testing.assert_allclose(tv(0.0, [np.pi + 0.1, 0.0, 0.0, 0.0]), [0.0, 0.9])
    with pytest.raises(OptionError, match="track needs X"):
        tv.track(X[:3], np.ones((6, 2)), np.ones((6, 2, 4)))
