import numpy as np
import pytest

from pendulab import sysid
from pendulab.dynamics import inverse_dynamics
from pendulab.errors import OptionError
from pendulab.io import read_csv


def test_at_rest_trajectories_start_and_end_at_rest():
    coeffs = np.random.default_rng(0).standard_normal((2, 8))
    traj = sysid.FourierTrajectory.at_rest(8.0, coeffs, start=(0.2, -0.1))
    for t in (0.0, 8.0, 16.0):
        q, dq, ddq = traj.evaluate([t])
        np.testing.assert_allclose(q[0], [0.2, -0.1], atol=1e-12)
        np.testing.assert_allclose(dq[0], 0.0, atol=1e-12)
        np.testing.assert_allclose(ddq[0], 0.0, atol=1e-12)
    assert traj.harmonics == 5
    np.testing.assert_allclose(traj.frequencies, np.arange(1, 6) / 8.0)


def test_derivatives_are_consistent():
    traj = sysid.FourierTrajectory.at_rest(5.0, np.random.default_rng(1).standard_normal((2, 6)))
    t = np.linspace(0, 5, 20001)
    q, dq, ddq = traj.evaluate(t)
    np.testing.assert_allclose(np.gradient(q, t, axis=0)[1:-1], dq[1:-1], atol=1e-5)
    np.testing.assert_allclose(np.gradient(dq, t, axis=0)[1:-1], ddq[1:-1], atol=1e-4)


def test_design_respects_the_limits_and_is_reproducible(m1, excitation, reference_design):
    traj = excitation.trajectory
    t = np.linspace(0, traj.period, 5001)
    q, dq, ddq = traj.evaluate(t)
    tau = inverse_dynamics(m1, np.hstack([q, dq]), ddq)
    lim = excitation.limits
    assert np.all(np.abs(q).max(axis=0) <= np.array(lim["q"]) * (1 + 1e-3))
    assert np.all(np.abs(dq).max(axis=0) <= np.array(lim["dq"]) * (1 + 1e-3))
    assert np.all(np.abs(tau).max(axis=0) <= np.array(lim["tau"]) * (1 + 1e-3))
    assert lim["tau"] == [3.0, 3.0]  # half of M1's 6 N m
    # it uses the room it has (the default criterion rewards large excitation): some
    # limit of each joint is nearly reached
    use = np.max([np.abs(a).max(axis=0) / np.array(lim[k]) for a, k in
                  ((q, "q"), (dq, "dq"), (tau, "tau"))], axis=0)
    assert np.all(use > 0.9), use
    assert excitation.history[-1] == pytest.approx(excitation.objective)
    assert excitation.objective < excitation.history[0] - 0.5  # improves by > 3x
    # the stored reference is this design on another machine: the optimiser may end in
    # another local minimum, but its best of 3 starts is as good within 0.1 decades
    # (one forward-difference start ended at 10^3.46 against the reference's 10^2.71)
    assert excitation.objective < reference_design["objective"] + 0.1
    assert excitation.condition_number < 10
    again = sysid.design_excitation(m1, period=10.0, harmonics=5, seed=0)
    np.testing.assert_array_equal(again.trajectory.a, traj.a)
    np.testing.assert_array_equal(again.trajectory.b, traj.b)


def test_reference_excitation_is_a_valid_design(m1, reference, reference_design):
    # the stored coefficients of the fit tests meet the limits they were designed for
    t = np.linspace(0, reference.period, 5001)
    q, dq, ddq = reference.evaluate(t)
    tau = inverse_dynamics(m1, np.hstack([q, dq]), ddq)
    for a, k in ((q, "q"), (dq, "dq"), (tau, "tau")):
        assert np.all(np.abs(a).max(axis=0) <= np.array(reference_design["limits"][k]) * 1.001)
    for t_rest in (0.0, reference.period):
        q0, dq0, ddq0 = reference.evaluate([t_rest])
        np.testing.assert_allclose(np.hstack([q0[0], dq0[0], ddq0[0]]), 0.0, atol=1e-12)


def test_design_is_seeded(m1):
    a, b, c = (sysid.design_excitation(m1, period=4.0, harmonics=3, seed=s, maxiter=10)
               for s in (7, 7, 8))
    np.testing.assert_array_equal(a.trajectory.a, b.trajectory.a)
    assert not np.array_equal(a.trajectory.a, c.trajectory.a)
    assert a.seed == 7 and a.starts == 3 and a.to_dict()["starts"] == 3


def test_more_starts_never_give_a_worse_design(m1):
    # the starts are drawn one after the other from the seed: starts=1 is the first of 3
    one, three = (sysid.design_excitation(m1, period=4.0, harmonics=3, seed=2, maxiter=15,
                                          starts=n) for n in (1, 3))
    assert three.objective <= one.objective
    for bad in (0, 101, 1.5):
        with pytest.raises(OptionError, match="starts must be an integer >= 1 and <= 100"):
            sysid.design_excitation(m1, starts=bad)


def test_condition_criterion_and_options(m1):
    d = sysid.design_excitation(m1, period=6.0, harmonics=3, criterion="condition",
                                free=["m1r1", "m2r2", "I1", "I2"], q_max=1.0, dq_max=4.0,
                                tau_max=(2.0, 1.0), seed=3, maxiter=30)
    assert d.criterion == "condition" and d.free == ("m1r1", "m2r2", "I1", "I2")
    assert d.condition_number == pytest.approx(10 ** d.objective, rel=1e-6)
    assert np.all(np.array(d.peaks["tau"]) <= np.array([2.0, 1.0]) * (1 + 1e-3))
    summary = d.to_dict()
    back = sysid.FourierTrajectory.from_dict(summary["trajectory"])
    np.testing.assert_array_equal(back.b, d.trajectory.b)


@pytest.mark.parametrize("kwargs,match", [
    ({"harmonics": 1}, "harmonics must be an integer >= 2"),
    ({"q_max": -1.0}, "q_max must be positive"),
    ({"start": (2.0, 0.0)}, "start .* must lie inside q_max"),
    ({"criterion": "dopt"}, "criterion must be one of"),
    ({"free": ["m3"]}, "unknown free parameters"),
])
def test_bad_design_options(m1, kwargs, match):
    with pytest.raises(OptionError, match=match):
        sysid.design_excitation(m1, **kwargs)


def test_trajectory_csv_has_pos_vel_acc_tau(tmp_path, m1, reference):
    path = reference.to_csv(tmp_path / "exc.csv", m1, dt=0.01, duration=20.0)
    cols = read_csv(path)
    assert list(cols) == ["time", "pos1", "pos2", "vel1", "vel2", "tau1", "tau2", "acc1", "acc2"]
    assert cols["time"][-1] == pytest.approx(20.0)
    x = np.column_stack([cols[k] for k in ("pos1", "pos2", "vel1", "vel2")])
    acc = np.column_stack([cols["acc1"], cols["acc2"]])
    np.testing.assert_allclose(np.column_stack([cols["tau1"], cols["tau2"]]),
                               inverse_dynamics(m1, x, acc), atol=1e-12)
