"""The balance's estimate on a rig (UprightEstimator) and the records' rig settings."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab import params as P
from pendulab.control import LQRController, RigSettings, UprightEstimator, make_controller
from pendulab.control.registry import ControllerRecord, controller_record
from pendulab.control.swingup import HANDOVER_LQR
from pendulab.dynamics.compensation import friction_free
from pendulab.errors import OptionError
from pendulab.hardware import LoopOptions, SafetyLimits, SimulatedRig, run
from pendulab.hardware.imperfect import ImperfectRig
from pendulab.sim import SimEffects
from pendulab.trajopt import Trajectory

NEAR_TOP = np.array([np.pi - 0.03, 0.03, 0.0, 0.0])


@pytest.fixture(scope="module")
def pendubot():
    return friction_free(P.load("design_C.1/model_1.0", robot="pendubot"))


class _Probe:
    """Records what it is called with; a constant torque."""

    robot = "pendubot"

    def __init__(self):
        self.seen = []

    def reset(self):
        self.seen.clear()

    def __call__(self, t, x):
        self.seen.append(np.array(x))
        return np.array([0.3, 0.0])


def test_readings_pass_until_the_upright_box_then_the_estimate_latches(pendubot):
    probe = _Probe()
    est = UprightEstimator(probe, pendubot, 0.002)
    far = np.array([1.0, 0.0, 0.0, 0.0])
    est(0.0, far)
    assert est.estimate is None and np.array_equal(probe.seen[-1], far)
    est(0.002, NEAR_TOP)
    assert est.switch_time == pytest.approx(0.002)
    rng = np.random.default_rng(0)
    for k in range(200):  # noisy velocities: the estimate is smoother than the readings
        est(0.004 + 0.002 * k, NEAR_TOP + [0, 0, *rng.normal(0, 0.05, 2)])
    seen = np.array(probe.seen[-100:])
    assert np.std(seen[:, 2]) < 0.3 * 0.05
    est(1.0, far)  # latched: leaving the box keeps the estimate on
    assert est.estimate is not None and not np.array_equal(probe.seen[-1], far)
    est.reset()
    assert est.estimate is None and est.switch_time is None


@pytest.mark.parametrize("kwargs", [{"dt": 0.0}, {"dt": 0.002, "box": (0.2, 0.2, 0.0, 1.0)}])
def test_bad_settings_are_refused(pendubot, kwargs):
    with pytest.raises(OptionError):
        UprightEstimator(_Probe(), pendubot, **kwargs)


def _balance(plant, controller, seed=0):
    """1 s of balance on a lockstep rig with the virtual rig's noise and lag."""
    effects = SimEffects(meas_noise=[0, 0, 0.05, 0.05], torque_noise=0.05,
                         torque_response=0.8)
    rig = ImperfectRig(SimulatedRig(plant, NEAR_TOP, dt=0.002), effects, 0.002,
                       plant.torque_limit, seed=seed)
    res = run(rig, controller, SafetyLimits.for_params(plant, watchdog=0.5, max_overruns=1000),
              LoopOptions(rate=500, t_final=1.0, brake_time=0.0, pace=False), params=plant)
    return res.recording.columns()


def test_the_estimate_cuts_the_balance_torque_noise(pendubot):
    lqr = LQRController(pendubot, Q=(10, 10, 1, 1), R=1.0)
    raw = _balance(pendubot, lqr)
    est = _balance(pendubot, UprightEstimator(lqr, pendubot, 0.002))
    late = raw["time"] > 0.5
    std_raw, std_est = raw["tau_con"][late, 0].std(), est["tau_con"][late, 0].std()
    assert std_est < 0.3 * std_raw, (std_raw, std_est)
    err = np.abs(est["x"][late, :2] - [np.pi, 0.0]).max()
    assert err < 0.05  # and still balances


def test_rig_settings_are_checked_and_reported():
    def factory(params, lqr_Q=None):
        return LQRController(params)

    rec = ControllerRecord("x", factory, rig=RigSettings("kalman", {"acrobot": {"lqr_Q": 1}}))
    assert rec.rig.options_for("acrobot") == {"lqr_Q": 1} and rec.rig.options_for("pendubot") == {}
    assert rec.rig.to_dict() == {"estimator": "kalman", "options": {"acrobot": {"lqr_Q": 1}},
                                 "estimator_options": {}}
    with pytest.raises(OptionError, match="unknown option"):
        ControllerRecord("x", factory, rig=RigSettings(options={"acrobot": {"Q": 1}}))
    with pytest.raises(OptionError, match="rig estimator"):
        RigSettings("ukf")
    with pytest.raises(OptionError, match="unknown estimator option"):
        RigSettings("kalman", estimator_options={"pendubot": {"q_proc": 1}})


def test_rig_estimator_may_differ_per_robot():
    rig = RigSettings({"pendubot": "kalman"})
    assert rig.estimator_for("pendubot") == "kalman" and rig.estimator_for("acrobot") == "none"
    assert rig.to_dict()["estimator"] == {"pendubot": "kalman"}
    assert RigSettings("kalman").estimator_for("acrobot") == "kalman"
    with pytest.raises(OptionError, match="rig estimator .* got 'ukf'"):
        RigSettings({"acrobot": "ukf"})


@pytest.mark.parametrize("name", ["tvlqr", "ilqr-riccati"])
def test_the_rig_settings_leave_the_simulation_controller_alone(name, pendubot):
    """Built as the simulation commands build it (no rig options), the balancing LQR is the
    paper's; the rig's pendubot options make it stiffer."""
    t = np.arange(5) * 0.01
    X = np.tile([np.pi, 0.0, 0.0, 0.0], (5, 1))
    traj = Trajectory(t, X, np.zeros((5, 2)), K=np.zeros((5, 2, 4)), k=np.zeros((5, 2)))
    rec = controller_record(name)
    assert rec.rig.estimator == "kalman"
    sim = make_controller(name, pendubot, trajectory=traj)
    paper = LQRController(pendubot, **HANDOVER_LQR["pendubot"])
    np.testing.assert_array_equal(sim.fallback.K, paper.K)
    rig = rec.build(pendubot, trajectory=traj, **rec.rig.options_for("pendubot"))
    assert np.abs(rig.fallback.K).max() > 1.5 * np.abs(paper.K).max()


@pytest.mark.parametrize("robot", ["acrobot", "pendubot"])
def test_pfl_rig_gains_swing_up_within_the_rig_position_limits(robot):
    """The shipped PFL gains spin the joints past +-2 pi on the identified model (why the
    rig stopped them); the rig settings' gains swing up and balance within it."""
    from pendulab.dynamics.compensation import FrictionCompensation
    from pendulab.sim import simulate

    plant = P.load("design_C.1/model_1.0", robot=robot)
    design = friction_free(plant)
    rec = controller_record("pfl")
    comp = FrictionCompensation.for_model(plant, rec.friction_comp)

    def peak_and_end(**options):
        res = simulate(plant, rec.build(design, **options), rec.x0, 8.0, 0.002,
                       friction_comp=comp)
        return np.abs(res.x[:, :2]).max(), np.abs(res.error()[-1, :2]).max()

    assert peak_and_end()[0] > 2 * np.pi + 1.0
    peak, end = peak_and_end(**rec.rig.options_for(robot))
    assert peak < 2 * np.pi - 0.4 and end < 0.05
