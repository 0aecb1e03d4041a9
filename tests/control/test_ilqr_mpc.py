"""iLQR-MPC: exact tracking without model error, swing-up and balance, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab.control import ilqr_mpc
from pendulab.control.ilqr_mpc import ILQRMPCController, free_mpc, mpc_preset, stabilizing_mpc
from pendulab.dynamics.angles import UPRIGHT, state_error
from pendulab.errors import OptionError, ParameterError, ShapeError
from pendulab.sim import simulate
from pendulab.trajopt import ILQROptions, ilqr, paper_problem
from tests.trajopt.conftest import solved

EPS = np.array([0.1, 0.1, 0.5, 0.5])
PROBLEMS = [("acrobot", "M1"), ("acrobot", "M2"), ("pendubot", "M1"), ("pendubot", "M2")]


def test_zero_model_error_reproduces_the_nominal():
    # nominal on the MPC's own grid: the nominal is the MPC's optimum at every step
    problem = paper_problem("acrobot", "M1", N=1200, dt=0.005)
    traj = ilqr(problem, options=ILQROptions(max_iter=60))
    ctrl = stabilizing_mpc(problem.params, traj)
    res = simulate(problem.params, ctrl, traj.X[0], traj.duration, 0.005)
    # exact while the window lies inside the nominal; then it tracks the goal instead
    inside = traj.t <= traj.t[-1] - ctrl.N * ctrl.dt
    assert np.max(np.abs(res.x - traj.X)[inside]) < 1e-9
    assert np.max(np.abs(res.u - traj.U)[inside]) < 1e-9


@pytest.mark.parametrize("robot,model", PROBLEMS)
def test_stabilizing_mpc_swings_up_and_balances(robot, model):
    problem, traj = solved(robot, model)
    ctrl = stabilizing_mpc(problem.params, traj)
    # the MPC runs at its own step (5 ms), as in the paper
    res = simulate(problem.params, ctrl, traj.X[0], 9.0, 0.001, control_dt=ctrl.dt)
    inside = res.inside(EPS)
    assert inside[-1500:].all(), res.final_state
    assert np.all(np.abs(res.u[:, problem.params.active_joints[0]]) <= 5.0 + 1e-12)


@pytest.mark.parametrize("robot,model", PROBLEMS)
def test_free_mpc_swings_up_and_balances(robot, model):
    params = paper_problem(robot, model).params
    ctrl = free_mpc(params)
    assert ctrl.N == 200 and ctrl.options.max_iter == 2
    res = simulate(params, ctrl, np.zeros(4), 10.0, 0.001, control_dt=ctrl.dt)
    assert res.inside(EPS)[-2000:].all(), res.final_state


def test_free_mpc_warm_starts_from_its_online_initial_guess():
    params = paper_problem("pendubot", "M1").params
    ctrl = free_mpc(params)
    guess = ctrl.initial_guess
    assert guess.n == 1001 and guess.dt == pytest.approx(ctrl.dt)
    assert np.all(np.abs(state_error(guess.X[-1], UPRIGHT)[:2]) < 0.3)  # near the top
    sel = params.selection
    np.testing.assert_array_equal(ctrl._U[:ctrl.N], guess.U[:ctrl.N] * sel)
    # receding: after m steps the inputs entering the horizon are the guess's, then 0
    header, Xg, Ug = ctrl._guess
    U = ctrl._U.copy()
    Xw, Uw = np.zeros((ctrl.N + 1, 4)), np.zeros((ctrl.N + 1, 2))
    for m, t in ((3, 3 * ctrl.dt), (900, 900 * ctrl.dt)):
        ilqr_mpc._window(t, ctrl.dt, ctrl.goal, header, Xg, Ug, Xw, Uw)
        shifted = U.copy()
        ilqr_mpc._shift(shifted, Uw, m)
        n_left = max(ctrl.N - m, 0)
        np.testing.assert_array_equal(shifted[:n_left], U[m:ctrl.N])
        expected = np.vstack([guess.U[m:m + ctrl.N] * sel, np.zeros((ctrl.N, 2))])[:ctrl.N]
        np.testing.assert_array_equal(shifted[n_left:ctrl.N], expected[n_left:])
    cold = free_mpc(params, initial_guess=None)
    assert cold.initial_guess is None and not cold._U.any()


@pytest.mark.parametrize("free", [False, True])
def test_compiled_loop_equals_the_python_loop(free):
    # noise, delay and a slow torque response: the compiled closed loop (the default) and the
    # Python one compute the same run bit for bit, and leave the controller in the same state
    problem, traj = solved("pendubot", "M1")
    params = problem.params
    effects = dict(meas_noise=np.array([0.01, 0.01, 0.2, 0.2]), delay=0.01,
                   torque_response=0.8, torque_noise=np.array([0.05, 0.05]))
    runs, states = [], []
    for compiled in (True, False):
        ctrl = free_mpc(params, N=60, initial_guess={"N": 300, "max_iter": 20}) if free else \
            stabilizing_mpc(params, traj, N=40)
        res = simulate(params, ctrl, traj.X[0], 1.5, 0.001, control_dt=ctrl.dt, seed=7,
                       compiled=compiled, **effects)
        assert res.meta["compiled"] is compiled
        runs.append(res)
        states.append((ctrl.prediction, ctrl.last_iterations, ctrl.last_status))
    np.testing.assert_array_equal(runs[0].x, runs[1].x)
    np.testing.assert_array_equal(runs[0].u, runs[1].u)
    np.testing.assert_array_equal(states[0][0], states[1][0])
    assert states[0][1:] == states[1][1:] and states[0][1] > 0
    assert np.ptp(runs[0].u) > 0.1  # the run did something


@pytest.mark.parametrize("free", [False, True])
def test_buffer_views_tile_the_buffer_exactly(free):
    # _buffer_size and _views describe one layout: the views follow each other without gap
    # or overlap from the header to the end of the buffer
    problem, traj = solved("acrobot", "M1")
    ctrl = free_mpc(problem.params, N=30, initial_guess={"N": 50, "max_iter": 2}) if free \
        else stabilizing_mpc(problem.params, traj, N=30)
    data = ctrl._data
    base = data.__array_interface__["data"][0]
    offset = ilqr_mpc._HEAD
    for view in ilqr_mpc._views(data):
        assert view.base is data or view.base.base is data
        assert (view.__array_interface__["data"][0] - base) // data.itemsize == offset
        offset += view.size
    assert offset == data.size


def test_reset_makes_runs_repeatable():
    params = paper_problem("acrobot", "M1").params
    ctrl = free_mpc(params, N=50)
    x = np.array([0.1, -0.2, 0.3, 0.0])
    first = [ctrl(0.001 * i, x) for i in range(12)]
    ctrl.reset()
    second = [ctrl(0.001 * i, x) for i in range(12)]
    np.testing.assert_array_equal(first, second)
    assert ctrl.prediction.shape == (51, 4)
    assert ctrl.last_status in ("converged", "max_iter", "regularisation_limit")


def test_presets_match_the_paper():
    p = mpc_preset("acrobot")
    assert (p["N"], p["dt"], p["max_iter"]) == (100, 0.005, 10)
    assert p["final_phase"]["Qf"] == [10.0, 10.0, 1.0, 1.0]
    f = mpc_preset("pendubot", free=True)
    assert (f["N"], f["max_iter"], f["mu_min"]) == (200, 2, 1e-4)


def test_bad_input():
    problem, traj = solved("acrobot", "M1")
    params = problem.params
    with pytest.raises(ShapeError, match="goal"):
        free_mpc(params, goal=[np.pi, 0.0])
    with pytest.raises(ParameterError, match="torque limit"):
        free_mpc(params.replace(tl2=0.0))
    with pytest.raises(OptionError, match="nominal"):
        stabilizing_mpc(params, None)
    with pytest.raises(OptionError, match="horizon"):
        ILQRMPCController(params, cost=problem.cost, N=1)
    with pytest.raises(OptionError, match="robot"):
        mpc_preset("unicycle")
    with pytest.raises(OptionError, match="initial_guess"):
        free_mpc(params, initial_guess={"max_iter": 5})
    with pytest.raises(OptionError, match="initial_guess"):
        free_mpc(params, initial_guess=1000)
