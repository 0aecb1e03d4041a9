"""Quadratic level sets ``{e : e^T S e <= rho}``: volumes, sampling, box fits and slices.

``S`` is a symmetric positive definite (d, d) matrix, ``rho > 0`` the level; ``e`` are
error coordinates ``x - x*`` (for the pendulum rad and rad/s).
"""

from __future__ import annotations

import math

import numpy as np

from .._typing import ArrayLike, FloatArray
from ..errors import OptionError, ShapeError

__all__ = ["unit_ball_volume", "ellipsoid_volume", "quadratic_form", "check_lyapunov_matrix",
           "sample_ellipsoid", "level_in_box", "semi_axes", "slice_ellipse"]


def unit_ball_volume(d: int) -> float:
    """Volume of the d-dimensional unit ball, ``pi^(d/2) / Gamma(d/2 + 1)`` (``pi^2/2`` for 4)."""
    return math.pi ** (d / 2) / math.gamma(d / 2 + 1)


def check_lyapunov_matrix(S: ArrayLike) -> FloatArray:
    """``S`` as a float (d, d) array; raises unless it is symmetric positive definite."""
    S = np.asarray(S, dtype=np.float64)
    if S.ndim != 2 or S.shape[0] != S.shape[1]:
        raise ShapeError(f"S must be a square (d, d) matrix, got shape {S.shape}")
    if not np.allclose(S, S.T, rtol=1e-9, atol=1e-12 * np.max(np.abs(S))):
        raise OptionError("S must be symmetric")
    if np.min(np.linalg.eigvalsh(S)) <= 0:
        raise OptionError("S must be positive definite (its level sets are the ROA estimates)")
    return 0.5 * (S + S.T)


def ellipsoid_volume(S: ArrayLike, rho: float) -> float:
    """Volume of ``{e^T S e <= rho}``: ``V_d / sqrt(det(S / rho))`` (``V_4 = pi^2 / 2``)."""
    S = check_lyapunov_matrix(S)
    if not rho >= 0:
        raise OptionError(f"rho must be non-negative, got {rho}")
    if rho == 0:
        return 0.0
    d = S.shape[0]
    _, logdet = np.linalg.slogdet(S / rho)
    return float(unit_ball_volume(d) * np.exp(-0.5 * logdet))


def quadratic_form(S: np.ndarray, E: ArrayLike) -> FloatArray:
    """``e^T S e`` for ``E`` of shape (..., d) -> (...)."""
    E = np.asarray(E, dtype=np.float64)
    return np.einsum("...i,ij,...j->...", E, S, E)


def sample_ellipsoid(S: ArrayLike, rho: float, n: int, rng: np.random.Generator,
                     shell: tuple[float, float] = (0.0, 1.0)) -> FloatArray:
    """``n`` states (n, d), uniform in volume on ``{a rho <= e^T S e <= b rho}``.

    ``shell = (a, b)`` with ``0 <= a <= b <= 1``; ``(0, 1)`` fills the ellipsoid, ``(1, 1)``
    puts every sample on its boundary.
    """
    S = check_lyapunov_matrix(S)
    a, b = (float(v) for v in shell)
    if not 0.0 <= a <= b <= 1.0:
        raise OptionError(f"shell must satisfy 0 <= a <= b <= 1, got {shell}")
    d = S.shape[0]
    z = rng.standard_normal((n, d))
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    # uniform in volume: r^d uniform between the shell's radii to the power d
    lo, hi = a ** (d / 2), b ** (d / 2)
    r = (lo + (hi - lo) * rng.random(n)) ** (1.0 / d)
    # e = sqrt(rho) L^-T z with S = L L^T gives e^T S e = rho |z|^2
    L = np.linalg.cholesky(S)
    return np.sqrt(rho) * np.linalg.solve(L.T, (z * r[:, None]).T).T


def semi_axes(S: ArrayLike, rho: float) -> FloatArray:
    """Largest extent ``sqrt(rho (S^-1)_ii)`` of the ellipsoid along each coordinate, (d,)."""
    S = check_lyapunov_matrix(S)
    return np.sqrt(rho * np.diag(np.linalg.inv(S)))


def level_in_box(S: ArrayLike, box: ArrayLike) -> float:
    """The largest rho whose ellipsoid fits in ``|e_i| <= box_i``: ``min_i box_i^2 / (S^-1)_ii``."""
    S = check_lyapunov_matrix(S)
    box = np.broadcast_to(np.asarray(box, dtype=np.float64), (S.shape[0],))
    if np.any(~(box > 0)):
        raise OptionError(f"the sampling box must be positive, got {box}")
    return float(np.min(box ** 2 / np.diag(np.linalg.inv(S))))


def slice_ellipse(S: ArrayLike, rho: float, plane: tuple[int, int], n: int = 200
                  ) -> FloatArray:
    """Boundary of the ellipsoid's slice through 0 in the coordinates ``plane = (i, j)``.

    The other coordinates are zero; returns ``n`` points (n, 2).
    """
    S = check_lyapunov_matrix(S)
    i, j = plane
    sub = S[np.ix_([i, j], [i, j])]
    t = np.linspace(0.0, 2.0 * np.pi, n)
    circle = np.stack([np.cos(t), np.sin(t)], axis=1)
    L = np.linalg.cholesky(sub)
    return np.sqrt(rho) * np.linalg.solve(L.T, circle.T).T
