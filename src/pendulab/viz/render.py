"""One frame of the pendulum, drawn onto an Axes or into an RGB array.

:class:`PendulumArtist` draws the two links (distinct colours), the torque on each driven
joint (an arc whose sweep is the torque over the limit, with a dot at its head), an optional
ghost of a reference (the nominal trajectory), a trail of the tip and the time;
:class:`FrameRenderer` holds one Agg canvas reused across frames and blits only the moving
artists, so a frame costs about a millisecond. The animations (:mod:`pendulab.viz.animation`)
and the Gymnasium environments render through these.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import font_manager  # noqa: E402
from matplotlib.artist import Artist  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from PIL import Image, ImageDraw, ImageFont  # noqa: E402

from .._typing import ArrayLike  # noqa: E402
from ..dynamics import forward_kinematics  # noqa: E402
from ..errors import OptionError  # noqa: E402
from ..params import ModelParams  # noqa: E402

__all__ = ["PendulumArtist", "FrameRenderer", "HumanWindow", "LINK_COLORS", "GHOST_COLOR",
           "TORQUE_COLOR"]

#: Colours of the shoulder link and of the elbow link.
LINK_COLORS = ("#1f77b4", "#d62728")
#: Colour of the reference's ghost.
GHOST_COLOR = "0.82"
#: Colour of the torque arcs.
TORQUE_COLOR = "#2ca02c"
_ARC = np.linspace(0.0, 1.0, 24)


class PendulumArtist:
    """The moving parts of one pendulum picture on ``ax`` (limits and aspect set here).

    Parameters
    ----------
    ax : Axes
        Where to draw.
    params : ModelParams
        Link lengths and torque limits (the arcs' full sweep).
    trail : int
        Number of past tip positions :meth:`update` keeps and draws (0: none; an explicit
        trail can still be given to :meth:`update`).
    colors : tuple of str
        Colours of the two links.
    animated : bool
        Mark the artists animated (for blitting).
    ghost : bool
        Draw a ghost of a reference state (``x_ghost`` of :meth:`update`).
    """

    def __init__(self, ax: Axes, params: ModelParams, *, trail: int = 0,
                 colors: tuple[str, str] = LINK_COLORS, animated: bool = False,
                 ghost: bool = False) -> None:
        self.params = params
        reach = params.l1 + params.l2
        self._arc_radius = 0.2 * reach
        self._limit = np.maximum(np.asarray(params.torque_limit, dtype=np.float64), 1e-9)
        ax.set_xlim(-1.15 * reach, 1.15 * reach)
        ax.set_ylim(-1.15 * reach, 1.15 * reach)
        ax.set_aspect("equal")
        ax.axhline(reach, color="0.85", ls="--", lw=0.8)  # the tip's height when upright
        kw: dict[str, Any] = {"animated": animated}
        self.ghost: Line2D | None = None
        if ghost:
            # wide and pale: a halo around the links while they track it
            (self.ghost,) = ax.plot([], [], "o-", lw=10, ms=11, color=GHOST_COLOR,
                                    solid_capstyle="round", **kw)
            ax.text(0.98, 0.02, "grey: nominal", transform=ax.transAxes, fontsize=7,
                    ha="right", color="0.45")
        (self.trail_line,) = ax.plot([], [], "-", lw=1.2, color=colors[1], alpha=0.45, **kw)
        (self.link1,) = ax.plot([], [], "-", lw=4, color=colors[0], solid_capstyle="round", **kw)
        (self.link2,) = ax.plot([], [], "-", lw=4, color=colors[1], solid_capstyle="round", **kw)
        (self.joints,) = ax.plot([], [], "o", ms=6, color="k", **kw)
        self.torques = [ax.plot([], [], "-", lw=2.5, color=TORQUE_COLOR, marker="o", ms=5,
                                markevery=[-1], **kw)[0] for _ in range(2)]
        self.label = ax.text(0.02, 0.98, "", transform=ax.transAxes, fontsize=8,
                             va="top", **kw)
        self._trail: deque[tuple[float, float]] = deque(maxlen=max(int(trail), 1))
        self._use_trail = trail > 0

    @property
    def artists(self) -> tuple[Artist, ...]:
        """Every artist that changes between frames, in drawing order."""
        ghost = () if self.ghost is None else (self.ghost,)
        return (*ghost, self.trail_line, self.link1, self.link2, *self.torques, self.joints,
                self.label)

    def reset_trail(self) -> None:
        """Forget the tip's past positions."""
        self._trail.clear()

    def update(self, x: ArrayLike, t: float | None = None, tau: ArrayLike | None = None, *,
               x_ghost: ArrayLike | None = None,
               trail: ArrayLike | None = None) -> tuple[Artist, ...]:
        """Set the picture to state ``x`` (4,) at time ``t`` (s) with torque ``tau`` (2,, N m).

        ``x_ghost`` (4,): the reference's state (needs ``ghost=True``); ``trail`` (m, 2): the
        tip's past positions (m), drawn instead of the ones kept here.
        """
        (x1, y1), (x2, y2) = forward_kinematics(self.params, np.asarray(x)[:2])
        self.link1.set_data([0.0, x1], [0.0, y1])
        self.link2.set_data([x1, x2], [y1, y2])
        self.joints.set_data([0.0, x1], [0.0, y1])
        u = np.zeros(2) if tau is None else np.asarray(tau, dtype=np.float64)
        for k, (cx, cy) in enumerate(((0.0, 0.0), (x1, y1))):
            sweep = np.clip(u[k] / self._limit[k], -1.0, 1.0) * 1.5 * np.pi
            if abs(sweep) < 1e-3:  # no torque: no arc (the head dot alone would mislead)
                self.torques[k].set_data([], [])
                continue
            ang = np.pi / 2 + sweep * _ARC
            r = self._arc_radius * (1.0 if k == 0 else 0.8)
            self.torques[k].set_data(cx + r * np.cos(ang), cy + r * np.sin(ang))
        if self.ghost is not None:
            if x_ghost is None:
                self.ghost.set_data([], [])
            else:
                (g1, h1), (g2, h2) = forward_kinematics(self.params, np.asarray(x_ghost)[:2])
                self.ghost.set_data([0.0, g1, g2], [0.0, h1, h2])
        if trail is not None:
            pts = np.asarray(trail, dtype=np.float64).reshape(-1, 2)
            self.trail_line.set_data(pts[:, 0], pts[:, 1])
        elif self._use_trail:
            self._trail.append((x2, y2))
            pts = np.array(self._trail)
            self.trail_line.set_data(pts[:, 0], pts[:, 1])
        text = "" if t is None else f"t = {t:.2f} s"
        if tau is not None:
            text += "".join(f"\nu{k + 1} = {u[k]:+.2f} N m" for k in range(2)
                            if self._limit[k] > 1e-6 and (k == 1 or u[k] != 0.0))
        self.label.set_text(text)
        return self.artists


class FrameRenderer:
    """RGB frames (h, w, 3) uint8 of the pendulum from one Agg canvas reused across frames.

    Parameters
    ----------
    params : ModelParams
        The pendulum drawn.
    size : tuple of int
        (width, height) in pixels, 16...4096 each.
    trail : int
        Tip positions kept by the artist (0: none).
    title : str
        Title above the picture.
    ghost : bool
        Draw the reference's ghost given to :meth:`frame`.
    """

    def __init__(self, params: ModelParams, size: tuple[int, int] = (400, 400), *,
                 trail: int = 0, title: str = "", ghost: bool = False) -> None:
        w, h = (int(s) for s in size)
        if not (16 <= w <= 4096 and 16 <= h <= 4096):
            raise OptionError(f"frame size must be 16...4096 pixels a side, got {size}")
        dpi = 100
        self.figure = Figure(figsize=(w / dpi, h / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.figure)
        top = 0.9 if title else 0.98
        ax = self.figure.add_axes((0.02, 0.02, 0.96, top - 0.02))
        ax.set_xticks([])
        ax.set_yticks([])
        if title:
            ax.set_title(title, fontsize=8)
        self.artist = PendulumArtist(ax, params, trail=trail, animated=True, ghost=ghost)
        self.canvas.draw()
        self._background = self.canvas.copy_from_bbox(self.figure.bbox)
        self._ax = ax
        fontsize_px = float(self.artist.label.get_fontsize()) * dpi / 72.0
        self._font = ImageFont.truetype(font_manager.findfont("DejaVu Sans"),
                                        round(fontsize_px))
        x0, y0 = ax.transAxes.transform((0.02, 0.98))
        self._label_xy = (float(x0), float(h - y0))  # Pillow's y runs down

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of a frame in pixels."""
        w, h = self.canvas.get_width_height()
        return int(w), int(h)

    def frame(self, x: ArrayLike, t: float | None = None, tau: ArrayLike | None = None, *,
              x_ghost: ArrayLike | None = None, trail: ArrayLike | None = None) -> np.ndarray:
        """The frame (h, w, 3) uint8 of state ``x`` (4,) at time ``t`` with torque ``tau`` (2,).

        ``x_ghost`` and ``trail`` as in :meth:`PendulumArtist.update`; the picture of
        :meth:`image` as a (writable) array.
        """
        return np.array(self.image(x, t, tau, x_ghost=x_ghost, trail=trail))

    def image(self, x: ArrayLike, t: float | None = None, tau: ArrayLike | None = None, *,
              x_ghost: ArrayLike | None = None, trail: ArrayLike | None = None) -> Image.Image:
        """The frame of :meth:`frame` as a Pillow RGB image (what the GIF writer takes).

        The label (time, torques) is drawn by Pillow onto the blitted picture: matplotlib's
        text layout would cost more than the rest of the frame. Pillow also drops the
        canvas's alpha (a copy in C; numpy's strided copy cost a third of the frame).
        """
        self.canvas.restore_region(self._background)
        label = self.artist.label
        for a in self.artist.update(x, t, tau, x_ghost=x_ghost, trail=trail):
            if a is not label:
                self._ax.draw_artist(a)
        w, h = self.size
        image = Image.frombuffer("RGBA", (w, h), self.canvas.buffer_rgba(), "raw", "RGBA", 0,
                                 1).convert("RGB")
        text = label.get_text()
        if text:
            ImageDraw.Draw(image).multiline_text(self._label_xy, text, fill=(0, 0, 0),
                                                 font=self._font, spacing=2)
        return image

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
