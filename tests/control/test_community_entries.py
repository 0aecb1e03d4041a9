"""The community's iLQR-Riccati and iLQR-MPC entries as presets: their feed-forward law,
the piecewise-cubic fit their MPC starts from, closed-loop swing-ups on the ideal model."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab import params as P
from pendulab.control.community import community_resample, community_trajectory, piecewise_fit
from pendulab.control.registry import controller_record, make_controller
from pendulab.dynamics.angles import UPRIGHT, state_error
from pendulab.errors import OptionError
from pendulab.sim import simulate
from pendulab.trajopt import Trajectory

ROBOTS = ("acrobot", "pendubot")
ENTRIES = ("ilqr-riccati-community", "ilqr-mpc-community")


def test_piecewise_fit_reproduces_piecewise_cubics_and_stays_near_their_trajectory():
    t = np.linspace(0.0, 2.0, 401)
    edges = np.linspace(0.0, 2.0, 5)
    piece = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, 3)
    local = t - edges[piece]
    X = np.stack([(piece + 1) * local ** 3 - local, local ** 2, np.cos(piece) * local,
                  piece * 1.0], axis=1)
    U = np.stack([np.zeros_like(t), 2.0 - local ** 3], axis=1)
    fit = piecewise_fit(Trajectory(t, X, U), pieces=4, degree=3)
    np.testing.assert_allclose(fit.X, X, atol=1e-9)
    np.testing.assert_allclose(fit.U, U, atol=1e-9)
    assert np.all(fit.U[:, 0] == 0.0)  # the passive input stays exactly zero
    theirs = community_trajectory("design_C.1_model_1.1_acrobot").trajectory
    fitted = piecewise_fit(theirs, 40, 3)
    assert np.abs(fitted.X[:, :2] - theirs.X[:, :2]).max() < 0.05
    assert fitted.K is None
    with pytest.raises(OptionError, match="cannot fit 40 pieces of degree 3 to 10 samples"):
        piecewise_fit(Trajectory(t[:10], X[:10], U[:10]), 40, 3)


def test_community_resample_evaluates_their_fit_at_their_times():
    """Cubics over runs of samples, evaluated at ``int(t_end / dt)`` evenly spread times,
    returned at the MPC's step."""
    t = np.linspace(0.0, 1.999, 2000)
    parts = np.array_split(np.arange(t.size), 4)
    first = np.array([t[p[0]] for p in parts])
    last = np.array([t[p[-1]] for p in parts])

    def cubic(times):
        piece = np.clip(np.searchsorted(last, times, side="left"), 0, 3)
        local = times - first[piece]
        return np.stack([(piece + 1) * local ** 3 - local, local ** 2, np.cos(piece) * local,
                         piece + 0.5 * local], axis=1)

    X = cubic(t)
    U = np.stack([np.zeros_like(t), 2.0 - t ** 3], axis=1)
    ref = community_resample(Trajectory(t, X, U), 0.002, pieces=4, degree=3)
    n = int(1.999 / 0.002)
    assert n == 999 and ref.X.shape == (n, 4)
    np.testing.assert_allclose(ref.t, 0.002 * np.arange(n), rtol=0, atol=1e-15)
    times = np.linspace(0.0, 1.999, n)  # their samples: a step of 1.999 / 998, not 0.002
    np.testing.assert_allclose(ref.X, cubic(times), atol=1e-9)
    np.testing.assert_allclose(ref.U[:, 1], 2.0 - times ** 3, atol=1e-9)
    assert np.all(ref.U[:, 0] == 0.0)


@pytest.mark.parametrize("robot,first", [("acrobot", -1.073567288862611),
                                         ("pendubot", -0.3331281392342382)])
def test_mpc_entry_gives_their_first_torque(robot, first):
    """Their published run's first control (real_ai_gym_leaderboard,
    data/<robot>/simulation_v2/ilqr_ilqrmpc_lqr/sim_swingup.csv, row 0), from rest."""
    plant = P.load("design_C.1/model_1.1", robot=robot, torque_limit=6.0)
    ctrl = make_controller("ilqr-mpc-community", plant)
    ctrl.reset()
    u = ctrl(0.0, np.zeros(4))
    active = 1 if robot == "acrobot" else 0
    assert u[active] == pytest.approx(first, abs=1e-8) and u[1 - active] == 0.0
    mpc = ctrl.primary
    assert mpc.options.solver == "community" and mpc.last_iterations >= 1


def test_riccati_entry_adds_the_feed_forward_k():
    """``u = u_d + k + K (x - x_d)``: on the nominal state the output is ``u_d + k``."""
    plant = P.load("design_C.1/model_1.1", robot="acrobot", torque_limit=6.0)
    theirs = community_trajectory("design_C.1_model_1.1_acrobot").trajectory
    k = np.zeros_like(theirs.U)
    k[:, 1] = 0.3
    traj = Trajectory(theirs.t, theirs.X, theirs.U, K=theirs.K, k=k)
    with_k = make_controller("ilqr-riccati-community", plant, trajectory=traj)
    without = make_controller("ilqr-riccati-community", plant,
                              trajectory=Trajectory(theirs.t, theirs.X, theirs.U, K=theirs.K))
    i = 1500
    dx = np.array([0.01, -0.02, 0.1, 0.05])
    for ctrl in (with_k, without):
        ctrl.reset()
    u_k, u_0 = with_k(theirs.t[i], theirs.X[i] + dx), without(theirs.t[i], theirs.X[i] + dx)
    np.testing.assert_allclose(u_k - u_0, [0.0, 0.3], atol=1e-12)
    expected = theirs.U[i] + theirs.K[i] @ dx
    np.testing.assert_allclose(u_0, np.clip(expected, -6, 6) * plant.selection, atol=1e-9)


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("name", ENTRIES)
def test_entries_swing_up_and_hand_over_on_the_ideal_model(name, robot):
    record = controller_record(name)
    plant = P.load("design_C.1/model_1.1", robot=robot, torque_limit=6.0)
    ctrl = record.build(plant)
    res = simulate(plant, ctrl, np.zeros(4), record.timing.t_final, record.timing.dt)
    assert ctrl.switch_time is not None and 3.0 < ctrl.switch_time < 6.0
    assert np.all(np.abs(state_error(res.final_state, UPRIGHT)) < 1e-3)
    assert np.max(np.abs(res.u)) <= 6.0 and np.all(res.u[:, 0 if robot == "acrobot" else 1] == 0)


def test_entry_options_are_checked():
    plant = P.load("design_C.1/model_1.1", robot="pendubot", torque_limit=6.0)
    with pytest.raises(OptionError, match="takes no option 'horizon'.*fit_pieces"):
        make_controller("ilqr-mpc-community", plant, horizon=50)
    with pytest.raises(OptionError, match="does not fit the model M1"):
        make_controller("ilqr-riccati-community", P.load("M1", robot="pendubot"))
