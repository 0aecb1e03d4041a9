"""Plots of system identification: measured vs predicted torque, friction curves."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..dynamics.equations import K_COULOMB  # noqa: E402
from .figure import finish  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..sysid.friction import FrictionFit
    from ..sysid.report import SysIdResult

__all__ = ["plot_torque_fit", "plot_torque_scatter", "plot_friction"]




def _timeline(result: SysIdResult) -> np.ndarray:
    """A continuous time axis over the concatenated recordings (s)."""
    t = np.asarray(result.time, dtype=np.float64)
    seg = np.asarray(result.segment)
    out = t.copy()
    offset = 0.0
    for s in np.unique(seg):
        m = seg == s
        out[m] = t[m] - t[m][0] + offset
        offset = out[m][-1] + (t[m][1] - t[m][0] if m.sum() > 1 else 0.0)
    return out


def plot_torque_fit(result: SysIdResult, path: str | os.PathLike | None = None, *,
                    title: str = "", max_points: int = 20000) -> Figure:
    """Measured (filtered) and predicted torque of both joints against time, with residuals.

    ``result`` is a :class:`~pendulab.sysid.SysIdResult`; recordings are laid end to end
    (dotted lines mark the joins). At most ``max_points`` samples are drawn. Returns the
    figure; saved to ``path`` (PNG) and closed when given.
    """
    t = _timeline(result)
    step = max(1, t.size // max_points)
    sl = slice(None, None, step)
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(10, 7.5))
    joins = t[np.flatnonzero(np.diff(result.segment)) + 1]
    for j in range(2):
        ax = axes[j]
        ax.plot(t[sl], result.tau[sl, j], color="C0", lw=1.0,
                label=f"{result.torque} (filtered)")
        ax.plot(t[sl], result.tau_pred[sl, j], color="C1", lw=1.0, ls="--", label="predicted")
        ax.set_ylabel(f"tau{j + 1} (N m)")
        ax.set_title(f"joint {j + 1}: RMSE {result.rmse[j]:.3f} N m, R^2 {result.r2[j]:.3f}",
                     fontsize=9)
        ax.legend(loc="upper right", fontsize=8)
    for j in range(2):
        axes[2].plot(t[sl], (result.tau - result.tau_pred)[sl, j], lw=0.8, color=f"C{j + 2}",
                     label=f"joint {j + 1}")
    axes[2].set_ylabel("residual (N m)")
    axes[2].legend(loc="upper right", fontsize=8)
    axes[2].set_xlabel("time (s, recordings end to end)")
    for ax in axes:
        ax.grid(alpha=0.3)
        for x in joins:
            ax.axvline(x, color="k", ls=":", lw=0.6)
    if title:
        fig.suptitle(title)
    return finish(fig, path)


def plot_torque_scatter(result: SysIdResult, path: str | os.PathLike | None = None, *,
                        max_points: int = 20000) -> Figure:
    """Predicted against recorded (measured or commanded) torque per joint.

    Points on the diagonal are a perfect fit; at most ``max_points`` are drawn.
    """
    step = max(1, len(result.tau) // max_points)
    fig, axes = plt.subplots(1, 2, figsize=(9, 4.2))
    for j, ax in enumerate(axes):
        meas, pred = result.tau[::step, j], result.tau_pred[::step, j]
        ax.plot(meas, pred, ".", ms=1.5, alpha=0.4, color=f"C{j}")
        lo, hi = float(min(meas.min(), pred.min())), float(max(meas.max(), pred.max()))
        ax.plot([lo, hi], [lo, hi], "k--", lw=0.8)
        ax.set_xlabel(f"{result.torque} tau{j + 1} (N m)")
        ax.set_ylabel(f"predicted tau{j + 1} (N m)")
        ax.set_title(f"R^2 {result.r2[j]:.3f}", fontsize=9)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    return finish(fig, path)


def plot_friction(friction: FrictionFit, path: str | os.PathLike | None = None) -> Figure:
    """Segment means of friction torque against velocity with the fitted curves.

    ``friction`` is a :class:`~pendulab.sysid.FrictionFit`; joints without data are left empty.
    """
    fig, axes = plt.subplots(1, 2, figsize=(9, 4))
    for j, ax in enumerate(axes):
        v, tau = friction.velocity[j], friction.torque[j]
        ax.set_title(f"joint {j + 1}", fontsize=9)
        ax.grid(alpha=0.3)
        ax.set_xlabel("velocity (rad/s)")
        ax.set_ylabel("friction torque (N m)")
        if v.size == 0:
            ax.text(0.5, 0.5, "not identified", ha="center", va="center",
                    transform=ax.transAxes, color="0.5")
            continue
        ax.plot(v, tau, "o", ms=4, label="constant-velocity segments")
        grid = np.linspace(v.min(), v.max(), 400)
        b, cf = friction.b[j], friction.cf[j]
        ax.plot(grid, b * grid + cf * np.arctan(K_COULOMB * grid), "k-", lw=1,
                label=f"b = {b:.4g}, cf = {cf:.4g}")
        ax.legend(fontsize=8)
    return finish(fig, path)
