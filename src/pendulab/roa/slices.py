"""Simulated outcomes on 2-D slices of the state space (backgrounds for ROA plots)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._typing import ArrayLike, FloatArray, SeedLike
from .closed_loop import ClosedLoop
from .ellipsoid import slice_ellipse
from .sampling import DEFAULT_RUNS, RunSettings

__all__ = ["SliceOutcomes", "slice_outcomes", "slice_extent"]


@dataclass
class SliceOutcomes:
    """Runs from states in the plane of coordinates ``plane = (i, j)`` (others zero).

    ``points`` (n, 2) are error coordinates, ``converged`` (n,) booleans.
    """

    plane: tuple[int, int]
    points: np.ndarray
    converged: np.ndarray


def slice_extent(S: ArrayLike, rho: float, plane: tuple[int, int], scale: float = 1.6
                 ) -> FloatArray:
    """Half-widths (2,) of a plot window ``scale`` times the slice of ``{V <= rho}``."""
    return scale * np.max(np.abs(slice_ellipse(S, rho, plane)), axis=0)


def slice_outcomes(loop: ClosedLoop, plane: tuple[int, int], extent: ArrayLike, n: int = 400,
                   runs: RunSettings = DEFAULT_RUNS,
                   seed: SeedLike | np.random.Generator = None) -> SliceOutcomes:
    """Simulate the closed loop from ``n`` states uniform in ``|e_i| <= extent`` of the plane."""
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    extent = np.broadcast_to(np.asarray(extent, dtype=np.float64), (2,))
    points = rng.uniform(-1.0, 1.0, (n, 2)) * extent
    E = np.zeros((n, loop.dim))
    E[:, list(plane)] = points
    ok = loop.converges(E, runs.t_final, runs.step(loop), runs.atol)
    return SliceOutcomes((plane[0], plane[1]), points, ok)
