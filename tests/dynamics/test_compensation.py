"""Friction compensation: the torque law, its bounds, its modes, and the real rig's record."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pendulab import params as P
from pendulab.dynamics import friction_torque
from pendulab.dynamics.compensation import (
    NO_COMPENSATION,
    FrictionCompensation,
    compensation_torque,
    friction_free,
    plan_compensation,
)
from pendulab.errors import OptionError
from pendulab.io import read_csv

C1 = "design_C.1/model_1.0"


def test_torque_is_the_models_friction_law_evaluated_directly():
    params = P.load(C1, robot="acrobot")
    comp = FrictionCompensation.for_model(params, "both", passive_limit=100.0)
    dq = np.random.default_rng(0).uniform(-8, 8, (200, 2))
    b = np.array([params.b1, params.b2])
    cf = np.array([params.cf1, params.cf2])
    direct = b * dq + cf * np.arctan(100.0 * dq)
    np.testing.assert_allclose(comp.torque(dq), direct, rtol=0, atol=1e-15)
    np.testing.assert_allclose(comp.torque(dq), friction_torque(params, dq), atol=1e-15)
    # floats give floats (the compiled kernels' form), the same values
    f1, f2 = compensation_torque(comp.vector(), float(dq[3, 0]), float(dq[3, 1]))
    assert isinstance(f1, float) and (f1, f2) == tuple(comp.torque(dq[3]))


def test_the_paper_defaults_per_robot_and_the_passive_bound():
    acro = FrictionCompensation.for_model(P.load(C1, robot="acrobot"))
    pendu = FrictionCompensation.for_model(P.load(C1, robot="pendubot"))
    assert acro.joints == (0, 1) and acro.limit == (0.5, math.inf)
    assert pendu.joints == (1,) and pendu.limit == (math.inf, 0.5)
    fast = np.array([[400.0, 400.0], [-400.0, -400.0]])  # b dq + (pi/2) cf > 0.5 N m
    ta = acro.torque(fast)
    assert np.all(np.abs(ta[:, 0]) == 0.5)  # the passive shoulder: clipped
    assert np.all(np.abs(ta[:, 1]) > 0.2)   # the active elbow: not
    tp = pendu.torque(fast)
    assert np.all(tp[:, 0] == 0.0) and np.all(np.abs(tp[:, 1]) == 0.5)
    small = FrictionCompensation.for_model(P.load(C1, robot="acrobot"), passive_limit=0.05)
    assert np.max(np.abs(small.torque(fast)[:, 0])) == 0.05
    # a joint named explicitly
    only = FrictionCompensation.for_model(P.load(C1, robot="acrobot"), "shoulder")
    assert only.joints == (0,) and np.all(only.torque(fast)[:, 1] == 0.0)
    assert np.all(np.sign(acro.torque(fast)) == np.sign(fast))  # it opposes the friction


def test_friction_free_models_compensate_nothing_and_design_on_themselves():
    for name in ("M1.1", "M2.1", "design_C.1/model_1.1"):
        params = P.load(name, robot="acrobot")
        design, comp = plan_compensation(params)
        assert not comp.enabled and design is params
        assert np.all(comp.torque(np.ones((3, 2))) == 0.0)
    params = P.load(C1, robot="pendubot")
    design, comp = plan_compensation(params)
    assert comp.enabled and design == friction_free(params)
    assert (design.b1, design.b2, design.cf1, design.cf2) == (0.0, 0.0, 0.0, 0.0)
    assert design.Ir == params.Ir and design.name.startswith(C1)  # Ir kept, SPEC.md 2.1
    assert plan_compensation(params, "none") == (params, comp.for_model(params, "none"))
    assert not NO_COMPENSATION.enabled


@pytest.mark.parametrize("kwargs,message", [
    ({"mode": "sideways"}, "unknown friction compensation 'sideways'"),
    ({"passive_limit": -0.1}, "compensation limit must be a finite torque >= 0"),
    ({"passive_limit": math.nan}, "compensation limit must be a finite torque >= 0"),
])
def test_bad_settings_are_refused(kwargs, message):
    with pytest.raises(OptionError, match=message):
        FrictionCompensation.for_model(P.load(C1, robot="acrobot"), **kwargs)
    with pytest.raises(OptionError, match="0 .shoulder. and/or 1 .elbow."):
        FrictionCompensation(joints=(2,))


def test_the_real_acrobot_run_compensated_this_law_at_its_filtered_velocity(shared_data):
    """experiment01.csv (design_C.1/model_1.0, acrobot): its tau_fric is the compensation of
    both joints at vel_filt, the velocity its controller saw, in sign and size."""
    cols = read_csv(shared_data / "experiments" / "acrobot_real_hardware_v2" / "experiment01.csv")
    comp = FrictionCompensation.for_model(P.load(C1, robot="acrobot"))
    assert comp.joints == (0, 1)
    recorded = np.column_stack([cols["tau_fric1"], cols["tau_fric2"]])
    seen = np.column_stack([cols["vel_filt1"], cols["vel_filt2"]])
    np.testing.assert_allclose(comp.torque(seen), recorded, rtol=0, atol=1e-12)
    # not the raw velocity: vel_meas differs from vel_filt by up to 1.6 rad/s
    raw = comp.torque(np.column_stack([cols["vel_meas1"], cols["vel_meas2"]]))
    assert np.max(np.abs(raw - recorded)) > 0.1
    moving = np.abs(seen) > 0.1
    assert np.all(np.sign(recorded[moving]) == np.sign(seen[moving]))
    assert 0.2 < np.max(np.abs(recorded[:, 0])) < comp.limit[0]  # the bound never bit
