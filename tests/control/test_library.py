"""library-tvlqr: the plan library's lookup (the nearest knot, as a brute-force search finds
it), the mirror images, and the closed loop joining precomputed plans from reset states."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab.benchmark.scores import is_up
from pendulab.control.library import mirror, reset_ends
from pendulab.control.registry import controller_record
from pendulab.dynamics.angles import UPRIGHT, state_error
from pendulab.errors import OptionError
from pendulab.params import load
from pendulab.sim import simulate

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
