"""Simulation: the step pipeline, realistic effects and ``simulate()``.

The integrators live beside the equations in :mod:`pendulab.dynamics.integrators`
(``INTEGRATORS``, ``ORDER`` and ``step`` are re-exported here); the simulated rig and the
motor emulator are in :mod:`pendulab.hardware`.
"""

from ..dynamics.integrators import INTEGRATORS, ORDER, step
from .effects import DELAY_MODES, SimEffects
from .perturbation import GaussianPulses
from .result import DEFAULT_EPS, SUCCESS_RULES, SimResult, run_success
from .simulation import MAX_PLANT_DT, SimulationError, make_rng, plant_step, simulate, whole_steps

__all__ = [
    "DEFAULT_EPS", "DELAY_MODES", "GaussianPulses", "INTEGRATORS", "MAX_PLANT_DT", "ORDER",
    "SUCCESS_RULES", "SimEffects", "SimResult", "SimulationError", "make_rng", "plant_step",
    "run_success", "simulate", "step", "whole_steps",
]
