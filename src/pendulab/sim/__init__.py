"""Simulation: integrators, the step pipeline, realistic effects and ``simulate()``."""

from .effects import DELAY_MODES, SimEffects
from .integrators import INTEGRATORS, ORDER, step
from .perturbation import GaussianPulses
from .result import DEFAULT_EPS, SimResult
from .simulate import SimulationError, make_rng, simulate, whole_steps

__all__ = ["DEFAULT_EPS", "DELAY_MODES", "GaussianPulses", "INTEGRATORS", "ORDER", "SimEffects",
           "SimResult", "SimulationError", "make_rng", "simulate", "step", "whole_steps"]
