"""Plots and animations (matplotlib lives here and in the CLI only)."""

from .animation import animate, ffmpeg_available
from .timeseries import plot_result, plot_timeseries

__all__ = ["animate", "ffmpeg_available", "plot_result", "plot_timeseries"]
