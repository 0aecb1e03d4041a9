"""Animation of the two links, written as GIF (Pillow) or MP4 (ffmpeg, where available)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import animation as mpl_animation  # noqa: E402
from matplotlib.artist import Artist  # noqa: E402

from .._typing import ArrayLike  # noqa: E402
from ..dynamics import forward_kinematics  # noqa: E402
from ..errors import OptionError  # noqa: E402
from ..params import ModelParams  # noqa: E402

__all__ = ["animate", "ffmpeg_available"]


def ffmpeg_available() -> bool:
    """Whether MP4 output is possible (an ``ffmpeg`` executable is on the PATH)."""
    return shutil.which("ffmpeg") is not None


def animate(params: ModelParams, t: ArrayLike, x: ArrayLike, path: str | os.PathLike, *,
            fps: int = 25, max_seconds: float | None = None, title: str = "",
            tail: float = 0.5, dpi: float | None = None) -> Path:
    """Write an animation of the pendulum for states ``x`` (n, 4) at times ``t`` (n,).

    The format follows the suffix of ``path`` (``.gif`` or ``.mp4``); frames are sampled at
    ``fps``. ``tail`` draws the tip's path over the last seconds; ``dpi`` sets the frames'
    resolution (default the figure's: 400 x 400 pixels).
    """
    path = Path(path)
    if path.suffix not in (".gif", ".mp4"):
        raise OptionError(f"animation path must end in .gif or .mp4, got {path.name}")
    if path.suffix == ".mp4" and not ffmpeg_available():
        raise OptionError("MP4 output needs ffmpeg on the PATH; write a .gif instead")
    t, x = np.asarray(t), np.asarray(x)
    t_end = t[-1] if max_seconds is None else min(t[-1], t[0] + max_seconds)
    frame_t = np.arange(t[0], t_end + 1e-9, 1.0 / fps)
    idx = np.minimum(np.searchsorted(t, frame_t), len(t) - 1)
    pts = forward_kinematics(params, x[:, :2])  # (n, 2, 2)
    reach = params.l1 + params.l2
    fig, ax = plt.subplots(figsize=(4, 4))
    ax.set_xlim(-1.15 * reach, 1.15 * reach)
    ax.set_ylim(-1.15 * reach, 1.15 * reach)
    ax.set_aspect("equal")
    ax.axhline(reach, color="0.8", ls="--", lw=0.8)
    ax.set_title(title, fontsize=9)
    (links,) = ax.plot([], [], "o-", lw=3, color="C0", markersize=6)
    (trace,) = ax.plot([], [], "-", lw=1, color="C1", alpha=0.6)
    label = ax.text(0.02, 0.95, "", transform=ax.transAxes, fontsize=8)
    n_tail = max(1, int(tail * fps))

    def draw(frame: int) -> tuple[Artist, ...]:
        i = idx[frame]
        (x1, y1), (x2, y2) = pts[i]
        links.set_data([0.0, x1, x2], [0.0, y1, y2])
        past = idx[max(0, frame - n_tail):frame + 1]
        trace.set_data(pts[past, 1, 0], pts[past, 1, 1])
        label.set_text(f"t = {t[i]:.2f} s")
        return links, trace, label

    anim = mpl_animation.FuncAnimation(fig, draw, frames=len(idx), blit=True)
    writer = (mpl_animation.PillowWriter(fps=fps) if path.suffix == ".gif"
              else mpl_animation.FFMpegWriter(fps=fps))
    anim.save(path, writer=writer, dpi=dpi)
    plt.close(fig)
    return path
