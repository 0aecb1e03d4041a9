"""Friction compensation in ``simulate``: both loops, the record, the plant's torque."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab import params as P
from pendulab.control import LQRController
from pendulab.control.builtin import ZeroTorque
from pendulab.dynamics.compensation import NO_COMPENSATION, FrictionCompensation
from pendulab.errors import OptionError
from pendulab.filters import make_filter
from pendulab.sim import SimResult, simulate

C1 = "design_C.1/model_1.0"
NEAR_TOP = np.array([np.pi - 0.1, 0.1, 0.4, -0.3])
EFFECTS = {"meas_noise": [0.0, 0.0, 0.05, 0.05], "torque_noise": [0.02, 0.02], "delay": 0.002}


@pytest.mark.parametrize("robot", ["acrobot", "pendubot"])
def test_python_and_compiled_loops_agree_and_record_the_compensation(robot):
    plant = P.load(C1, robot=robot)
    comp = FrictionCompensation.for_model(plant)
    lqr = LQRController(plant.ideal(), Q=(10, 10, 1, 1), R=1.0)
    filt = make_filter("lowpass", dt=0.002, params=plant, alpha=[1, 1, 0.3, 0.3])
    runs = [simulate(plant, lqr, NEAR_TOP, 1.0, 0.001, control_dt=0.002, filter=filt,
                     seed=3, compiled=c, friction_comp=comp, **EFFECTS) for c in (True, False)]
    assert runs[0].meta["compiled"] and not runs[1].meta["compiled"]
    for name in ("x", "u", "u_con", "u_fric", "x_est"):
        np.testing.assert_allclose(getattr(runs[0], name), getattr(runs[1], name),
                                   rtol=0, atol=1e-9, err_msg=name)
    r = runs[0]
    # the law at the velocity the controller saw (the filtered estimate), held per period
    np.testing.assert_allclose(r.u_fric, comp.torque(r.x_est[:, 2:]), rtol=0, atol=1e-15)
    assert np.all(r.u_fric[1::2] == r.u_fric[0::2][:r.u_fric[1::2].shape[0]])
    assert np.max(np.abs(r.u_fric[:, 1])) > 0.05
    passive = 0 if robot == "acrobot" else 1
    active = 1 - passive
    if robot == "pendubot":
        assert np.all(r.u_fric[:, 0] == 0.0)  # the paper's pendubot compensates the elbow only
    else:
        assert np.max(np.abs(r.u_fric[:, 0])) > 0.05
    assert r.meta["friction_comp"]["joints"] == (["shoulder", "elbow"] if robot == "acrobot"
                                                 else ["elbow"])
    # a compensated passive joint's motor gives its compensation (with the torque noise),
    # within the bound; the active one the sum, within the plant's limit
    assert np.max(np.abs(r.u[:, passive])) <= comp.limit[passive]
    assert np.max(np.abs(r.u[:, passive] - r.u_fric[:, passive])) < 0.1
    inside = np.abs(r.u_con[:, active] + r.u_fric[:, active]) < plant.torque_limit[active]
    gap = r.u[:, active] - r.u_con[:, active] - r.u_fric[:, active]
    assert inside.mean() > 0.5 and np.max(np.abs(gap[inside])) < 0.1  # noise (std 0.02)


def test_an_ideal_compensation_cancels_the_plants_friction():
    """Both motors compensating the plant's own friction (no bound, fine steps) give nearly
    the friction-free run: the gap is the hold of the control step, far below the effect of
    the friction itself."""
    plant = P.load(C1, robot="full", torque_limit=6.0)
    comp = FrictionCompensation.for_model(plant, "both", passive_limit=10.0)
    x0 = [1.0, -0.5, 0.0, 0.0]
    free = simulate(plant.ideal().replace(Ir=plant.Ir), ZeroTorque(), x0, 2.0, 0.0002)
    compensated = simulate(plant, ZeroTorque(), x0, 2.0, 0.0002, friction_comp=comp)
    raw = simulate(plant, ZeroTorque(), x0, 2.0, 0.0002)
    assert np.max(np.abs(raw.x - free.x)) > 0.5
    assert np.max(np.abs(compensated.x - free.x)) < 0.02


def test_no_compensation_and_a_friction_free_model_change_nothing():
    plant = P.load("M2.1", robot="acrobot")
    lqr = LQRController(plant, Q=(10, 10, 1, 1), R=1.0)
    base = simulate(plant, lqr, NEAR_TOP, 0.5, 0.001, seed=1, **EFFECTS)
    for comp in (NO_COMPENSATION, FrictionCompensation.for_model(plant)):
        other = simulate(plant, lqr, NEAR_TOP, 0.5, 0.001, seed=1, friction_comp=comp,
                         **EFFECTS)
        assert other.u_fric is None
        for name in ("x", "u", "u_con", "x_meas"):
            assert np.array_equal(getattr(base, name), getattr(other, name)), name


def test_the_compensation_goes_to_the_csv_and_back(tmp_path):
    plant = P.load(C1, robot="acrobot")
    r = simulate(plant, ZeroTorque(), [0.5, 0.0, 2.0, -2.0], 0.2, 0.001,
                 friction_comp=FrictionCompensation.for_model(plant))
    back = SimResult.from_csv(r.to_csv(tmp_path / "run.csv"))
    np.testing.assert_array_equal(back.u_fric, r.u_fric)
    plain = simulate(plant, ZeroTorque(), [0.5, 0.0, 2.0, -2.0], 0.2, 0.001)
    assert "tau_fric1" not in (plain.to_csv(tmp_path / "plain.csv")).read_text().split("\n")[0]


def test_a_bad_compensation_is_refused():
    plant = P.load(C1, robot="acrobot")
    with pytest.raises(OptionError, match="friction_comp must be a FrictionCompensation"):
        simulate(plant, ZeroTorque(), [0, 0, 0, 0], 0.1, 0.001, friction_comp="auto")
