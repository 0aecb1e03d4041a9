"""Combinators and small controllers: switching logic, conditions, saturation, compensation,
PID, playback and exploration."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab.contracts import Controller
from pendulab.control import LQRController
from pendulab.control.combinators import (
    AfterTime,
    CostToGoBelow,
    FeedForward,
    Filtered,
    FrictionCompensated,
    GravityCompensation,
    Nominal,
    PointPID,
    RandomExploration,
    Saturated,
    StateInBox,
    SwitchingController,
    TrajectoryPID,
    load_preset,
)
from pendulab.dynamics import friction_torque
from pendulab.dynamics.angles import UPRIGHT
from pendulab.errors import OptionError, ShapeError
from pendulab.filters import KalmanFilter, LowPass
from pendulab.params import load
from pendulab.sim import SimEffects, simulate


class Constant(Controller):
    """Returns a fixed torque and counts calls and resets."""

    def __init__(self, u):
        self.u = np.asarray(u, dtype=float)
        self.calls = self.resets = 0

    def reset(self):
        self.resets += 1

    def __call__(self, t, x):
        self.calls += 1
        return self.u.copy()


def _box_condition(threshold):
    """A condition on q1 only: ``q1 > threshold`` as a plain function."""
    return lambda t, x: x[0] > threshold


def test_switching_latches_until_reset():
    a, b = Constant([1, 0]), Constant([2, 0])
    sw = SwitchingController(a, b, _box_condition(1.0))
    assert sw(0.0, [0, 0, 0, 0])[0] == 1 and sw.active == "primary"
    assert sw(0.1, [2, 0, 0, 0])[0] == 2 and sw.switch_time == 0.1
    assert sw(0.2, [0, 0, 0, 0])[0] == 2  # latched
    sw.reset()
    assert sw.switch_time is None and a.resets == 2 and b.resets == 2
    assert sw(0.3, [0, 0, 0, 0])[0] == 1


def test_switching_without_latch_goes_back():
    sw = SwitchingController(Constant([1, 0]), Constant([2, 0]), _box_condition(1.0),
                             latch=False)
    outputs = [sw(t, [q, 0, 0, 0])[0] for t, q in enumerate([0, 2, 0, 2])]
    assert outputs == [1, 2, 1, 2] and sw.switch_time == 1


def test_switching_is_python_only_without_compiled_parts():
    sw = SwitchingController(Constant([1, 0]), Constant([2, 0]), AfterTime(1.0))
    assert sw.compiled() is None
    with pytest.raises(OptionError, match="controller"):
        SwitchingController(Constant([1, 0]), 3.0, AfterTime(1.0))


@pytest.mark.parametrize("latch", [True, False])
def test_compiled_switching_matches_python(latch):
    params = load("M1", robot="full", variant=1, torque_limit=6.0)
    weak = LQRController(params, Q=[1, 1, 0.1, 0.1], R=[10.0, 10.0])
    strong = LQRController(params, Q=[10, 10, 1, 1], R=[1.0, 1.0])
    sw = SwitchingController(weak, Saturated(strong, 3.0), CostToGoBelow(strong, 0.05),
                             latch=latch)
    x0 = [np.pi - 0.3, 0.3, 0.0, 0.0]
    fast = simulate(params, sw, x0, 2.0, 0.002)
    t_fast = sw.switch_time
    slow = simulate(params, sw, x0, 2.0, 0.002, compiled=False)
    assert fast.meta["compiled"] and not slow.meta["compiled"]
    assert t_fast is not None and t_fast == pytest.approx(sw.switch_time)
    np.testing.assert_allclose(fast.x, slow.x, atol=1e-9)
    assert np.max(np.abs(fast.u_con[fast.t > t_fast])) <= 3.0


def test_conditions(rng):
    params = load("M1", robot="acrobot", variant=1, torque_limit=5.0)
    lqr = LQRController(params)
    cond = CostToGoBelow(lqr, 2.0)
    for x in UPRIGHT + rng.normal(0, 0.3, (50, 4)):
        assert cond(0.0, x) == (lqr.cost_to_go(x) < 2.0)
    box = StateInBox(UPRIGHT, [0.25, 0.25, 1.5, 1.5])
    assert box(0.0, [np.pi + 0.2 + 4 * np.pi, -0.2 - 2 * np.pi, 1.4, -1.4])  # wrapped
    assert not box(0.0, [np.pi + 0.3, 0, 0, 0]) and not box(0.0, [np.pi, 0, 0, 1.6])
    assert AfterTime(1.0)(1.0, UPRIGHT) and not AfterTime(1.0)(0.999, UPRIGHT)
    with pytest.raises(OptionError, match="cut"):
        CostToGoBelow(lqr, -1.0)
    with pytest.raises(OptionError, match="S of shape"):
        CostToGoBelow(object(), 1.0)
    with pytest.raises(OptionError, match="positive"):
        StateInBox(UPRIGHT, [0.1, 0.1, 0.0, 1.0])


def test_saturated():
    sat = Saturated(Constant([10.0, -10.0]), [2.0, 3.0])
    np.testing.assert_array_equal(sat(0.0, np.zeros(4)), [2.0, -3.0])
    assert sat.compiled() is None
    with pytest.raises(ShapeError):
        Saturated(Constant([0, 0]), [1.0, 2.0, 3.0])


def test_friction_compensation_and_passive_limit():
    params = load("M1", robot="acrobot", variant=0, torque_limit=5.0)
    fc = FrictionCompensated(Constant([0.0, 1.0]), params, passive_limit=0.05)
    x = np.array([0.0, 0.0, 3.0, -2.0])
    f = friction_torque(params, x[2:])
    u = fc(0.0, x)
    assert u[0] == pytest.approx(0.05)  # passive shoulder, clipped
    assert u[1] == pytest.approx(1.0 + f[1])  # active elbow, full compensation
    assert np.sign(f[0]) == np.sign(x[2]) and np.sign(f[1]) == np.sign(x[3])
    only_elbow = FrictionCompensated(None, params, joints=(1,))
    assert only_elbow(0.0, x)[0] == 0.0
    with pytest.raises(OptionError, match="joints"):
        FrictionCompensated(None, params, joints=(2,))


def test_friction_compensation_restores_the_frictionless_motion():
    """Fully actuated plant with friction + compensation moves like the ideal plant."""
    plant = load("M1", robot="full", variant=0, torque_limit=6.0).replace(Ir=0.0)
    ideal = plant.ideal()
    x0 = [1.0, -0.5, 0.0, 0.0]
    zero = Constant([0.0, 0.0])
    free = simulate(ideal, zero, x0, 1.0, 0.0005)
    comp = simulate(plant, FrictionCompensated(zero, plant), x0, 1.0, 0.0005)
    raw = simulate(plant, zero, x0, 1.0, 0.0005)
    err_comp = np.max(np.abs(comp.x - free.x))
    assert err_comp < 0.05 * np.max(np.abs(raw.x - free.x))


def test_gravity_compensation_holds_and_pid_reaches():
    params = load("M2", robot="full", variant=1, torque_limit=6.0)
    x0 = [0.8, -0.4, 0.0, 0.0]
    hold = simulate(params, GravityCompensation(params), x0, 1.0, 0.002)
    assert np.max(np.abs(hold.x - x0)) < 1e-6
    goal = [np.pi, 0.0, 0.0, 0.0]
    pid = GravityCompensation(params, PointPID(goal, kp=20.0, kd=2.0, ki=1.0))
    run = simulate(params, pid, [np.pi - 0.5, 0.4, 0, 0], 5.0, 0.002)
    assert np.all(np.abs(run.error()[-1]) < 1e-2)


def test_filtered_controller_is_the_simulation_filter_stage():
    # the Python filter step in the controller (as on the rig) and the simulation's compiled
    # filter stage: the same run; the Kalman filter uses the previous torque
    plant = load("M2.1", robot="pendubot")
    dt, x0 = 2e-3, [np.pi - 0.05, 0.05, 0.0, 0.0]
    staged = simulate(plant, LQRController(plant), x0, 2.0, dt, filter=KalmanFilter(plant, dt))
    ctrl = Filtered(LQRController(plant), KalmanFilter(plant, dt))
    wrapped = simulate(plant, ctrl, x0, 2.0, dt, compiled=False)
    fast = simulate(plant, ctrl, x0, 2.0, dt)  # the compiled filter stage in the controller
    assert staged.meta["compiled"] and fast.meta["compiled"] and not wrapped.meta["compiled"]
    np.testing.assert_allclose(fast.x, wrapped.x, rtol=0, atol=1e-12)
    limit = plant.torque_limit  # (2,), 0 on the passive joint
    np.testing.assert_array_equal(np.clip(staged.u_con, -limit, limit), staged.u_con)  # u_prev
    assert np.max(np.abs(staged.x_est - staged.x)) > 1e-4  # the filter matters here
    np.testing.assert_allclose(wrapped.x, staged.x, rtol=0, atol=1e-9)
    assert staged.ends_at()


def test_compiled_filtered_controller_starts_with_its_condition():
    # the estimate starts at the condition (here after 0.5 s) in both loops, from the steady
    # state of the reading there; a low-pass of noisy velocities changes the run
    plant = load("M2.1", robot="pendubot")
    dt, x0 = 2e-3, [np.pi - 0.05, 0.05, 0.0, 0.0]
    ctrl = Filtered(LQRController(plant), LowPass([1.0, 1.0, 0.3, 0.3]), start=AfterTime(0.5))
    effects = SimEffects(meas_noise=[0.0, 0.0, 0.2, 0.2])
    runs = [simulate(plant, ctrl, x0, 1.5, dt, effects=effects, seed=3, compiled=c)
            for c in (True, False)]
    assert runs[0].meta["compiled"] and not runs[1].meta["compiled"]
    np.testing.assert_allclose(runs[0].x, runs[1].x, rtol=0, atol=1e-12)
    assert ctrl.switch_time == pytest.approx(0.5)
    plain = simulate(plant, LQRController(plant), x0, 1.5, dt, effects=effects, seed=3)
    k = int(round(0.5 / dt))
    np.testing.assert_array_equal(plain.x[:k + 1], runs[0].x[:k + 1])
    assert np.max(np.abs(plain.x[k + 5:] - runs[0].x[k + 5:])) > 1e-3


def test_filtered_controller_starts_at_the_first_reading():
    inner = Constant([0.5, 0.0])
    ctrl = Filtered(inner, LowPass([1.0, 1.0, 0.5, 0.5]))
    assert inner.resets == 1 and ctrl.estimate is None
    x = np.array([0.1, 0.2, 1.0, -1.0])
    np.testing.assert_array_equal(ctrl(0.0, x), [0.5, 0.0])
    np.testing.assert_allclose(ctrl.estimate, x)  # steady state at the first reading
    ctrl(0.01, np.zeros(4))
    np.testing.assert_allclose(ctrl.estimate, [0.0, 0.0, 0.5, -0.5])
    ctrl.reset()
    assert inner.resets == 2 and ctrl.estimate is None
    ctrl(0.0, 2 * x)
    np.testing.assert_allclose(ctrl.estimate, 2 * x)  # no memory of the previous run
    with pytest.raises(OptionError, match="online filter"):
        Filtered(inner, np.eye(4))
    with pytest.raises(OptionError, match="controller"):
        Filtered(None, LowPass(0.5))


def test_pid_terms():
    pid = PointPID(UPRIGHT, kp=[2.0, 3.0], kd=1.0, ki=0.5, torque_limit=10.0)
    x = UPRIGHT + [0.1, -0.2, 0.3, 0.0]
    u0 = pid(0.0, x + [2 * np.pi, 0, 0, 0])  # wrapped error
    np.testing.assert_allclose(u0, [-0.2 - 0.3, 0.6])
    u1 = pid(1.0, x)  # integral of e over 1 s added
    np.testing.assert_allclose(u1, u0 - 0.5 * np.array([0.1, -0.2]))
    pid.reset()
    np.testing.assert_allclose(pid(5.0, x), u0)
    assert np.all(np.abs(PointPID(UPRIGHT, 100.0, 0.0, torque_limit=1.0)(0, x)) <= 1.0)


def test_trajectory_pid_and_feed_forward():
    t = 0.1 * np.arange(11)
    X = np.column_stack([np.sin(t), np.cos(t), np.cos(t), -np.sin(t)])
    U = np.column_stack([t, -t])
    pid = TrajectoryPID(t, X, U, kp=5.0, kd=1.0)
    np.testing.assert_allclose(pid(0.3, X[3]), U[3], atol=1e-12)
    np.testing.assert_allclose(pid(0.35, 0.5 * (X[3] + X[4])), U[3], atol=1e-12)
    np.testing.assert_allclose(pid(0.3, X[3] + [0.1, 0, 0, 0.2]), U[3] - [0.5, 0.2])
    np.testing.assert_allclose(pid(9.0, X[-1]), U[-1])  # clamped
    ff = FeedForward(t, U)
    np.testing.assert_array_equal(ff(0.25, np.zeros(4)), U[2])
    np.testing.assert_array_equal(ff(99.0, np.zeros(4)), U[-1])
    nominal = Nominal.of(t, X, U[:-1])
    assert nominal.n == 11 and nominal.U.shape == (11, 2) and nominal.dt == pytest.approx(0.1)


def test_trajectory_pid_tracks_on_the_plant():
    params = load("M1", robot="full", variant=0, torque_limit=6.0)
    t = 0.002 * np.arange(1501)
    X = np.column_stack([0.5 * np.sin(2 * t), 0.3 * np.sin(3 * t),
                         np.cos(2 * t), 0.9 * np.cos(3 * t)])
    pid = GravityCompensation(params, TrajectoryPID(t, X, None, kp=40.0, kd=3.0))
    run = simulate(params, pid, X[0], 3.0, 0.002)
    assert np.max(np.abs(run.x[500:, :2] - X[500:, :2])) < 0.05


def test_random_exploration_is_seeded_smooth_and_bounded():
    a = RandomExploration(amplitude=[1.0, 2.0], max_frequency=3.0, seed=7)
    b = RandomExploration(amplitude=[1.0, 2.0], max_frequency=3.0, seed=7)
    c = RandomExploration(amplitude=[1.0, 2.0], max_frequency=3.0, seed=8)
    ts = np.arange(0, 5, 0.001)
    ua = np.array([a(t, np.zeros(4)) for t in ts])
    assert np.array_equal(ua, [b(t, np.zeros(4)) for t in ts])
    assert not np.allclose(ua, [c(t, np.zeros(4)) for t in ts])
    assert np.all(np.abs(ua) <= [1.0, 2.0])
    assert np.max(np.abs(np.diff(ua, axis=0))) < 0.05  # smooth at 1 kHz
    assert np.std(ua[:, 1]) > 0.1
    damped = RandomExploration(amplitude=1.0, damping=0.5, seed=7)
    np.testing.assert_allclose(damped(0.3, [0, 0, 0.2, 0]) - damped(0.3, np.zeros(4)),
                               [-0.1, 0.0])
    with pytest.raises(OptionError):
        RandomExploration(max_frequency=0.0)


def test_presets():
    assert load_preset("tvlqr", "pendubot")["R"] == pytest.approx(0.82)
    entry = load_preset("pfl", "acrobot", "M2/collocated")
    assert entry["cut"] == 15.0 and entry["Q"] == [0.97, 0.93, 0.39, 0.26]
    with pytest.raises(OptionError, match="no tvlqr preset for robot"):
        load_preset("tvlqr", "full")
