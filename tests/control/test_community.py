"""The community's leaderboard entries as presets: the shipped trajectories are theirs, the
entry designs on their model, refuses another rig, and swings up both robots."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab import params as P
from pendulab.control.community import community_design, community_qf, community_trajectory
from pendulab.control.registry import controller_record, make_controller
from pendulab.dynamics.angles import UPRIGHT, state_error
from pendulab.errors import OptionError
from pendulab.io import read_csv
from pendulab.sim import simulate

ROBOTS = ("acrobot", "pendubot")


@pytest.mark.parametrize("robot", ROBOTS)
def test_shipped_trajectory_is_the_communitys_file(shared_data, robot):
    name = f"design_C.1_model_1.1_{robot}"
    shipped = community_trajectory(name)
    original = read_csv(shared_data / "trajectories" / name / "trajectory.csv")
    np.testing.assert_array_equal(shipped.trajectory.t, original["time"])
    np.testing.assert_array_equal(shipped.trajectory.U[:, 1 if robot == "acrobot" else 0],
                                  original["tau2" if robot == "acrobot" else "tau1"])
    np.testing.assert_array_equal(shipped.trajectory.K.reshape(-1, 8)[:, 5], original["K22"])
    assert shipped.model.b1 == shipped.model.cf2 == shipped.model.Ir == 0.0
    assert shipped.ilqr["N"] == 6000


def test_design_is_the_trajectorys_model_on_the_given_robot():
    entry = community_trajectory("design_C.1_model_1.1_acrobot")
    given = P.load("design_C.1/model_1.0", robot="acrobot", torque_limit=6.0)
    design = community_design(given, entry.model, "x")
    assert design.robot == "acrobot" and (design.tl1, design.tl2) == (0.0, 6.0)
    assert design.cf1 == design.b2 == design.Ir == 0.0  # friction-free, as they design
    with pytest.raises(OptionError, match="does not fit the model M1.*l1 0.3"):
        make_controller("tvlqr-community", P.load("M1", robot="acrobot"))


def test_qf_conventions_scale_by_dt():
    Q = np.diag([1.0, 2.0, 3.0, 4.0])

    class L:
        S = np.eye(4) * 7.0

    np.testing.assert_allclose(community_qf({"times_Q": 100.0}, Q, L, 0.001), 0.1 * Q)
    np.testing.assert_allclose(community_qf("lqr_cost_to_go", Q, L, 0.001), 0.007 * np.eye(4))
    with pytest.raises(OptionError, match="Qf 'S'"):
        community_qf("S", Q, L, 0.001)


@pytest.mark.parametrize("robot", ROBOTS)
def test_entry_swings_up_on_the_ideal_model(robot):
    record = controller_record("tvlqr-community")
    plant = P.load("design_C.1/model_1.1", robot=robot, torque_limit=6.0)
    ctrl = record.build(plant)
    res = simulate(plant, ctrl, np.zeros(4), record.timing.t_final, record.timing.dt)
    assert ctrl.controller.switch_time is not None and ctrl.controller.switch_time < 6.0
    assert np.all(np.abs(state_error(res.final_state, UPRIGHT)) < 1e-3)
    assert np.max(np.abs(res.u)) <= 6.0


def test_entry_sees_the_velocities_of_their_real_run_through_its_low_pass():
    plant = P.load("design_C.1/model_1.1", robot="acrobot", torque_limit=6.0)
    ctrl = make_controller("tvlqr-community", plant)
    np.testing.assert_array_equal(ctrl.filter.alpha, [1.0, 1.0, 0.2, 0.2])
    plain = make_controller("tvlqr-community", plant, velocity_filter=False)
    assert type(plain).__name__ == "SwitchingController"
