"""Closed loops whose region of attraction is known exactly."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab.control.lqr import lqr
from pendulab.roa import ClosedLoop, LinearPlant, Plant, RunSettings

#: Long runs: near the boundary of these regions trajectories leave slowly.
SLOW_RUNS = RunSettings(t_final=20.0, dt=0.01, atol=0.01)


@pytest.fixture
def saturated_scalar():
    """de/dt = e + u, u = sat(-k e, 1) with the LQR of Q = R = 1: k = S = 1 + sqrt(2).

    The true ROA is |e| < 1 (where the saturated input still beats the instability), so
    the largest level inside it is rho* = S = 1 + sqrt(2).
    """
    k = 1.0 + np.sqrt(2.0)
    plant = Plant(lambda e, u: (e[0] + u[0],), 1, 1, box=3.0, name="saturated scalar")
    return ClosedLoop(plant, [[k]], [[k]], 1.0), k


@pytest.fixture
def cubic():
    """de/dt = -e + e^3 (plant e^3 + u, u = -e), V = e^2: ROA |e| < 1, rho* = 1."""
    plant = Plant(lambda e, u: (e[0] ** 3 + u[0],), 1, 1, box=2.0, name="cubic")
    return ClosedLoop(plant, [[1.0]], [[1.0]]), 1.0


@pytest.fixture
def linear4():
    """An unstable 4-state linear plant under unsaturated LQR: the ROA is everything."""
    A = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0],
                  [12.0, -3.0, 0.0, 0.0], [-8.0, 9.0, 0.0, 0.0]])
    B = np.array([[0.0], [0.0], [0.0], [1.0]])
    K, S = lqr(A, B, np.ones(4), 1.0)
    return ClosedLoop(LinearPlant(A, B, box=(1.0, 1.0, 3.0, 3.0)), K, S)
