"""The delay predictor: the delay identified online, the prediction, the delayed balance."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab import params as P
from pendulab.control.fast_swingup import FastSwingup
from pendulab.control.lqr import LQRController
from pendulab.control.predictor import DelayPredictor
from pendulab.dynamics.angles import UPRIGHT, state_error
from pendulab.errors import OptionError
from pendulab.sim import simulate

DT = 0.002
NEAR_TOP = np.array([np.pi + 0.1, -0.1, 0.0, 0.0])


@pytest.fixture(scope="module")
def pendubot():
    return P.load("design_C.1/model_1.1", robot="pendubot")


def _lqr(params):
    """robust-tvlqr's stiff balancing LQR (it falls from about 20 ms of delay on)."""
    return FastSwingup.from_preset("pendubot", "robust_tvlqr").lqr(params)


class _Seen(LQRController):
    """The LQR, recording the states it is called with."""

    def reset(self):
        self.seen = []

    def __call__(self, t, x):
        self.seen.append(np.array(x))
        return super().__call__(t, x)


@pytest.mark.parametrize("delay", [0.0, 0.01, 0.03])
def test_prediction_is_the_present_state_of_the_delayed_plant(pendubot, delay):
    # the plant is the design model: over the identified delay the model integrated with the
    # stored commands is the state the plant is in now, not the one the reading shows
    inner = _Seen(pendubot, Q=(0.97, 0.93, 0.65, 0.43), R=0.0107)
    pred = DelayPredictor(inner, pendubot, DT, 0.04)
    run = simulate(pendubot, pred, NEAR_TOP, 1.0, DT, delay=delay, compiled=False)
    assert pred.delay == pytest.approx(delay)
    k = int(round(delay / DT))
    seen = np.array(inner.seen)
    start = k + 10  # the delay shows once the commands change, a few steps after the start
    np.testing.assert_allclose(seen[start:], run.x[start:seen.shape[0]], atol=1e-9)
    if k:  # and the reading is not: the prediction did the work
        assert np.max(np.abs(run.x_meas[start:seen.shape[0]] - run.x[start:seen.shape[0]])) > 1e-3


@pytest.mark.parametrize("delay", [0.02, 0.04])
def test_balance_on_a_delayed_plant_holds_only_with_the_predictor(pendubot, delay):
    def final_error(ctrl, compiled):
        run = simulate(pendubot, ctrl, NEAR_TOP, 3.0, DT, delay=delay, compiled=compiled)
        return np.max(np.abs(state_error(run.x[-1], UPRIGHT))), run

    plain, _ = final_error(_lqr(pendubot), True)
    assert plain > 0.3  # the stiff LQR alone loses the upright
    runs = []
    for compiled in (False, True):
        pred = DelayPredictor(_lqr(pendubot), pendubot, DT, 0.04)
        err, run = final_error(pred, compiled)
        assert err < 0.02
        assert pred.delay == pytest.approx(delay)
        runs.append(run.x)
    # one predictor kernel for both loops (the LQR's sums differ in the last bits)
    np.testing.assert_allclose(runs[0], runs[1], atol=1e-9)


def test_no_prediction_without_a_delay_and_reset_forgets(pendubot):
    pred = DelayPredictor(_lqr(pendubot), pendubot, DT, 0.04)
    simulate(pendubot, pred, NEAR_TOP, 1.0, DT, delay=0.016, compiled=False)
    assert pred.delay == pytest.approx(0.016)
    pred.reset()
    assert pred.delay == 0.0 and pred.prediction is None
    run = simulate(pendubot, pred, NEAR_TOP, 0.5, DT, compiled=False)
    assert pred.delay == 0.0
    np.testing.assert_array_equal(pred.prediction, run.x_meas[-1])
    np.testing.assert_array_equal(pred.estimate, pred.prediction)  # no estimator inside


def test_refuses_bad_settings(pendubot):
    lqr = _lqr(pendubot)
    with pytest.raises(OptionError, match="largest delay"):
        DelayPredictor(lqr, pendubot, DT, -0.01)
    with pytest.raises(OptionError, match="ratio"):
        DelayPredictor(lqr, pendubot, DT, 0.04, ratio=0.0)
    with pytest.raises(OptionError, match="dt"):
        DelayPredictor(lqr, pendubot, 0.0, 0.04)
    with pytest.raises(OptionError, match="predictor"):
        FastSwingup.from_preset("pendubot", "robust_tvlqr", predictor=-1.0)
