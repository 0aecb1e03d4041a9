"""Plots and animations (matplotlib lives here and in the CLI only)."""

from .animation import animate, ffmpeg_available
from .benchmark import plot_category_scores, plot_relative_costs
from .compare import plot_runs_overlay
from .roa import plot_roa_slices, plot_volume_map
from .sysid import plot_friction, plot_torque_fit, plot_torque_scatter
from .timeseries import plot_result, plot_timeseries

__all__ = ["animate", "ffmpeg_available", "plot_category_scores", "plot_friction",
           "plot_relative_costs", "plot_result", "plot_runs_overlay", "plot_roa_slices",
           "plot_timeseries", "plot_torque_fit", "plot_torque_scatter", "plot_volume_map"]
