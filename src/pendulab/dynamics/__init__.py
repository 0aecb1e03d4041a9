"""The dynamics of SPEC.md 2.1: numpy functions with a leading batch axis.

Compiled kernels for hot loops are in :mod:`pendulab.dynamics.kernels`; the one source of
the equations is :mod:`pendulab.dynamics.equations`.
"""

from .api import (
    REGRESSOR_KEYS,
    composed_parameters,
    coriolis_matrix,
    coriolis_vector,
    energy,
    forward_dynamics,
    forward_kinematics,
    friction_torque,
    gravity_vector,
    inverse_dynamics,
    kinetic_energy,
    linearize,
    mass_matrix,
    param_vector,
    potential_energy,
    regressor,
    state_derivative,
)

__all__ = [
    "REGRESSOR_KEYS", "composed_parameters", "coriolis_matrix", "coriolis_vector", "energy",
    "forward_dynamics", "forward_kinematics", "friction_torque", "gravity_vector",
    "inverse_dynamics", "kinetic_energy", "linearize", "mass_matrix", "param_vector",
    "potential_energy", "regressor", "state_derivative",
]
