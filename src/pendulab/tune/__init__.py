"""CMA-ES tuning of controller parameters on a simulation loss (SPEC.md 4.6).

It sits above the controllers and the simulator (it builds the one and runs the other), so
it is a package of its own rather than part of :mod:`pendulab.control`.
"""

from .tuner import (
    LOSSES,
    SPACES,
    ParameterSpace,
    SimulationLoss,
    TuneResult,
    cmaes,
    swingup_loss,
    tune_controller,
)

__all__ = ["LOSSES", "SPACES", "ParameterSpace", "SimulationLoss", "TuneResult", "cmaes",
           "swingup_loss", "tune_controller"]
