"""PFL with energy shaping (SPEC.md 4.4): linearisation, kick, presets, swing-up + LQR."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab.control.pfl import PFLController, pfl_preset, pfl_with_lqr
from pendulab.dynamics import energy, forward_dynamics
from pendulab.dynamics.angles import UPRIGHT, wrap_to_pi
from pendulab.errors import OptionError
from pendulab.params import load
from pendulab.sim import DEFAULT_EPS, simulate

ROBOTS = ("acrobot", "pendubot")


def _paper(robot: str, model: str, tuned: bool = False):
    """The paper's setting: ideal model, 5 N m, the shipped preset, PFL + LQR."""
    params = load(model, robot=robot, variant=1, torque_limit=5.0)
    p = pfl_preset(robot, model, tuned=tuned)
    assert p["source"] == ("tuned" if tuned else "paper")
    return params, pfl_with_lqr(params, p["kp"], p["kd"], p["ke"], p["cut"], Q=p["Q"], R=p["R"])


@pytest.mark.parametrize("model", ["M1", "M2"])
@pytest.mark.parametrize("robot", ROBOTS)
def test_paper_preset_swings_up_and_balances(robot, model):
    params, controller = _paper(robot, model)
    run = simulate(params, controller, [0.1, 0.0, 0.0, 0.0], 20.0, 0.002)
    assert run.meta["compiled"]
    t_up = run.stays_from(DEFAULT_EPS)
    assert t_up is not None, f"final error {run.error()[-1]}"
    assert t_up < 18.0
    assert controller.switch_time is not None and controller.switch_time <= t_up
    assert np.all(np.abs(run.error()[-1]) < 1e-3)  # balanced, not just passing by


@pytest.mark.parametrize("model", ["M1", "M2"])
@pytest.mark.parametrize("robot", ROBOTS)
def test_tuned_preset_is_fast_from_several_starts(robot, model):
    params, controller = _paper(robot, model, tuned=True)
    times = []
    for x0 in ([0.1, 0, 0, 0], [0.08, 0, 0, 0], [0.1, 0.02, 0, 0], [0, 0, 0, 0]):
        times.append(simulate(params, controller, x0, 20.0, 0.002).stays_from(DEFAULT_EPS))
        assert times[-1] is not None and times[-1] < 18.0, f"from {x0}"
    assert times[0] < 8.0


@pytest.mark.parametrize("method", ["collocated", "noncollocated"])
@pytest.mark.parametrize("robot", ROBOTS)
def test_linearisation_gives_desired_acceleration_with_friction(robot, method, rng):
    """On the full identified model (friction, rotor inertia) the torque makes the
    controlled joint follow v exactly: friction enters with the correct sign."""
    params = load("M1", robot=robot, variant=0, torque_limit=1e6)
    kp, kd, ke = 2.0, 0.7, 1.3
    pfl = PFLController(params, kp, kd, ke, method=method)
    active = params.active_joints[0]
    c = active if method == "collocated" else 1 - active
    e = 1 - c
    for x in rng.uniform([-3, -3, -5, -5], [3, 3, 5, 5], (20, 4)):
        u = pfl(0.0, x)
        assert u[1 - active] == 0.0
        ddq = forward_dynamics(params, x, u)
        v = (-kp * wrap_to_pi(x[c] - UPRIGHT[c]) - kd * x[2 + c]
             + ke * (energy(params, x) - params.goal_energy) * x[2 + e])
        assert ddq[c] == pytest.approx(v, rel=1e-9, abs=1e-9)


def test_kick_at_exact_rest_then_swings():
    params, controller = _paper("pendubot", "M2")
    pfl = controller.primary
    np.testing.assert_array_equal(pfl(0.0, np.zeros(4)), [5.0, 0.0])
    assert pfl(0.0, [1e-3, 0, 0, 0])[0] != 5.0
    run = simulate(params, controller, np.zeros(4), 20.0, 0.002)
    assert run.u[0, 0] == 5.0 and abs(run.u[1, 0]) < 5.0  # one step of kick
    assert run.stays_from() is not None


def test_saturation_and_compiled_equals_python():
    params, controller = _paper("acrobot", "M2")
    x = np.array([0.3, -2.0, 4.0, -6.0])
    u = controller.primary(0.0, x)
    assert abs(u[1]) <= 5.0 and u[0] == 0.0
    fast = simulate(params, controller, [0.1, 0, 0, 0], 4.0, 0.002)
    slow = simulate(params, controller, [0.1, 0, 0, 0], 4.0, 0.002, compiled=False)
    assert not slow.meta["compiled"]
    np.testing.assert_allclose(fast.x, slow.x, atol=1e-8)


def test_energy_uses_the_design_model():
    params = load("M2", robot="acrobot", variant=0, torque_limit=5.0)
    pfl = PFLController(params, 1.0, 1.0, 1.0)
    x = np.array([0.4, -0.2, 1.0, 2.0])
    assert pfl.energy(x) == pytest.approx(float(energy(params, x)))
    assert pfl.goal_energy == pytest.approx(params.goal_energy)


def test_bad_input():
    full = load("M1", torque_limit=5.0)
    with pytest.raises(OptionError, match="acrobot or a pendubot"):
        PFLController(full, 1, 1, 1)
    acro = load("M1", robot="acrobot", variant=1, torque_limit=5.0)
    with pytest.raises(OptionError, match="torque limit"):
        PFLController(acro, 1, 1, 1, torque_limit=0.0)
    with pytest.raises(OptionError, match="unknown PFL method"):
        PFLController(acro, 1, 1, 1, method="spong")
    with pytest.raises(OptionError, match="finite"):
        PFLController(acro, np.nan, 1, 1)
    with pytest.raises(OptionError, match="no pfl preset"):
        pfl_preset("acrobot", "M7")
    with pytest.raises(OptionError, match="no pfl preset"):
        pfl_preset("full", "M1")
