"""library-rti: the joined plans tracked by a real-time-iteration iLQR-MPC.

Closed loop from reset states, the per-call iteration bound, seeded reproducibility of the
v3 run, and the MPC's plan swap (``ILQRMPCController.track``) against a fresh controller."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab.benchmark.performance import run_v3
from pendulab.benchmark.scores import is_up
from pendulab.control.ilqr_mpc import ILQRMPCController
from pendulab.control.library import reset_ends
from pendulab.control.registry import controller_record
from pendulab.errors import OptionError
from pendulab.params import load
from pendulab.sim import simulate
from pendulab.trajopt.problem import QuadraticCost

#: a small library (as tests/control/test_library.py's): a 3 x 3 grid of reset targets
SMALL = {"grid": 3, "stride": 3, "min_left": 0.0, "upright_speeds": ()}


def design_model(robot: str):
    """The leaderboards' plant and design model."""
    return load("design_C.1/model_1.1", robot=robot, torque_limit=6.0)


@pytest.fixture(scope="module")
def acrobot_rti():
    """The shipped record's settings on a small library, two iterations per call at most."""
    return controller_record("library-rti").build(design_model("acrobot"), max_iter=2,
                                                  **SMALL)


def test_swings_up_from_reset_states_within_the_iteration_bound(acrobot_rti, monkeypatch):
    ctrl = acrobot_rti

    def no_solve(*args, **kwargs):
        raise AssertionError("library-rti planned with an iLQR solve inside the control call")

    monkeypatch.setattr("pendulab.control.replan.ilqr", no_solve)  # lookups only
    design = ctrl.params
    end = reset_ends(design, SMALL["grid"])[1]
    for x0 in (end, end + np.array([0.05, -0.05, 0.3, -0.3])):
        ctrl.reset()
        before = sum(ctrl.iterations)
        res = simulate(design, ctrl, x0, 4.0, 0.002)
        assert np.all(is_up(res.x[-250:], design.l1, design.l2)), x0
        assert np.max(np.abs(res.u_con)) <= 6.0
        assert sum(ctrl.iterations) > before + 50  # the MPC flew the swing-up
    assert len(ctrl.iterations) == 3  # counts of 0, 1 and 2 iterations: none more
    assert ctrl.iterations[2] > 0  # the bound is reached, not just never needed


def test_one_iteration_per_call():
    """RTI proper: one iLQR iteration per control call, no more (``iterations[n]`` counts
    the calls that did ``n``; a call doing more would fall outside the list)."""
    ctrl = controller_record("library-rti").build(design_model("pendubot"), max_iter=1,
                                                  **SMALL)
    design = ctrl.params
    ctrl.reset()
    res = simulate(design, ctrl, reset_ends(design, SMALL["grid"])[2], 3.0, 0.002)
    assert ctrl.rti.max_iter == 1 and len(ctrl.iterations) == 2
    assert ctrl.iterations[1] > 100
    assert ctrl.mpc.last_iterations <= 1
    assert np.all(is_up(res.x[-250:], design.l1, design.l2))


def test_v3_run_is_seeded(acrobot_rti):
    first = run_v3(acrobot_rti, "acrobot", seed=4, t_final=4.0, n_resets=2)
    again = run_v3(acrobot_rti, "acrobot", seed=4, t_final=4.0, n_resets=2)
    other = run_v3(acrobot_rti, "acrobot", seed=5, t_final=4.0, n_resets=2)
    assert np.array_equal(first["result"].x, again["result"].x)
    assert first["score"] == again["score"]
    assert not np.array_equal(first["result"].x, other["result"].x)


def test_track_swaps_the_nominal_as_a_fresh_controller_has_it(acrobot_rti):
    """An MPC given a plan by track() computes what one built on that plan computes."""
    design = acrobot_rti.params
    plans = acrobot_rti.library.plans
    by_length = sorted((p.nominal for p in plans), key=lambda nom: nom.n)
    a, b = by_length[-1], by_length[0]  # the longest, swapped into a buffer of the shortest
    cost = QuadraticCost.from_weights((1.0, 1.0, 0.1, 0.1), 0.5, (10.0, 10.0, 1.0, 1.0),
                                      selection=design.selection)
    kw = dict(cost=cost, N=50, dt=0.002, options=acrobot_rti.rti)
    fresh = ILQRMPCController(design, a, **kw)
    swapped = ILQRMPCController(design, b, capacity=a.n, **kw)
    t_start = 3.0  # the plan's time 0 at 3 s: the swapped controller runs 3 s later
    swapped.track(a, t_start, t_start)
    x = a.X[0] + np.array([0.02, -0.03, 0.1, 0.0])
    for k in range(60):
        u = fresh(0.002 * k, x)
        assert np.allclose(swapped(t_start + 0.002 * k, x), u, atol=1e-9), k
        x = simulate(design, lambda t, y, u=u: u, x, 0.002, 0.002).x[-1]
    with pytest.raises(OptionError, match="capacity"):
        ILQRMPCController(design, b, **kw).track(a, 0.0, 0.0)


def test_record_refuses_bad_options():
    record = controller_record("library-rti")
    assert "library_rti" in record.presets
    with pytest.raises(OptionError, match="library-rti is for the acrobot or the pendubot"):
        record.build(load("design_C.1/model_1.1", robot="full"))
    with pytest.raises(OptionError, match="max_iter"):
        record.build(design_model("acrobot"), max_iter=0, **SMALL)
    with pytest.raises(OptionError, match="horizon N"):
        record.build(design_model("acrobot"), N=1, **SMALL)
    with pytest.raises(OptionError, match="rest_tolerance"):
        record.build(design_model("acrobot"), rest_tolerance=[0.05, -1.0, 0.5, 0.5], **SMALL)


def test_rig_rest_tolerance_recognises_the_noisy_hanging_rest(acrobot_rti):
    """A hanging reading with the rig's velocity noise: the simulation's tolerance looks up
    a library plan, the rig's (library-rti's rig settings) flies fast-tvlqr's nominal."""
    record = controller_record("library-rti")
    assert record.rig.estimator_for("acrobot") == "kalman"
    tolerance = record.rig.options_for("acrobot")["rest_tolerance"]
    reading = np.array([0.0, 0.0, 0.065, -0.047])  # 1.3 and 0.9 of the 0.05 rad/s noise
    acrobot_rti.reset()
    acrobot_rti(0.0, reading)
    assert not acrobot_rti._from_rest
    rig = record.build(design_model("acrobot"), rest_tolerance=tolerance, **SMALL)
    u = rig(0.0, reading)
    assert rig._from_rest and np.array_equal(u, rig._rest_plan()(0.0, reading))


def test_balancing_lqr_weights_are_options():
    """``lqr_Q`` / ``lqr_R`` set the balancing LQR (and its cost-to-go, the MPC's top cost)."""
    from pendulab.control.lqr import LQRController

    design = design_model("pendubot")
    Q, R = [0.97, 0.93, 0.65, 0.43], 0.0107
    rti = controller_record("library-rti").build(design, lqr_Q=Q, lqr_R=R, **SMALL)
    shipped = controller_record("library-rti").build(design, **SMALL)
    assert np.allclose(rti.lqr.S, LQRController(design, Q=Q, R=R).S)
    assert not np.allclose(rti.lqr.S, shipped.lqr.S)


def test_lookup_time_weight_is_the_presets_and_an_option(acrobot_rti):
    """library-rti's lookups weigh the plans' time not "up" by its preset's time_weight."""
    from pendulab.control.combinators import load_preset

    weight = float(load_preset("library_rti", "acrobot")["time_weight"])
    assert weight > 0
    lib = acrobot_rti.library
    assert lib.bias == pytest.approx(weight * lib.time_down)
    nearest = controller_record("library-rti").build(design_model("acrobot"), time_weight=0.0,
                                                     **SMALL)
    assert not np.any(nearest.library.bias)
