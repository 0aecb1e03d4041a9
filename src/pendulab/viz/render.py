"""One frame of the pendulum, drawn onto an Axes or into an RGB array.

:class:`PendulumArtist` draws the two links (distinct colours), the torque on each driven
joint (an arc whose sweep is the torque over the limit), an optional trail of the tip and
the time; :class:`FrameRenderer` holds one Agg canvas reused across frames and blits only
the moving artists, so a frame costs about a millisecond (``benchmarks/gym_vector.py``
prints it). The Gymnasium environments render through these.
"""

from __future__ import annotations

from collections import deque

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.artist import Artist  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .._typing import ArrayLike  # noqa: E402
from ..dynamics import forward_kinematics  # noqa: E402
from ..errors import OptionError  # noqa: E402
from ..params import ModelParams  # noqa: E402

__all__ = ["PendulumArtist", "FrameRenderer", "HumanWindow", "LINK_COLORS"]

#: Colours of the shoulder link and of the elbow link.
LINK_COLORS = ("#1f77b4", "#d62728")
_ARC = np.linspace(0.0, 1.0, 24)


class PendulumArtist:
    """The moving parts of one pendulum picture on ``ax`` (limits and aspect set here).

    ``trail``: number of past tip positions drawn (0: none).
    """

    def __init__(self, ax: Axes, params: ModelParams, *, trail: int = 0,
                 colors: tuple[str, str] = LINK_COLORS, animated: bool = False) -> None:
        self.params = params
        reach = params.l1 + params.l2
        self._arc_radius = 0.18 * reach
        self._limit = np.maximum(np.asarray(params.torque_limit, dtype=np.float64), 1e-9)
        ax.set_xlim(-1.15 * reach, 1.15 * reach)
        ax.set_ylim(-1.15 * reach, 1.15 * reach)
        ax.set_aspect("equal")
        ax.axhline(0.9 * reach, color="0.85", ls="--", lw=0.8)  # the "up" height
        line = {"solid_capstyle": "round", "animated": animated}
        (self.link1,) = ax.plot([], [], "-", lw=4, color=colors[0], **line)  # type: ignore[arg-type]
        (self.link2,) = ax.plot([], [], "-", lw=4, color=colors[1], **line)  # type: ignore[arg-type]
        (self.joints,) = ax.plot([], [], "o", ms=6, color="k", animated=animated)
        self.torques = [ax.plot([], [], "-", lw=2, color="0.3", animated=animated)[0]
                        for _ in range(2)]
        (self.trail_line,) = ax.plot([], [], "-", lw=1, color=colors[1], alpha=0.4,
                                     animated=animated)
        self.label = ax.text(0.02, 0.95, "", transform=ax.transAxes, fontsize=8, animated=animated)
        self._trail: deque[tuple[float, float]] = deque(maxlen=max(int(trail), 1))
        self._use_trail = trail > 0

    @property
    def artists(self) -> tuple[Artist, ...]:
        """Every artist that changes between frames."""
        return (self.trail_line, self.link1, self.link2, *self.torques, self.joints, self.label)

    def reset_trail(self) -> None:
        """Forget the tip's past positions."""
        self._trail.clear()

    def update(self, x: ArrayLike, t: float | None = None,
               tau: ArrayLike | None = None) -> tuple[Artist, ...]:
        """Set the picture to state ``x`` (4,) at time ``t`` (s) with torque ``tau`` (2,)."""
        (x1, y1), (x2, y2) = forward_kinematics(self.params, np.asarray(x)[:2])
        self.link1.set_data([0.0, x1], [0.0, y1])
        self.link2.set_data([x1, x2], [y1, y2])
        self.joints.set_data([0.0, x1], [0.0, y1])
        u = np.zeros(2) if tau is None else np.asarray(tau, dtype=np.float64)
        for k, (cx, cy) in enumerate(((0.0, 0.0), (x1, y1))):
            sweep = np.clip(u[k] / self._limit[k], -1.0, 1.0) * 1.5 * np.pi
            ang = np.pi / 2 + sweep * _ARC
            r = self._arc_radius * (1.0 if k == 0 else 0.7)
            self.torques[k].set_data(cx + r * np.cos(ang), cy + r * np.sin(ang))
        if self._use_trail:
            self._trail.append((x2, y2))
            pts = np.array(self._trail)
            self.trail_line.set_data(pts[:, 0], pts[:, 1])
        self.label.set_text("" if t is None else f"t = {t:.2f} s")
        return self.artists


class FrameRenderer:
    """RGB frames (h, w, 3) uint8 of the pendulum from one Agg canvas reused across frames.

    ``size``: (width, height) in pixels; ``trail``: tip positions kept (0: none).
    """

    def __init__(self, params: ModelParams, size: tuple[int, int] = (400, 400), *,
                 trail: int = 0, title: str = "") -> None:
        w, h = (int(s) for s in size)
        if not (16 <= w <= 4096 and 16 <= h <= 4096):
            raise OptionError(f"frame size must be 16...4096 pixels a side, got {size}")
        dpi = 100
        self.figure = Figure(figsize=(w / dpi, h / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.figure)
        ax = self.figure.add_axes((0.02, 0.02, 0.96, 0.96))
        ax.set_xticks([])
        ax.set_yticks([])
        if title:
            ax.set_title(title, fontsize=8)
        self.artist = PendulumArtist(ax, params, trail=trail, animated=True)
        self.canvas.draw()
        self._background = self.canvas.copy_from_bbox(self.figure.bbox)
        self._ax = ax

    def frame(self, x: ArrayLike, t: float | None = None,
              tau: ArrayLike | None = None) -> np.ndarray:
        """The frame of state ``x`` (4,) at time ``t`` with torque ``tau`` (2,)."""
        self.canvas.restore_region(self._background)
        for a in self.artist.update(x, t, tau):
            self._ax.draw_artist(a)
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()

    def close(self) -> None:
        """Release the figure."""
        self.figure.clear()


class HumanWindow:
    """A matplotlib window showing the pendulum (``render_mode="human"``) at ``fps``.

    With a non-interactive backend (Agg) the picture is drawn but not shown.
    """

    def __init__(self, params: ModelParams, fps: float = 50.0, *, trail: int = 50) -> None:
        self.figure, ax = plt.subplots(figsize=(4, 4))
        self.artist = PendulumArtist(ax, params, trail=trail)
        self.fps = float(fps)
        self._interactive = matplotlib.get_backend().lower() not in (
            "agg", "pdf", "ps", "svg", "cairo", "template", "pgf")
        if self._interactive:
            plt.show(block=False)

    def show(self, x: ArrayLike, t: float | None = None, tau: ArrayLike | None = None) -> None:
        """Draw state ``x`` and give the window's event loop one frame's time."""
        self.artist.update(x, t, tau)
        if self._interactive:
            self.figure.canvas.draw_idle()
            plt.pause(1.0 / self.fps)
        else:
            self.figure.canvas.draw()

    def close(self) -> None:
        """Close the window."""
        plt.close(self.figure)
