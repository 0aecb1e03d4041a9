"""Trajectory optimisation: the :class:`Trajectory` result and iLQR (SPEC.md 4.2)."""

from .ilqr import STATUS, ILQROptions, ilqr
from .problem import QuadraticCost, TrajOptProblem, paper_problem
from .trajectory import TRAJECTORY_COLUMNS, Trajectory

__all__ = ["ILQROptions", "QuadraticCost", "STATUS", "TRAJECTORY_COLUMNS", "TrajOptProblem",
           "Trajectory", "ilqr", "paper_problem"]
