"""library-tvlqr: the plan library's lookup (the nearest knot, as a brute-force search finds
it; weighted by the plans' time not "up"), the mirror images, and the closed loop joining
precomputed plans from reset states."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab.benchmark.scores import is_up
from pendulab.control.library import mirror, reset_ends, time_down
from pendulab.control.registry import controller_record
from pendulab.dynamics.angles import UPRIGHT, state_error
from pendulab.errors import OptionError
from pendulab.params import load
from pendulab.sim import simulate
from pendulab.trajopt import Trajectory

#: a small library: the v3 reset's ends from the upright towards a 3 x 3 grid of targets
GRID = 3
#: a plan can be joined at every STRIDE-th knot and at its last
STRIDE = 3


def design_model(robot: str):
    """The leaderboards' plant and design model."""
    return load("design_C.1/model_1.1", robot=robot, torque_limit=6.0)


@pytest.fixture(scope="module")
def acrobot_library():
    """The shipped record's settings on a small library (no upright starts)."""
    return controller_record("library-tvlqr").build(design_model("acrobot"), grid=GRID,
                                                    stride=STRIDE, min_left=0.0,
                                                    upright_speeds=())


def test_reset_ends_cover_the_half_grid_and_move():
    ends = reset_ends(design_model("acrobot"), 4)
    assert ends.shape == (10, 4)  # 4 self-mirrored targets + half of the other 12
    assert np.max(np.abs(ends[:, 2:])) > 1.0  # the reset leaves the pendulum moving


def test_nearest_knot_is_the_brute_force_one(acrobot_library):
    lib = acrobot_library.library
    rng = np.random.default_rng(3)
    for x in np.c_[rng.uniform(-np.pi, np.pi, (20, 2)), rng.normal(0, 3, (20, 2))]:
        costs = [(plan.cost_to_go(float(plan.nominal.t[k]), x), p, k)
                 for p, plan in enumerate(lib.plans) for k in range(plan.nominal.n)
                 if k % STRIDE == 0 or k == plan.nominal.n - 1]
        best = min(costs)
        p, k, d = lib.nearest(x)
        assert (p, k) == best[1:]
        assert d == pytest.approx(best[0], rel=1e-12)


def test_mirror_is_a_swing_up_of_the_mirrored_start(acrobot_library):
    """The model is symmetric about the vertical: the mirrored plan is dynamically feasible."""
    design = acrobot_library.params
    plan = acrobot_library.library.plans[0].nominal
    twin = mirror(plan)
    res = simulate(design, lambda t, x: twin.U[min(twin.index(t), twin.t.size - 1)], twin.X[0],
                   0.2, twin.dt)
    assert np.allclose(res.x, twin.X[:res.x.shape[0]], atol=1e-6)
    assert np.all(np.abs(state_error(twin.X[-1], UPRIGHT)) < 0.2)


def test_recovers_from_reset_states_without_planning(acrobot_library):
    """From a reset's end and a state off it, it swings up and balances; lookups are cheap.

    (From this small library not every reset's end recovers: v3 runs on the shipped library
    measure that, docs/control.md.)
    """
    ctrl = acrobot_library
    design = ctrl.params
    end = reset_ends(design, GRID)[1]
    for x0 in (end, end + np.array([0.05, -0.05, 0.3, -0.3])):
        ctrl.reset()
        res = simulate(design, ctrl, x0, 4.0, 0.002)
        assert np.all(is_up(res.x[-250:], design.l1, design.l2)), x0
        assert np.max(np.abs(res.u_con)) <= 6.0
    assert max(ctrl.planning_times) < 0.05  # a lookup, not an iLQR


def test_record_builds_and_refuses_bad_options():
    record = controller_record("library-tvlqr")
    assert "library_tvlqr" in record.presets
    with pytest.raises(OptionError, match="library-tvlqr is for the acrobot or the pendubot"):
        record.build(load("design_C.1/model_1.1", robot="full"))
    with pytest.raises(OptionError, match="grid"):
        record.build(design_model("acrobot"), grid=0)


def test_time_down_counts_the_plans_steps_not_up_after_each_knot():
    """Each later knot not up counts its step (as the board's uptime); a plan that ends not
    up is charged miss more."""
    design = design_model("acrobot")
    down, top = np.zeros(4), np.array([np.pi, 0.0, 0.0, 0.0])
    assert np.all(is_up(top, design.l1, design.l2)) and not np.any(is_up(down, design.l1,
                                                                        design.l2))
    t = 0.1 * np.arange(6)
    ends_down = Trajectory(t=t, X=np.array([down, down, top, top, down, down]),
                           U=np.zeros((6, 2)))
    assert time_down(ends_down, design.l1, design.l2, miss=1.0) == pytest.approx(
        [1.3, 1.2, 1.2, 1.2, 1.1, 1.0])
    ends_up = Trajectory(t=t[:5], X=np.array([down, top, down, top, top]), U=np.zeros((5, 2)))
    assert time_down(ends_up, design.l1, design.l2, miss=1.0) == pytest.approx(
        [0.1, 0.1, 0.0, 0.0, 0.0])


def test_time_weighted_lookup_is_the_brute_force_one_and_prefers_fast_plans(acrobot_library):
    """With time_weight w a lookup takes argmin of e' S_k e + w time_down_k; its knot's plan
    never loses more uptime than the nearest knot's, nor is it nearer."""
    w = 5.0
    ctrl = controller_record("library-tvlqr").build(design_model("acrobot"), grid=GRID,
                                                    stride=STRIDE, min_left=0.0,
                                                    upright_speeds=(), time_weight=w)
    lib, near = ctrl.library, acrobot_library.library
    assert lib.bias == pytest.approx(w * lib.time_down)
    assert np.any(lib.time_down > 0) and np.all(lib.time_down >= 0)
    rng = np.random.default_rng(4)
    moved = 0
    for x in np.c_[rng.uniform(-np.pi, np.pi, (20, 2)), rng.normal(0, 3, (20, 2))]:
        scores = [(plan.cost_to_go(float(plan.nominal.t[k]), x) + w * t_down, p, k)
                  for p, plan in enumerate(lib.plans)
                  for k, t_down in zip(range(plan.nominal.n),
                                     time_down(plan.nominal, ctrl.params.l1, ctrl.params.l2))
                  if k % STRIDE == 0 or k == plan.nominal.n - 1]
        best = min(scores)
        p, k, score = lib.nearest(x)
        assert (p, k) == best[1:]
        assert score == pytest.approx(best[0], rel=1e-12)
        p0, k0, d0 = near.nearest(x)
        m = np.flatnonzero((lib.plan_of == p) & (lib.knot_of == k))[0]
        m0 = np.flatnonzero((near.plan_of == p0) & (near.knot_of == k0))[0]
        assert lib.time_down[m] <= near.time_down[m0] + 1e-12
        assert score - lib.bias[m] >= d0 - 1e-9
        moved += (p, k) != (p0, k0)
    assert moved > 0  # the weight changes some lookups


def test_time_weight_must_be_a_non_negative_number():
    with pytest.raises(OptionError, match="time_weight"):
        controller_record("library-tvlqr").build(design_model("acrobot"), grid=GRID,
                                                 stride=STRIDE, upright_speeds=(),
                                                 time_weight=-1.0)
