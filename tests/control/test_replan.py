"""replan-tvlqr: from states a v3 reset leaves (off the hanging rest, moving), it replans a
swing-up, catches the upright with the LQR, and replans after a jump in time."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab.benchmark.performance import run_v3, task_controller
from pendulab.benchmark.scores import is_up
from pendulab.control.registry import controller_record
from pendulab.control.replan import nearest_branch
from pendulab.dynamics.angles import UPRIGHT, state_error
from pendulab.errors import OptionError
from pendulab.params import load
from pendulab.sim import simulate

ROBOTS = ("acrobot", "pendubot")
#: states a reset can leave: off the rest, a full turn away, moving (rad, rad/s)
STARTS = {"acrobot": [(0.79, 2.5, 1.1, -1.1), (-1.26 - 2 * np.pi, 2.35, -1.98, 1.28)],
          "pendubot": [(1.87, -0.2, -0.79, -0.89), (-3.07, -1.93 + 2 * np.pi, 0.77, -1.2)]}


def design_model(robot: str):
    """The leaderboards' plant and design model."""
    return load("design_C.1/model_1.1", robot=robot, torque_limit=6.0)


def test_nearest_branch_keeps_the_configuration():
    x = np.array([-4.0, 7.0, 1.0, 2.0])
    y = nearest_branch(x)
    assert 0 <= y[0] < 2 * np.pi and -np.pi <= y[1] < np.pi
    assert np.allclose(np.cos(y[:2]), np.cos(x[:2])) and np.allclose(np.sin(y[:2]), np.sin(x[:2]))
    assert np.array_equal(y[2:], x[2:])


@pytest.mark.parametrize("robot", ROBOTS)
def test_recovers_from_reset_states(robot):
    design = design_model(robot)
    ctrl = controller_record("replan-tvlqr").build(design)
    for x0 in STARTS[robot]:
        ctrl.reset()
        res = simulate(design, ctrl, np.array(x0), 5.0, 0.002)
        assert np.all(np.abs(state_error(res.final_state, UPRIGHT)) < 0.05), x0
        assert np.max(np.abs(res.u_con)) <= 6.0
    assert len(ctrl.planning_times) >= len(STARTS[robot])


def test_replans_after_a_reset_and_scores_uptime():
    """A short v3 run with one reset: up again after it (the supervisor sees the jump)."""
    ctrl = task_controller("replan-tvlqr", "acrobot", protocol="v3")
    out = run_v3(ctrl, "acrobot", seed=1, t_final=8.0, n_resets=1)  # reset at 3.6 s
    res = out["result"]
    assert res.t[-1] - out["reset_times"][0] > 4.0  # 4 s left after the reset
    last = res.t > res.t[-1] - 1.0
    assert np.all(is_up(res.x[last], ctrl.params.l1, ctrl.params.l2))  # up again, and stays
    assert len(ctrl.planning_times) >= 2  # one from the rest, at least one after the reset
    assert out["score"] > 0.2


def test_refuses_bad_options():
    design = design_model("acrobot")
    with pytest.raises(OptionError, match="rho_out"):
        controller_record("replan-tvlqr").build(design, rho=5.0, rho_out=1.0)
    with pytest.raises(OptionError, match="replan-tvlqr is for the acrobot or the pendubot"):
        controller_record("replan-tvlqr").build(load("design_C.1/model_1.1", robot="full"))
