import dataclasses

import numba
import numpy as np
import pytest

from pendulab import params as P
from pendulab.contracts import CompiledPolicy
from pendulab.control import LQRController
from pendulab.control.builtin import ZeroTorque
from pendulab.errors import OptionError, ShapeError
from pendulab.filters import LowPass
from pendulab.params import Actuation
from pendulab.sim import GaussianPulses, SimResult, SimulationError, simulate

NEAR_TOP = [[np.pi - 0.02, 0.02, 0.0, 0.0], [np.pi + 0.02, -0.03, 0.0, 0.0],
            [np.pi, 0.0, 0.1, -0.1]]


class PythonOnly:
    """Wraps a controller and hides its compiled form."""

    def __init__(self, inner):
        self.inner = inner
        self.calls = 0

    def reset(self):
        self.calls = 0

    def __call__(self, t, x):
        self.calls += 1
        return self.inner(t, x)


@pytest.mark.parametrize("robot", ["acrobot", "pendubot"])
@pytest.mark.parametrize("name", ["M1.1", "M2.1", "M1.2", "M2.2"])
def test_lqr_balances_near_the_top(robot, name):
    plant = P.load(name, robot=robot)
    ctrl = LQRController(plant, Q=[10, 10, 1, 1], R=1.0)
    for x0 in NEAR_TOP:
        res = simulate(plant, ctrl, x0, 5.0, 1e-3)
        since = res.stays_from()
        assert since is not None and since < 2.0, (x0, res.final_state)
        assert np.abs(res.error()[-1]).max() < 1e-3


@pytest.mark.parametrize("name", ["M1", "M2"])
def test_lqr_balances_pendubot_on_full_identified_model(name):
    plant = P.load(name, robot="pendubot")
    res = simulate(plant, LQRController(plant), NEAR_TOP[0], 5.0, 1e-3)
    assert res.ends_at() and res.stays_from() == 0.0


def _noisy_options():
    return dict(meas_noise=[0.001, 0.001, 0.05, 0.05], torque_noise=[0.05, 0.05], delay=0.004,
                torque_response=0.8, process_noise=[0, 0, 1e-4, 1e-4],
                perturbation=GaussianPulses([0, 1], [1.0, 2.0], [0.05, 0.08], [1.0, -0.5]))


class CompiledFromPython:
    """Calls a controller's compiled policy from Python (same arithmetic, Python loop)."""

    def __init__(self, inner):
        self.policy = inner.compiled()

    def reset(self):
        pass

    def __call__(self, t, x):
        return np.array(self.policy.fn(t, tuple(x), self.policy.data))


def test_compiled_and_python_loops_agree_bit_for_bit():
    plant = P.load("M2", robot="pendubot")
    ctrl = LQRController(plant)
    kw = dict(control_dt=2e-3, filter=LowPass([1, 1, 0.3, 0.3]), seed=7, **_noisy_options())
    a = simulate(plant, ctrl, NEAR_TOP[0], 3.0, 1e-3, **kw)
    b = simulate(plant, CompiledFromPython(ctrl), NEAR_TOP[0], 3.0, 1e-3, **kw)
    c = simulate(plant, PythonOnly(ctrl), NEAR_TOP[0], 3.0, 1e-3, **kw)
    np.testing.assert_allclose(c.x, a.x, rtol=1e-9, atol=1e-9)  # numpy LQR, other rounding
    assert a.meta["compiled"] and not b.meta["compiled"]
    for name in ("x", "u", "u_con", "u_pert", "x_meas", "x_est"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@numba.njit(cache=True)
def _nan_from_half_a_second(t, x, data):
    return (np.nan, 0.0) if t >= 0.5 - 1e-12 else (0.0, 0.0)


class NaNLater:
    def reset(self):
        pass

    def __call__(self, t, x):
        return np.array(_nan_from_half_a_second(t, tuple(x), np.zeros(1)))

    def compiled(self):
        return CompiledPolicy(_nan_from_half_a_second, np.zeros(1))


def test_compiled_and_python_loops_fail_at_the_same_step():
    plant = P.load("M1", robot="pendubot")
    partials = []
    for compiled in (True, False):
        with pytest.raises(SimulationError, match=r"t = 0\.5 s") as info:
            simulate(plant, NaNLater(), np.zeros(4), 1.0, 1e-3, compiled=compiled)
        partials.append(info.value.partial)
    a, b = partials
    assert len(a.t) == len(b.t) == 500  # the steps before the failing one
    for name in ("x", "u", "u_con"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@numba.njit(cache=True)
def _push_float(t, x, data):
    return (data[0] * (x[0] - np.pi), 0.0)


@numba.njit(cache=True)
def _push_mixed(t, x, data):
    return (data[0] * (x[0] - np.pi), 0)  # an int: not the first-class policy type


class Pushing:
    def __init__(self, fn, data):
        self.fn, self.data = fn, data

    def reset(self):
        pass

    def __call__(self, t, x):
        return np.array(self.fn(t, tuple(x), self.data), dtype=float)

    def compiled(self):
        return CompiledPolicy(self.fn, self.data)


def test_the_cached_and_the_specialised_loops_run_alike(monkeypatch):
    """The cached loop takes the policy as a first-class function; a policy outside its type
    (an int torque, float32 or strided data), or one past SPECIALISE_AFTER steps, runs in
    the loop specialised on it: the same run, bit for bit."""
    from pendulab.sim import pipeline

    plant = P.load("M1", robot="pendubot")
    gain = np.array([-2.0, 0.0])

    def run(fn, data):
        return simulate(plant, Pushing(fn, data), NEAR_TOP[0], 0.5, 1e-3, compiled=True).x

    cached = run(_push_float, gain)
    assert pipeline._typed_loop.cache_info().currsize >= 1  # it ran in the cached loop
    for fn, data in ((_push_mixed, gain), (_push_float, gain.astype(np.float32)),
                     (_push_float, gain[::2])):
        np.testing.assert_array_equal(run(fn, data), cached)
    monkeypatch.setattr(pipeline, "SPECIALISE_AFTER", 0)
    misses = pipeline._generic_loop.stats.cache_misses.copy()
    np.testing.assert_array_equal(run(_push_float, gain), cached)
    assert pipeline._generic_loop.stats.cache_misses != misses  # specialised on _push_float


def test_same_seed_same_run_other_seed_other_run():
    plant = P.load("M1", robot="pendubot")
    ctrl = LQRController(plant)
    runs = [simulate(plant, ctrl, NEAR_TOP[1], 2.0, 1e-3, seed=s, **_noisy_options())
            for s in (3, 3, 4)]
    np.testing.assert_array_equal(runs[0].x, runs[1].x)
    assert not np.array_equal(runs[0].x, runs[2].x)


def test_pipeline_order_delay_noise_response_clip_passive():
    plant = P.load("M1", robot="acrobot", torque_limit=1.0)
    seen = []

    class Recorder:
        def reset(self):
            seen.clear()

        def __call__(self, t, x):
            seen.append(x.copy())
            return np.array([5.0, 5.0])  # beyond the limit, and on the passive joint

    dt, delay = 1e-3, 0.0035
    res = simulate(plant, Recorder(), [0.5, 0.0, 0.0, 0.0], 0.05, dt, delay=delay,
                   torque_response=0.5)
    d = int(delay / dt)  # rounded down to 3 steps
    np.testing.assert_array_equal(np.array(seen)[d:], res.x[:-d])
    np.testing.assert_array_equal(np.array(seen)[:d], np.repeat(res.x[:1], d, axis=0))
    assert np.all(res.u[:, 0] == 0.0)  # passive joint gets nothing
    # first-order response from 0 towards 5, clipped at 1 N m
    np.testing.assert_allclose(res.u[:3, 1], [1.0, 1.0, 1.0])
    np.testing.assert_array_equal(res.u_con[:, 1], 5.0)


def test_torque_response_without_saturation():
    plant = P.load("M1", robot="full")

    class Step:
        def reset(self):
            pass

        def __call__(self, t, x):
            return np.array([1.0, -2.0])

    res = simulate(plant, Step(), np.zeros(4), 0.01, 1e-3, torque_response=0.25)
    expected = 1.0 - 0.75 ** np.arange(1, 12)
    np.testing.assert_allclose(res.u[:, 0], expected)
    np.testing.assert_allclose(res.u[:, 1], -2 * expected)


def test_velocity_only_delay():
    plant = P.load("M1", robot="pendubot")
    seen = []

    class Rec:
        def reset(self):
            pass

        def __call__(self, t, x):
            seen.append(x.copy())
            return np.zeros(2)

    res = simulate(plant, Rec(), [1.0, 0.0, 0.0, 0.0], 0.02, 1e-3, delay=0.005, delay_mode="vel")
    seen = np.array(seen)
    np.testing.assert_array_equal(seen[:, :2], res.x[:, :2])
    np.testing.assert_array_equal(seen[5:, 2:], res.x[:-5, 2:])


def test_measurement_noise_statistics():
    plant = P.load("M1", robot="pendubot")

    class Zero:
        def reset(self):
            pass

        def __call__(self, t, x):
            return np.zeros(2)

    res = simulate(plant, Zero(), np.zeros(4), 20.0, 1e-3, meas_noise=[0, 0, 0.2, 0.1], seed=1)
    noise = res.x_meas - res.x
    np.testing.assert_array_equal(noise[:, :2], 0.0)
    assert np.std(noise[:, 2]) == pytest.approx(0.2, rel=0.03)
    assert np.std(noise[:, 3]) == pytest.approx(0.1, rel=0.03)


def test_perturbation_enters_after_clipping():
    pulses = GaussianPulses([0, 1], [0.05, 0.05], [0.01, 0.01], [2.0, -3.0])
    plant = P.load("M1", robot="pendubot")
    res = simulate(plant, LQRController(plant), NEAR_TOP[0], 0.1, 1e-3, perturbation=pulses)
    np.testing.assert_allclose(res.u_pert, pulses(res.t))
    assert res.u_pert[50, 1] == pytest.approx(-3.0)


@pytest.mark.parametrize("robot,passive", [("acrobot", 0), ("pendubot", 1)])
def test_perturbation_acts_on_the_passive_joint(robot, passive):
    # SPEC 3: the external torque is added after the D matrix, on both joints; from rest it
    # moves the passive joint exactly as it moves that joint of the fully actuated model
    pulse = GaussianPulses([passive], [0.3], [0.05], [3.0])
    plant = P.load("M1", robot=robot)
    full = dataclasses.replace(plant, actuation=Actuation.FULL)
    res = simulate(plant, ZeroTorque(), np.zeros(4), 1.0, 1e-3, perturbation=pulse)
    ref = simulate(full, ZeroTorque(), np.zeros(4), 1.0, 1e-3, perturbation=pulse)
    assert np.max(np.abs(res.x[:, passive])) > 0.1
    np.testing.assert_array_equal(res.x, ref.x)
    np.testing.assert_array_equal(res.u, 0.0)  # the motor torque stays zero


def test_random_perturbation_profile_respects_protocol():
    rng = np.random.default_rng(0)
    prof = GaussianPulses.random(rng, 10.0)
    for j in (0, 1):
        t0 = np.sort(prof.t0[prof.joint == j])
        assert t0.size == 3 and np.all(np.diff(t0) >= 1.0)
    assert np.all((prof.s >= 0.05) & (prof.s <= 0.1))
    assert np.all((np.abs(prof.a) >= 0.5) & (np.abs(prof.a) <= 5.0))
    again = GaussianPulses.random(np.random.default_rng(0), 10.0)
    np.testing.assert_array_equal(prof.a, again.a)


def test_control_period_holds_torque():
    plant = P.load("M2", robot="pendubot")
    ctrl = PythonOnly(LQRController(plant))
    res = simulate(plant, ctrl, NEAR_TOP[0], 1.0, 1e-3, control_dt=5e-3)
    assert ctrl.calls == 201
    assert np.all(res.u[0:5, 0] == res.u[0, 0]) and res.u[5, 0] != res.u[0, 0]


def test_csv_round_trip(tmp_path):
    plant = P.load("M1", robot="pendubot")
    res = simulate(plant, LQRController(plant), NEAR_TOP[0], 0.5, 1e-3, seed=1,
                   meas_noise=[0, 0, 0.01, 0.01])
    back = SimResult.from_csv(res.to_csv(tmp_path / "r.csv"))
    for name in ("t", "x", "u", "u_con", "x_meas", "x_est"):
        np.testing.assert_array_equal(getattr(back, name), getattr(res, name))


@pytest.mark.parametrize("kwargs,match", [
    (dict(dt=0.0), "dt must be a positive"),
    (dict(dt=-1e-3), "dt must be a positive"),
    (dict(t_final=float("nan")), "t_final must be a positive"),
    (dict(control_dt=1.5e-3), "whole multiple of dt"),
    (dict(t_final=1.0005, dt=1e-3), "whole multiple of dt"),
    (dict(integrator="rk45"), "unknown integrator"),
    (dict(delay=-0.1), "delay must be"),
    (dict(torque_response=0.0), "torque_response must be positive"),
    (dict(meas_noise=[1, 2]), "meas_noise must be"),
    (dict(delay_mode="pos"), "delay_mode"),
    (dict(speed_of_light=1.0), "unknown simulation options"),
])
def test_nonsensical_options_are_refused(kwargs, match):
    plant = P.load("M1", robot="pendubot")
    args = dict(t_final=1.0, dt=1e-3) | kwargs
    with pytest.raises(OptionError, match=match):
        simulate(plant, LQRController(plant), NEAR_TOP[0], args.pop("t_final"), args.pop("dt"),
                 **args)


def test_bad_initial_state():
    plant = P.load("M1", robot="pendubot")
    with pytest.raises(ShapeError):
        simulate(plant, LQRController(plant), [0, 0, 0], 1.0, 1e-3)
    with pytest.raises(OptionError, match="x0 must be finite"):
        simulate(plant, LQRController(plant), [0, np.nan, 0, 0], 1.0, 1e-3)


def test_controller_failure_mid_run_keeps_the_partial_run():
    plant = P.load("M1", robot="pendubot")

    class Fails:
        def reset(self):
            pass

        def __call__(self, t, x):
            if t >= 0.5:
                raise RuntimeError("solver exploded")
            return np.zeros(2)

    with pytest.raises(SimulationError, match="failed at t = 0.5 s: RuntimeError: solver") as e:
        simulate(plant, Fails(), np.zeros(4), 1.0, 1e-3)
    assert len(e.value.partial.t) == 500 and e.value.partial.t[-1] == pytest.approx(0.499)


@pytest.mark.parametrize("output,match", [(np.array([np.nan, 0.0]), "non-finite torque"),
                                          (np.zeros(3), "shape"), ("abc", "not a torque")])
def test_bad_controller_output(output, match):
    plant = P.load("M1", robot="pendubot")

    class Bad:
        def reset(self):
            pass

        def __call__(self, t, x):
            return output if t > 0.1 else np.zeros(2)

    with pytest.raises(SimulationError, match=match) as e:
        simulate(plant, Bad(), np.zeros(4), 1.0, 1e-3)
    assert np.all(np.isfinite(e.value.partial.x))


def test_divergence_is_reported_not_returned_as_nan():
    plant = P.load("M1", robot="full")

    class Huge:
        def reset(self):
            pass

        def __call__(self, t, x):
            return np.array([1e200, -1e200])

    with pytest.raises(SimulationError, match="diverged"):
        simulate(plant.replace(tl1=1e300, tl2=1e300), Huge(), np.zeros(4), 1.0, 0.05,
                 integrator="euler")


def test_a_controller_for_the_other_robot_is_refused_as_on_the_rig():
    acrobot, pendubot = (P.load("M1.1", robot=r) for r in ("acrobot", "pendubot"))
    with pytest.raises(OptionError, match="designed for the acrobot, but the plant is set up "
                                          "as pendubot"):
        simulate(pendubot, LQRController(acrobot), [np.pi, 0, 0, 0], 0.01, 0.001)
    with pytest.raises(OptionError, match="must be callable"):
        simulate(pendubot, "lqr", [np.pi, 0, 0, 0], 0.01, 0.001)
