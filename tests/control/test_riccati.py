"""iLQR with Riccati gains: exact replay, swing-up with LQR handover, the community's gains."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pendulab.contracts import as_torque
from pendulab.control.combinators import AfterTime, SwitchingController, call_policy
from pendulab.control.lqr import LQRController
from pendulab.control.riccati import RiccatiController
from pendulab.errors import OptionError, ParameterError
from pendulab.params import load
from pendulab.sim import simulate
from pendulab.trajopt import Trajectory
from tests.trajopt.conftest import handover_ready, solved

EPS = np.array([0.1, 0.1, 0.5, 0.5])
PROBLEMS = [("acrobot", "M1"), ("acrobot", "M2"), ("pendubot", "M1"), ("pendubot", "M2")]


def test_replay_reproduces_the_nominal():
    problem, traj = solved("acrobot", "M1")
    ctrl = RiccatiController(problem.params, traj)
    res = simulate(problem.params, ctrl, traj.X[0], traj.duration, traj.dt)
    assert np.max(np.abs(res.x - traj.X)) < 1e-9


@pytest.mark.parametrize("robot,model", PROBLEMS)
def test_swing_up_and_balance_with_lqr(robot, model):
    problem, traj = handover_ready(robot, model)
    params = problem.params
    ctrl = SwitchingController(RiccatiController(params, traj), LQRController(params),
                               AfterTime(traj.duration))
    res = simulate(params, ctrl, traj.X[0], traj.duration + 4.0, 0.001)
    inside = res.inside(EPS)
    assert inside[-2000:].all(), res.final_state


@pytest.mark.parametrize("name,robot", [("design_C.0_model_3.1_acrobot", "acrobot"),
                                        ("design_A.0_model_2.1_pendubot", "pendubot")])
def test_community_gains_have_our_sign(shared_data, name, robot):
    # u = U + K (x - X) with their K tracks their trajectory on their model; open loop
    # (K = 0) and the opposite sign drift away
    folder = shared_data / "trajectories" / name
    params = load(folder / "model_parameters.yml").with_robot(robot)
    traj = Trajectory.from_csv(folder / "trajectory.csv")
    errors = {}
    for sign in (1.0, 0.0, -1.0):
        replay = dataclasses.replace(traj, K=sign * traj.K)
        res = simulate(params, RiccatiController(params, replay), traj.X[0], traj.duration,
                       traj.dt)
        errors[sign] = np.abs(res.x - traj.X)[:, :2].max()
    assert errors[1.0] < 0.01
    assert errors[0.0] > 1.0 and errors[-1.0] > 1.0


def test_compiled_form_matches_and_respects_limits(rng):
    problem, traj = solved("pendubot", "M1")
    ctrl = RiccatiController(problem.params, traj, torque_limit=1.0)
    pol = ctrl.compiled()
    for t in (-1.0, 0.0, 0.5123, 3.0, 100.0):
        x = rng.normal(size=4)
        u = as_torque(ctrl(t, x))
        np.testing.assert_array_equal(u, call_policy(pol.fn, t, x, pol.data))
        assert abs(u[0]) <= 1.0 and u[1] == 0.0


def test_bad_input():
    problem, traj = solved("acrobot", "M1")
    with pytest.raises(OptionError, match="gains"):
        RiccatiController(problem.params, Trajectory(t=traj.t, X=traj.X, U=traj.U))
    with pytest.raises(ParameterError, match="torque limit"):
        RiccatiController(problem.params.replace(tl2=0.0), traj)
