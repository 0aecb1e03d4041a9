import numpy as np
import pytest

from pendulab import params as P
from pendulab.benchmark import performance_criteria, score_v1, score_v2, score_v3
from pendulab.benchmark.scores import is_up
from pendulab.errors import OptionError, ShapeError
from pendulab.io import group, read_csv

SPEC_VECTOR = dict(success=True, swingup_time=4.05, energy=10.43, torque_cost=1.87,
                   torque_smoothness=0.016, velocity_cost=105.83)


def test_v2_reproduces_spec_test_vector():
    assert score_v2(SPEC_VECTOR) == pytest.approx(0.502, abs=5e-4)


def test_v2_real_normalisers_and_failure():
    real = score_v2(SPEC_VECTOR, "real")
    expected = 1 - np.mean([np.tanh(np.pi * c / n) for c, n in
                            zip((4.05, 10.43, 1.87, 0.016, 105.83), (20, 60, 100, 4, 400))])
    assert real == pytest.approx(expected)
    assert score_v2(dict(SPEC_VECTOR, success=False)) == 0.0
    with pytest.raises(OptionError):
        score_v2(SPEC_VECTOR, "lab")


def _hand_run():
    """A 1 s run at 10 Hz, up from t = 0.6 s, with simple torques."""
    t = np.linspace(0.0, 1.0, 11)
    x = np.zeros((11, 4))
    x[6:, 0] = np.pi  # up from sample 6
    x[:, 2] = 2.0  # dq1
    x[:, 1] = 0.1 * np.arange(11)  # q2 ramps: dq2_step = 0.1
    x[6:, 1] = 0.0
    u = np.zeros((11, 2))
    u[:, 1] = np.where(np.arange(11) % 2 == 0, 1.0, -1.0)
    return t, x, u


def test_criteria_by_hand():
    t, x, u = _hand_run()
    c = performance_criteria(t, x, u, l1=0.2, l2=0.3, t_planned=1.0)
    assert c.success and c.swingup_time == pytest.approx(0.6)
    # energy: sum |dq_step u| over joints: joint 2 moves 0.1 per step for 5 steps, |u| = 1
    dq2 = np.abs(np.diff(x[:, 1]))
    assert c.energy == pytest.approx(np.sum(dq2 * 1.0))
    assert c.max_torque == 1.0
    assert c.integrated_torque == pytest.approx(10 * 0.1 * 1.0)
    assert c.torque_cost == pytest.approx(10 * 0.1 * 1.0)
    assert c.torque_smoothness == pytest.approx(np.std(np.diff(u[:, 1])))
    assert c.velocity_cost == pytest.approx(10 * 0.1 * 4.0)
    assert c.uptime == pytest.approx(0.4)  # samples 6..9 each count 0.1 s
    assert score_v1(c) == pytest.approx(1 - (0.2 * 0.6 / 10 + 0.1 * 1 / 6 + 0.1 * c.energy / 100
                                             + 0.1 * 1 / 60 + 0.1 * 1 / 360
                                             + 0.2 * c.torque_smoothness / 12 + 0.2 * 4 / 1000))


def test_success_needs_to_stay_up_and_full_length():
    t, x, u = _hand_run()
    x2 = x.copy()
    x2[-1, 0] = 0.0
    assert not performance_criteria(t, x2, u, 0.2, 0.3).success
    assert not performance_criteria(t, x, u, 0.2, 0.3, t_planned=2.0).success
    assert score_v1(performance_criteria(t, x2, u, 0.2, 0.3)) == 0.0


def test_is_up_threshold():
    assert is_up(np.array([np.pi, 0.0]), 0.2, 0.3)
    assert not is_up(np.array([np.pi - 0.6, 0.0]), 0.2, 0.3)


def test_v3():
    assert score_v3(30.0, 60.0) == 0.5


def test_bad_runs():
    with pytest.raises(ShapeError):
        performance_criteria([0.0, 1.0], np.zeros((3, 4)), np.zeros((2, 2)), 0.2, 0.3)
    with pytest.raises(ShapeError, match="increase"):
        performance_criteria([0.0, 0.0], np.zeros((2, 4)), np.zeros((2, 2)), 0.2, 0.3)


def test_real_acrobot_experiment_with_real_normalisers(shared_data):
    cols = read_csv(shared_data / "experiments/acrobot_real_hardware_v2/experiment01.csv")
    p = P.load("design_C.1/model_1.0")
    t, x, u = cols["time"], group(cols, "x_meas"), group(cols, "tau_con")
    c = performance_criteria(t, x, u, p.l1, p.l2, t_planned=10.0)
    assert c.success
    assert 3.0 < c.swingup_time < 5.0  # the recorded swing-up finishes after about 4 s
    assert c.duration == pytest.approx(10.0, abs=0.01)
    assert c.max_torque < 6.0
    # independent recomputation of two criteria with non-uniform steps
    dt = np.diff(t)
    assert c.velocity_cost == pytest.approx(np.sum((x[:-1, 2] ** 2 + x[:-1, 3] ** 2) * dt))
    assert c.energy == pytest.approx(np.sum(np.abs(np.diff(x[:, :2], axis=0) * u[:-1])))
    s = score_v2(c, "real")
    assert 0.5 < s < 0.7
    assert score_v2(c, "real") > score_v2(c, "simulation")  # looser smoothness/torque norms


def test_v3_run_resets_apart_seeded_and_scored_by_uptime():
    from pendulab.benchmark.performance import run_v3
    from pendulab.control.builtin import ZeroTorque

    runs = [run_v3(ZeroTorque(), "pendubot", seed=s, protocol="v3-pd", t_final=6.0,
                   n_resets=10) for s in (1, 1, 2)]
    a, b, c = runs
    starts = a["reset_times"]
    assert len(starts) == 10 and starts[0] >= 0.2 and starts[-1] + 0.4 <= 6.0 + 1e-9
    assert np.all(np.diff(starts) > 0.4 - 1e-9)  # a controller slot between any two resets
    np.testing.assert_array_equal(a["result"].x, b["result"].x)  # same seed, same run
    assert not np.array_equal(a["result"].x, c["result"].x)
    run = a["result"]
    assert run.t[-1] == pytest.approx(6.0)
    resetting = np.zeros(run.t.size, bool)
    for s in starts:
        resetting |= (run.t > s - 1e-9) & (run.t < s + 0.2 - 1e-9)
    assert np.all(run.u[~resetting] == 0.0)  # the zero controller between resets
    assert np.all(np.abs(run.u[resetting]).max(axis=0) > 0.0)  # the PD drives both joints
    assert a["score_v3"] == pytest.approx(a["criteria"]["uptime"] / 6.0)


def test_v3_resets_that_cannot_be_spaced_are_refused():
    from pendulab.benchmark.performance import _reset_times

    rng = np.random.default_rng(0)
    assert len(_reset_times(rng, 6.0, 14, 0.2)) == 14  # 29 slots after the first: just fits
    with pytest.raises(OptionError, match="do not fit"):
        _reset_times(rng, 6.0, 15, 0.2)
