"""Time-series plots of runs: positions, velocities and torques with overlays."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .._typing import ArrayLike  # noqa: E402
from .figure import finish  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..sim.result import SimResult

__all__ = ["plot_timeseries", "plot_result"]


def plot_timeseries(t: ArrayLike, x: ArrayLike, u: ArrayLike | None = None, *,
                    x_des: ArrayLike | None = None, x_meas: ArrayLike | None = None,
                    x_est: ArrayLike | None = None, u_des: ArrayLike | None = None,
                    t_des: ArrayLike | None = None, title: str = "",
                    path: str | os.PathLike | None = None) -> Figure:
    """Plot positions, velocities and torques against time.

    ``t`` (n,), ``x`` (n, 4), ``u`` (n, 2); optional overlays with the same rows (``x_des``,
    ``u_des`` may come with their own times ``t_des``). Returns the figure; saved to ``path``
    (PNG) and closed when given.
    """
    t = np.asarray(t)
    rows = 3 if u is not None else 2
    fig, axes = plt.subplots(rows, 1, sharex=True, figsize=(9, 2.6 * rows))
    td = t if t_des is None else np.asarray(t_des)
    labels = (("q1", "q2"), ("dq1", "dq2"))
    for r, (offset, unit) in enumerate(((0, "rad"), (2, "rad/s"))):
        ax = axes[r]
        for j in range(2):
            color = f"C{j}"
            if x_meas is not None:
                ax.plot(t, np.asarray(x_meas)[:, offset + j], color=color, alpha=0.3, lw=0.8,
                        label=f"{labels[r][j]} measured")
            if x_est is not None:
                ax.plot(t, np.asarray(x_est)[:, offset + j], color=color, ls=":", lw=1,
                        label=f"{labels[r][j]} filtered")
            ax.plot(t, np.asarray(x)[:, offset + j], color=color, lw=1.4, label=labels[r][j])
            if x_des is not None:
                ax.plot(td, np.asarray(x_des)[:, offset + j], color=color, ls="--", lw=1,
                        label=f"{labels[r][j]} desired")
        ax.set_ylabel(unit)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=7, ncol=4)
    if u is not None:
        ax = axes[2]
        for j in range(2):
            ax.plot(t, np.asarray(u)[:, j], color=f"C{j}", lw=1.2, label=f"u{j + 1}")
            if u_des is not None:
                ax.plot(td, np.asarray(u_des)[:, j], color=f"C{j}", ls="--", lw=1,
                        label=f"u{j + 1} desired")
        ax.set_ylabel("N m")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=7, ncol=4)
    axes[-1].set_xlabel("time (s)")
    if title:
        axes[0].set_title(title)
    return finish(fig, path)


def plot_result(result: SimResult, path: str | os.PathLike | None = None, title: str = "",
                x_des: ArrayLike | None = None, t_des: ArrayLike | None = None,
                u_des: ArrayLike | None = None) -> Figure:
    """Plot a :class:`~pendulab.sim.SimResult` (measured/filtered overlays when they differ)."""
    def differs(a: np.ndarray | None) -> bool:
        return a is not None and not np.allclose(a, result.x)

    return plot_timeseries(
        result.t, result.x, result.u, x_meas=result.x_meas if differs(result.x_meas) else None,
        x_est=result.x_est if differs(result.x_est) else None, x_des=x_des, t_des=t_des,
        u_des=u_des, title=title, path=path)
