"""The community's leaderboard entries as presets: the shipped trajectories are theirs, the
entry designs on their model, refuses another rig, and swings up both robots."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab import params as P
from pendulab.control.community import (
    community_design,
    community_qf,
    community_trajectory,
    design_with_limits,
)
from pendulab.control.registry import controller_record, make_controller
from pendulab.dynamics.angles import UPRIGHT, state_error
from pendulab.errors import OptionError
from pendulab.filters import LowPass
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
    assert ctrl.switch_time is not None and ctrl.switch_time < 6.0
    assert np.all(np.abs(state_error(res.final_state, UPRIGHT)) < 1e-3)
    assert np.max(np.abs(res.u)) <= 6.0


def test_simulation_entry_sees_the_true_state_and_the_rig_its_low_pass():
    """Their simulation_v2 scripts set no filter; their real runs the cut low-pass."""
    plant = P.load("design_C.1/model_1.1", robot="acrobot", torque_limit=6.0)
    assert type(make_controller("tvlqr-community", plant)).__name__ == "SwitchingController"
    rig = controller_record("tvlqr-community").rig
    ctrl = make_controller("tvlqr-community", plant, **rig.options_for("acrobot"))
    np.testing.assert_array_equal(ctrl.filter.alpha, [1.0, 1.0, 0.2, 0.2])
    assert ctrl.filter.velocity_cut == 0.1 and rig.estimator_for("acrobot") == "none"
    assert rig.estimator_for("pendubot") == "kalman"
    assert "velocity_filter" not in rig.options_for("pendubot")


def _real_run(shared_data):
    cols = read_csv(shared_data / "experiments" / "acrobot_real_hardware_v2" / "experiment01.csv")
    x = np.column_stack([cols["pos_filt1"], cols["pos_filt2"], cols["vel_filt1"],
                         cols["vel_filt2"]])
    u = np.column_stack([cols["tau_con1"] - cols["tau_fric1"],
                         cols["tau_con2"] - cols["tau_fric2"]])
    return cols, x, u


def _rig_entry(design):
    return make_controller("tvlqr-community", design,
                           **controller_record("tvlqr-community").rig.options_for("acrobot"))


def test_the_cut_low_pass_is_the_filter_of_their_real_run(shared_data):
    """vel_filt = 0.8 vel_filt_prev + 0.2 cut(vel_meas, 0.1), from the first row, exactly."""
    cols, x_filt, _ = _real_run(shared_data)
    meas = np.column_stack([cols["pos_meas1"], cols["pos_meas2"], cols["vel_meas1"],
                            cols["vel_meas2"]])
    filt = _rig_entry(P.load("design_C.1/model_1.0", robot="acrobot")).filter
    filt.reset(meas[0])
    np.testing.assert_allclose(np.array([filt(m) for m in meas]), x_filt, rtol=0, atol=1e-12)
    plain = LowPass([1.0, 1.0, 0.2, 0.2])  # without the dead zone it drifts off
    plain.reset(meas[0])
    assert np.max(np.abs(np.array([plain(m) for m in meas]) - x_filt)) > 1e-3


def test_the_rig_settings_balance_with_the_law_their_real_acrobot_recorded(shared_data):
    """From the hand-over on, the recorded elbow torque is the fully actuated LQR's (their
    design limits [0.5, 5.0] make both joints actuated), and the hand-over is the first
    reading whose cost-to-go is below their rho."""
    cols, x, u = _real_run(shared_data)
    design = P.load("design_C.1/model_1.0", robot="acrobot").replace(b1=0.0, b2=0.0, cf1=0.0,
                                                                     cf2=0.0)
    switch = _rig_entry(design).controller
    lqr = switch.fallback
    assert lqr.robot == "full" and np.all(lqr.K[0] != 0)
    assert tuple(lqr.torque_limit) == (0.5, 5.0)
    law = np.array([lqr(0.0, xi) for xi in x])
    follows = np.abs(law[:, 1] - u[:, 1]) < 1e-9
    start = int(np.argmax(follows))
    assert 4.3 < cols["time"][start] < 4.5 and follows[start:].all()
    inside = np.array([switch.condition(0.0, xi) for xi in x])
    assert int(np.argmax(inside)) == start
    # the acrobot's own LQR (the simulation entry's) commands far more at the same states
    robot_lqr = make_controller("tvlqr-community", design).fallback
    assert np.max(np.abs(robot_lqr.K[1])) > 30 * np.max(np.abs(lqr.K[1]))


def test_their_real_run_starts_on_the_trajectory_at_t0(shared_data):
    """No start-up offset: the recording follows the nominal at its own time within 20 ms
    (the lag that fits the positions best over the swing-up)."""
    cols, _, _ = _real_run(shared_data)
    nominal = community_trajectory("design_C.1_model_1.1_acrobot").trajectory
    t = cols["time"]
    during = (t > 0.3) & (t < 3.5)
    lags = np.arange(-0.2, 0.2, 0.002)
    for j in range(2):
        q = cols[f"pos_meas{j + 1}"][during]
        err = [np.mean((q - np.interp(t[during] - lag, nominal.t, nominal.X[:, j])) ** 2)
               for lag in lags]
        assert abs(lags[int(np.argmin(err))]) < 0.02


def test_design_limits_actuate_every_joint_with_a_nonzero_limit():
    design = P.load("design_C.1/model_1.1", robot="acrobot", torque_limit=6.0)
    full = design_with_limits(design, [0.5, 5.0])
    assert full.robot == "full" and (full.tl1, full.tl2) == (0.5, 5.0)
    assert design_with_limits(design, [5.0, 0.0]).robot == "pendubot"
    assert design_with_limits(design, None) is design
    with pytest.raises(OptionError, match="design_limits"):
        design_with_limits(design, [0.0, 0.0])
    with pytest.raises(OptionError, match="velocity_cut needs a velocity_filter"):
        make_controller("tvlqr-community", design, velocity_filter=False, velocity_cut=0.1)


def test_the_rig_settings_swing_up_with_the_torques_their_real_acrobot_recorded(shared_data):
    """Before the hand-over, TVLQR on the recorded filtered states gives the recorded
    torques to 1 % (their Euler discretisation aside): fully actuated, their weights."""
    cols, x, u = _real_run(shared_data)
    design = P.load("design_C.1/model_1.0", robot="acrobot").replace(b1=0.0, b2=0.0, cf1=0.0,
                                                                     cf2=0.0)
    tv = _rig_entry(design).controller.primary
    swing = cols["time"] < 4.39
    law = np.array([tv(t, xi) for t, xi in zip(cols["time"][swing], x[swing])])
    rms = np.sqrt(np.mean((law - u[swing]) ** 2, axis=0))
    assert rms[1] < 0.01 * np.sqrt(np.mean(u[swing, 1] ** 2)) and rms[0] < 0.05


def test_the_entry_tracks_their_cubic_fits_of_the_trajectory_and_gains():
    """40 cubic pieces over runs of samples (their InterpolateVector/Matrix), per column."""
    plant = P.load("design_C.1/model_1.1", robot="acrobot", torque_limit=6.0)
    tv = make_controller("tvlqr-community", plant).primary
    raw = make_controller("tvlqr-community", plant, fit_pieces=0).primary
    X, U, K = tv.tracked
    np.testing.assert_array_equal(raw.tracked[0], tv.nominal.X)
    assert 0 < np.max(np.abs(X - tv.nominal.X)) < 0.2 and np.all(U[:, 0] == 0)
    np.testing.assert_array_equal(tv.K, raw.K)  # the design is the same
    n = tv.nominal.n  # np.array_split: the first runs one sample longer than the rest
    first = slice(0, -(-n // 40))
    t = tv.nominal.t[first] - tv.nominal.t[0]
    coef = np.polyfit(t, tv.nominal.X[first, 1], 3)
    np.testing.assert_allclose(X[first, 1], np.polyval(coef, t), atol=1e-9)
    assert np.max(np.abs(K[:-1] - tv.K[:-1])) > 0  # the gains are fitted too
