"""Simulation: integrators, the step pipeline, realistic effects and ``simulate()``."""

from .effects import DELAY_MODES, SimEffects
from .emulator import DriveEvent, Fault, MotorEmulator, emulated_rig
from .integrators import INTEGRATORS, ORDER, step
from .perturbation import GaussianPulses
from .result import DEFAULT_EPS, SimResult
from .rig import SimulatedRig
from .simulate import SimulationError, make_rng, simulate, whole_steps

__all__ = ["DEFAULT_EPS", "DELAY_MODES", "DriveEvent", "Fault", "GaussianPulses", "INTEGRATORS",
           "MotorEmulator", "ORDER", "SimEffects", "SimResult", "SimulatedRig", "SimulationError",
           "emulated_rig", "make_rng", "simulate", "step", "whole_steps"]
