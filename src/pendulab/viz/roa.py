"""Plots of ROA estimates and of the design study.

* :func:`plot_roa_slices`: 2-D slices of estimated ellipsoids through the goal (q1-q2 at
  zero velocity, position-velocity planes) over simulated success/failure samples.
* :func:`plot_volume_map`: heat map of the ROA volume over (l1, l2) with optima marked.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402

from .._typing import SeedLike  # noqa: E402
from ..errors import OptionError  # noqa: E402
from ..roa import DEFAULT_RUNS, ClosedLoop, ROAEstimate, RunSettings  # noqa: E402
from ..roa.ellipsoid import slice_ellipse  # noqa: E402
from ..roa.slices import slice_extent, slice_outcomes  # noqa: E402
from .figure import finish  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..design import DesignMap, DesignOptimum

__all__ = ["plot_roa_slices", "plot_volume_map", "PENDULUM_LABELS", "DEFAULT_PLANES"]

#: Axis labels of the pendulum's error coordinates.
PENDULUM_LABELS = (r"$q_1 - \pi$ (rad)", r"$q_2$ (rad)", r"$\dot q_1$ (rad/s)",
                   r"$\dot q_2$ (rad/s)")
#: Slices shown by default: q1-q2, q1-dq1, q2-dq2.
DEFAULT_PLANES = ((0, 1), (0, 2), (1, 3))
_COLORS = ("C0", "C1", "C4", "C5", "C6")


def _labels(dim: int) -> Sequence[str]:
    return PENDULUM_LABELS if dim == 4 else [f"$e_{i + 1}$" for i in range(dim)]


def plot_roa_slices(loop: ClosedLoop, estimates: Sequence[ROAEstimate],
                    planes: Sequence[tuple[int, int]] = DEFAULT_PLANES, n_background: int = 400,
                    runs: RunSettings = DEFAULT_RUNS, seed: SeedLike = 0, scale: float = 1.6,
                    title: str | None = None, path: str | os.PathLike | None = None) -> Figure:
    """Figure with one panel per plane: the slice of every estimate's ellipsoid.

    Behind them, ``n_background`` simulated runs (green: converged, red: failed; other
    coordinates 0). Verified estimates are solid, others dashed. The window is ``scale``
    times the largest slice. Saved to ``path`` (and closed) if given; returns the matplotlib figure.
    """
    if not estimates:
        raise OptionError("plot_roa_slices needs at least one estimate")
    rng = np.random.default_rng(seed)
    labels = _labels(loop.dim)
    fig, axes = plt.subplots(1, len(planes), figsize=(4.2 * len(planes), 4.0), squeeze=False)
    for ax, plane in zip(axes[0], planes):
        extent = np.max([slice_extent(e.S, e.rho, plane, scale) for e in estimates
                         if e.rho > 0] or [np.ones(2)], axis=0)
        if n_background > 0:
            out = slice_outcomes(loop, plane, extent, n_background, runs, rng)
            ax.scatter(*out.points[out.converged].T, s=6, c="tab:green", alpha=0.5,
                       label="converged", linewidths=0)
            ax.scatter(*out.points[~out.converged].T, s=6, c="tab:red", alpha=0.5,
                       label="failed", linewidths=0)
        for k, est in enumerate(estimates):
            if est.rho <= 0:
                continue
            curve = slice_ellipse(est.S, est.rho, plane)
            style = "-" if est.status == "verified" else "--"
            name = est.method + (f"/{est.solver}" if est.solver else "")
            ax.plot(*curve.T, style, color=_COLORS[k % len(_COLORS)], lw=1.8,
                    label=f"{name} rho={est.rho:.3g} ({est.status})")
        ax.set_xlim(-extent[0], extent[0])
        ax.set_ylim(-extent[1], extent[1])
        ax.set_xlabel(labels[plane[0]])
        ax.set_ylabel(labels[plane[1]])
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7, loc="upper right")
    fig.suptitle(title or f"ROA slices: {loop.name}")
    return finish(fig, path)


def plot_volume_map(maps: Sequence[DesignMap],
                    optima: Sequence[DesignOptimum | None] | None = None, log: bool = True,
                    path: str | os.PathLike | None = None) -> Figure:
    """Heat maps of ROA volume over (l1, l2), one panel per :class:`DesignMap`.

    Each marks the best verified grid cell (x) and the CMA-ES optimum (*) of the matching
    :class:`DesignOptimum` (its search box dotted); cells whose estimate is not verified
    are dotted white. Saved to ``path`` (and closed) if given; returns the figure.
    """
    optima = list(optima or [None] * len(maps))
    fig, axes = plt.subplots(1, len(maps), figsize=(5.2 * len(maps), 4.4), squeeze=False)
    for ax, dmap, opt in zip(axes[0], maps, optima):
        vol = np.asarray(dmap.volume, dtype=np.float64)
        positive = vol[vol > 0]
        norm = (LogNorm(vmin=max(positive.min(), positive.max() * 1e-4), vmax=positive.max())
                if log and positive.size else None)
        shown = np.where(vol > 0, vol, np.nan) if norm is not None else vol
        mesh = ax.pcolormesh(dmap.l1, dmap.l2, shown.T, shading="nearest", norm=norm,
                             cmap="viridis")
        fig.colorbar(mesh, ax=ax, label="ROA volume")
        refuted = dmap.status != "verified"
        if np.any(refuted):
            ii, jj = np.nonzero(refuted)
            ax.scatter(dmap.l1[ii], dmap.l2[jj], marker=".", s=8, c="w",
                       label="not verified")
        if not np.all(refuted):
            l1, l2, v = dmap.best()
            ax.plot(l1, l2, "x", color="tab:red", ms=10, mew=2, label=f"grid best {v:.3g}")
        if opt is not None:
            b = opt.best
            ax.plot(b.l1, b.l2, "*", color="tab:orange", ms=14, mec="k",
                    label=f"CMA-ES {b.volume:.3g} ({b.l1:.3f}, {b.l2:.3f})")
            lo, hi = opt.bounds
            ax.plot([lo, hi, hi, lo, lo], [lo, lo, hi, hi, lo], "w:", lw=1)
        ax.set_xlabel("$l_1$ (m)")
        ax.set_ylabel("$l_2$ (m)")
        method = dmap.study.method
        ax.set_title(f"{dmap.study.robot}: {method}, {len(dmap.l1)}x{len(dmap.l2)} grid")
        ax.legend(fontsize=7, loc="upper right")
    return finish(fig, path)
