"""The balancing LQR behind a velocity low-pass (``balance_filter`` of tvlqr, ilqr-riccati)."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab import params as P
from pendulab.control import make_controller
from pendulab.control.combinators import Filtered
from pendulab.control.lqr import LQRController
from pendulab.errors import OptionError
from pendulab.trajopt import Trajectory


@pytest.fixture(scope="module")
def acrobot():
    return P.load("design_C.1/model_1.0", robot="acrobot")


@pytest.fixture(scope="module")
def upright():
    """A short nominal resting at the upright (no iLQR needed)."""
    t = np.arange(5) * 0.01
    X = np.tile([np.pi, 0.0, 0.0, 0.0], (5, 1))
    return Trajectory(t, X, np.zeros((5, 2)), K=np.zeros((5, 2, 4)), k=np.zeros((5, 2)))


@pytest.mark.parametrize("name", ["tvlqr", "ilqr-riccati"])
def test_default_keeps_the_plain_lqr(name, acrobot, upright):
    ctrl = make_controller(name, acrobot, trajectory=upright)
    assert isinstance(ctrl.fallback, LQRController)


@pytest.mark.parametrize("name", ["tvlqr", "ilqr-riccati"])
def test_the_balance_sees_low_passed_velocities(name, acrobot, upright):
    a = 0.2
    plain = make_controller(name, acrobot, trajectory=upright)
    ctrl = make_controller(name, acrobot, trajectory=upright, balance_filter=a)
    assert isinstance(ctrl.fallback, Filtered)
    lqr = plain.fallback
    x0 = np.array([np.pi + 0.01, -0.02, 0.0, 0.0])
    # at the handover the filter starts at the reading: the same torque as the plain LQR
    np.testing.assert_allclose(ctrl(1.0, x0), plain(1.0, x0), atol=1e-12)
    assert ctrl.active == "fallback"
    # a velocity step reaches the LQR as a times the step; the positions pass unfiltered
    x1 = x0 + [0.003, 0.0, 0.5, -0.3]
    seen = x0 + [0.003, 0.0, a * 0.5, -a * 0.3]
    np.testing.assert_allclose(ctrl(1.002, x1), lqr(1.002, seen), atol=1e-12)
    np.testing.assert_allclose(ctrl.fallback.estimate, seen, atol=1e-12)
    # reset starts it again at the next reading
    ctrl.reset()
    ctrl(1.0, x1)
    np.testing.assert_allclose(ctrl.fallback.estimate, x1, atol=1e-12)


@pytest.mark.parametrize("bad", [0.0, 1.5, -0.2, [0.2, 0.2], "x"])
def test_bad_balance_filter_is_one_clear_error(bad, acrobot, upright):
    with pytest.raises((OptionError,), match="balance_filter"):
        make_controller("tvlqr", acrobot, trajectory=upright, balance_filter=bad)
