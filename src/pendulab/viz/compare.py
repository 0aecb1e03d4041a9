"""Two runs overlaid: a virtual (or simulated) run against a recording of the real rig."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .._typing import ArrayLike  # noqa: E402
from .figure import finish  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["plot_runs_overlay"]


def plot_runs_overlay(runs: Sequence[tuple[str, ArrayLike, ArrayLike, ArrayLike]], *,
                      goal: ArrayLike = (np.pi, 0.0, 0.0, 0.0), title: str = "",
                      path: str | os.PathLike | None = None) -> Figure:
    """Overlay runs ``(label, t (n,) s, x (n, 4), u (n, 2) N m)`` on shared axes.

    Rows: the wrapped angle errors to ``goal`` (rad), the velocities (rad/s), the
    commanded torques (N m, joints that command any). The first run is drawn solid, the
    others dashed. Returns the figure; saved to ``path`` (PNG) and closed when given.
    """
    goal = np.asarray(goal, dtype=np.float64)
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(9, 7.5))
    styles = ("-", "--", ":", "-.")
    for k, (label, t, x, u) in enumerate(runs):
        t, x, u = np.asarray(t), np.asarray(x), np.asarray(u)
        ls = styles[k % len(styles)]
        err = np.mod(x[:, :2] - goal[:2] + np.pi, 2 * np.pi) - np.pi
        for j in range(2):
            axes[0].plot(t, err[:, j], color=f"C{j}", ls=ls, lw=1.2, label=f"q{j + 1} {label}")
            axes[1].plot(t, x[:, 2 + j], color=f"C{j}", ls=ls, lw=1.0,
                         label=f"dq{j + 1} {label}")
            if np.any(u[:, j] != 0):
                axes[2].plot(t, u[:, j], color=f"C{j}", ls=ls, lw=1.0,
                             label=f"u{j + 1} {label}")
    axes[0].set_ylabel("wrapped q - goal (rad)")
    axes[1].set_ylabel("velocity (rad/s)")
    axes[2].set_ylabel("commanded torque (N m)")
    axes[2].set_xlabel("time (s)")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=7, ncol=2)
    if title:
        axes[0].set_title(title)
    return finish(fig, path)
