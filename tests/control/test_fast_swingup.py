"""fast-tvlqr: its presets load, it swings up and balances both robots on the leaderboards'
plant (design_C.1/model_1.1, 6 N m) with a spike-free handover."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab.control.fast_swingup import FastSwingup
from pendulab.control.registry import controller_record
from pendulab.dynamics.angles import UPRIGHT, state_error
from pendulab.errors import OptionError
from pendulab.params import load
from pendulab.sim import SimEffects, simulate

ROBOTS = ("acrobot", "pendubot")


def design_model(robot: str):
    """The leaderboards' plant and design model."""
    return load("design_C.1/model_1.1", robot=robot, torque_limit=6.0)


@pytest.mark.parametrize("robot", ROBOTS)
def test_preset_loads_and_options_override_it(robot):
    record = controller_record("fast-tvlqr")
    assert record.presets == ("fast_tvlqr",) and record.timing.dt == 0.002
    swingup = FastSwingup.from_preset(robot)
    assert 0.5 < swingup.horizon < 3.0 and len(swingup.Q) == len(swingup.Qf) == 4
    assert FastSwingup.from_preset(robot, R=7.0, horizon=None).R == 7.0
    assert FastSwingup.from_preset(robot, R=7.0).horizon == swingup.horizon
    with pytest.raises(OptionError, match="Q must be 4 finite numbers >= 0"):
        FastSwingup.from_preset(robot, Q=(1.0, 1.0))
    with pytest.raises(OptionError, match="horizon must be a positive number"):
        FastSwingup.from_preset(robot, horizon=-1.0)


@pytest.mark.parametrize("robot", ROBOTS)
def test_swings_up_and_balances_without_a_handover_spike(robot):
    design = design_model(robot)
    ctrl = controller_record("fast-tvlqr").build(design)
    preset = FastSwingup.from_preset(robot)
    horizon = round(preset.horizon / 0.002) * 0.002  # where the nominal ends
    res = simulate(design, ctrl, np.zeros(4), horizon + 2.0, 0.002)
    assert ctrl.t_start == pytest.approx(horizon, abs=1e-9)
    assert ctrl.switch_time == pytest.approx(horizon + preset.blend, abs=1e-9)
    assert np.all(np.abs(state_error(res.final_state, UPRIGHT)) < 0.02)
    active = 1 if robot == "acrobot" else 0
    u = res.u_con[:, active]
    assert np.all(res.u_con[:, 1 - active] == 0) and np.max(np.abs(u)) <= 6.0
    k = int(np.searchsorted(res.t, horizon))
    steps = np.abs(np.diff(u))
    # the handover (the blend and just after it) steps no more than the swing-up does
    assert steps[k - 1:].max() <= steps[:k - 1].max() + 1e-9
    assert steps.max() < 0.05


@pytest.mark.parametrize("robot", ROBOTS)
def test_it_swings_up_from_a_perturbed_start(robot):
    """TVLQR's feedback corrects a start off the hanging rest the nominal assumes."""
    design = design_model(robot)
    ctrl = controller_record("fast-tvlqr").build(design)
    res = simulate(design, ctrl, np.array([0.02, -0.02, 0.0, 0.0]), 5.0, 0.002)
    assert np.all(np.abs(state_error(res.final_state, UPRIGHT)) < 0.02)


def test_refuses_a_robot_it_cannot_drive():
    with pytest.raises(OptionError, match="fast-tvlqr is for the acrobot or the pendubot"):
        controller_record("fast-tvlqr").build(load("design_C.1/model_1.1", robot="full"))


@pytest.mark.parametrize("robot", ROBOTS)
def test_robust_entry_flies_the_same_swingup_and_balances_on_noisy_velocities(robot):
    fast, robust = (FastSwingup.from_preset(robot, p) for p in ("fast_tvlqr", "robust_tvlqr"))
    assert (robust.horizon, robust.Q, robust.R, robust.Qf, robust.blend) == \
        (fast.horizon, fast.Q, fast.R, fast.Qf, fast.blend)
    assert robust.estimator > 0 and fast.estimator == 0
    design = design_model(robot)
    effects = SimEffects(meas_noise=[0.0, 0.0, 0.3, 0.3])
    ctrl = controller_record("robust-tvlqr").build(design)
    res = simulate(design, ctrl, np.zeros(4), 6.0, 0.002, effects=effects, seed=1)
    assert res.meta["compiled"]  # the estimate runs in the compiled policy
    assert 0.5 < ctrl.switch_time < fast.horizon + fast.blend  # on near the upright
    assert np.all(np.abs(state_error(res.final_state, UPRIGHT)) < [0.35, 0.35, 1.0, 1.0])
    # the same noise through fast-tvlqr's readings: the balance does not hold as well
    plain = simulate(design, controller_record("fast-tvlqr").build(design), np.zeros(4), 6.0,
                     0.002, effects=effects, seed=1)
    k = int(round((fast.horizon + 1.0) / 0.002))
    assert np.std(res.x[k:, 2:]) < 0.8 * np.std(plain.x[k:, 2:])


@pytest.mark.parametrize("robot", ROBOTS)
def test_robust_entry_keeps_the_upright_under_delay_only_with_its_predictor(robot):
    design = design_model(robot)
    effects = SimEffects(delay=0.036)
    err = {}
    for predictor in (None, 0.0):  # the entry's (0.04 s), none
        ctrl = controller_record("robust-tvlqr").build(design, predictor=predictor)
        res = simulate(design, ctrl, np.zeros(4), 10.0, 0.002, effects=effects)
        err[predictor] = np.abs(state_error(res.final_state, UPRIGHT))
        if predictor is None:
            assert res.meta["compiled"] and ctrl.delay == pytest.approx(0.036)
    assert np.all(err[None] < [0.35, 0.35, 1.0, 1.0])
    assert not np.all(err[0.0] < [0.35, 0.35, 1.0, 1.0])
