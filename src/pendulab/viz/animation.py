"""Animation of the two links, written as GIF (Pillow) or MP4 (ffmpeg, where available).

Frames come from one reused Agg canvas (:class:`~pendulab.viz.render.FrameRenderer`, blitted,
a few milliseconds each), as Pillow images; a GIF gets one adaptive palette, computed once
from a few frames spread over the run (drawn once, kept for the GIF), and every frame is
mapped onto it without dithering (fast, and no flicker between frames). The default 20
frames/s is a whole number of the GIF's centiseconds per frame (the playback keeps time).
Each frame shows both links in their own colours, the torque of each driven joint as an
arc, the reference's ghost (the nominal, when given) and a trail of the tip at the
simulation's resolution.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Callable
from pathlib import Path

import numpy as np
from PIL import Image

from .._typing import ArrayLike
from ..dynamics import forward_kinematics
from ..errors import OptionError
from ..params import ModelParams
from .render import FrameRenderer

__all__ = ["animate", "ffmpeg_available", "frame_indices", "DEFAULT_FPS"]

#: Frames per second by default: 5 cs a frame in a GIF (25 frames/s cost a quarter more).
DEFAULT_FPS = 20
#: Colours in a GIF's adaptive palette (the picture has few: links, ghost, text, blends).
PALETTE_COLORS = 64


def ffmpeg_available() -> bool:
    """Whether MP4 output is possible (an ``ffmpeg`` executable is on the PATH)."""
    return shutil.which("ffmpeg") is not None


def frame_indices(t: np.ndarray, fps: float, t_end: float) -> np.ndarray:
    """Row of ``t`` (n,) shown by each frame: the first at or after each ``1/fps`` tick."""
    frame_t = np.arange(t[0], t_end + 1e-9, 1.0 / fps)
    return np.minimum(np.searchsorted(t, frame_t), len(t) - 1)


def animate(params: ModelParams, t: ArrayLike, x: ArrayLike, path: str | os.PathLike, *,
            u: ArrayLike | None = None, x_des: ArrayLike | None = None,
            t_des: ArrayLike | None = None, fps: int = DEFAULT_FPS,
            max_seconds: float | None = None, title: str = "", tail: float = 0.5,
            size: int = 360) -> Path:
    """Write an animation of the pendulum for states ``x`` (n, 4) at times ``t`` (n,).

    Parameters
    ----------
    params : ModelParams
        The pendulum drawn (link lengths, torque limits for the arcs).
    t, x : array_like
        Times (n,) in s and states (n, 4).
    path : path-like
        Output; the format follows the suffix (``.gif`` or ``.mp4``).
    u : array_like, optional
        Applied torques (n, 2) in N m, drawn as arcs at the joints and printed.
    x_des, t_des : array_like, optional
        A reference (the nominal) drawn as a grey ghost: states (m, 4) at times (m,)
        (default ``t``); held at its last state after its end.
    fps : int
        Frames per second of the playback (one frame per ``1/fps`` of simulated time;
        default :data:`DEFAULT_FPS`).
    max_seconds : float, optional
        Animate only the first seconds.
    title : str
        Title above the picture.
    tail : float
        Seconds of the tip's path drawn behind it.
    size : int
        Width and height of the frames in pixels.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    if path.suffix not in (".gif", ".mp4"):
        raise OptionError(f"animation path must end in .gif or .mp4, got {path.name}")
    if path.suffix == ".mp4" and not ffmpeg_available():
        raise OptionError("MP4 output needs ffmpeg on the PATH; write a .gif instead")
    if not (np.isfinite(fps) and fps > 0):
        raise OptionError(f"fps must be a positive number, got {fps}")
    t, x = np.asarray(t, dtype=np.float64), np.asarray(x, dtype=np.float64)
    t_end = t[-1] if max_seconds is None else min(t[-1], t[0] + max_seconds)
    idx = frame_indices(t, fps, t_end)
    tips = forward_kinematics(params, x[:, :2])[:, 1]  # (n, 2)
    trail_step = max(1, int(round(0.005 / max(float(np.median(np.diff(t))), 1e-9))))
    n_tail = int(np.searchsorted(t, t[0] + tail))  # rows of the trail
    ghost = None
    if x_des is not None:
        xd = np.asarray(x_des, dtype=np.float64)
        td = t if t_des is None else np.asarray(t_des, dtype=np.float64)
        ghost = xd[np.minimum(np.searchsorted(td, t[idx] - 1e-9), len(td) - 1)]
    uu = None if u is None else np.asarray(u, dtype=np.float64)
    renderer = FrameRenderer(params, (size, size), title=title, ghost=ghost is not None)

    def frame(f: int) -> Image.Image:
        i = idx[f]
        return renderer.image(x[i], t[i], None if uu is None else uu[i],
                              x_ghost=None if ghost is None else ghost[f],
                              trail=tips[max(0, i - n_tail):i + 1:trail_step])

    try:
        if path.suffix == ".gif":
            _write_gif(path, frame, len(idx), fps)
        else:
            _write_mp4(path, frame, len(idx), fps, renderer.size)
    finally:
        renderer.close()
    return path


def _palette(frames: list[Image.Image]) -> Image.Image:
    """One adaptive palette (P image) for frames like ``frames`` (a few RGB samples)."""
    w, h = frames[0].size
    mosaic = Image.new("RGB", (w, h * len(frames)))
    for k, im in enumerate(frames):
        mosaic.paste(im, (0, k * h))
    return mosaic.quantize(colors=PALETTE_COLORS, method=Image.Quantize.MEDIANCUT,
                           dither=Image.Dither.NONE)


def _write_gif(path: Path, frame: Callable[[int], Image.Image], n: int, fps: float) -> None:
    """Write ``n`` frames (``frame(i)``, an RGB image) as a looping GIF."""
    samples = {int(i): frame(int(i)) for i in np.linspace(0, n - 1, min(n, 8)).astype(int)}
    palette = _palette(list(samples.values()))
    images = [(samples[i] if i in samples else frame(i)).quantize(
        palette=palette, dither=Image.Dither.NONE) for i in range(n)]
    images[0].save(path, save_all=True, append_images=images[1:], loop=0,
                   duration=int(round(1000.0 / fps)), optimize=False)


def _write_mp4(path: Path, frame: Callable[[int], Image.Image], n: int, fps: float,
               size: tuple[int, int]) -> None:
    """Pipe ``n`` raw RGB frames into ffmpeg (H.264)."""
    w, h = size
    cmd = ["ffmpeg", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24",
           "-s", f"{w}x{h}", "-r", str(fps), "-i", "-", "-pix_fmt", "yuv420p",
           "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", str(path)]
    with subprocess.Popen(cmd, stdin=subprocess.PIPE) as proc:
        assert proc.stdin is not None
        for i in range(n):
            proc.stdin.write(frame(i).tobytes())
        proc.stdin.close()
        if proc.wait() != 0:
            raise OptionError(f"ffmpeg failed writing {path.name}")
