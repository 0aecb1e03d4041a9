"""Fixtures of the hardware tests: the rig's plant, motor configurations, short loop options."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab import params as P
from pendulab.hardware import LoopOptions, MotorConfig, SafetyLimits

#: Near the upright, inside the pendubot LQR's region of attraction.
NEAR_TOP = np.array([np.pi - 0.05, 0.05, 0.0, 0.0])
#: Generous timing bounds: the tests run on loaded 2-core machines.
RELAXED = {"watchdog": 0.5, "max_overruns": 1000}


@pytest.fixture(scope="session")
def plant():
    """The current hardware (design_C.1/model_1.0) as a pendubot."""
    return P.load("design_C.1/model_1.0", robot="pendubot")


@pytest.fixture
def motors():
    return (MotorConfig(1), MotorConfig(2))


@pytest.fixture
def limits(plant):
    return SafetyLimits.for_params(plant, **RELAXED)


@pytest.fixture
def fast_options():
    """Lockstep options for the simulated rig (no pacing, short brake)."""
    return LoopOptions(rate=500, t_final=0.5, brake_time=0.05, pace=False)
