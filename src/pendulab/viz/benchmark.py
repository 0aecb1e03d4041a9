"""Figures of robustness benchmarks: category-score bars and relative-cost curves."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .figure import finish  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..benchmark.protocol import Criterion
    from ..benchmark.result import BenchmarkResult

__all__ = ["plot_category_scores", "plot_relative_costs"]


def plot_category_scores(results: Sequence[BenchmarkResult],
                         path: str | os.PathLike | None = None) -> Figure:
    """Grouped bars: one group per category, one bar per benchmark (controller, robot, model)."""
    cats = list(results[0].protocol.categories)
    fig, ax = plt.subplots(figsize=(max(6, 1.6 * len(cats)), 3.6))
    width = 0.8 / max(1, len(results))
    for i, r in enumerate(results):
        scores = r.category_scores()
        label = f"{r.info.get('controller')} {r.info.get('robot')} {r.info.get('model')}"
        ax.bar(np.arange(len(cats)) + i * width, [scores[c] for c in cats], width, label=label)
    ax.set_xticks(np.arange(len(cats)) + 0.4 - width / 2, cats, rotation=15)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("score")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(axis="y", alpha=0.3)
    return finish(fig, path)


_AXIS_LABELS = {"meas_noise_vel": "velocity noise std (rad/s)",
                "torque_noise": "torque noise std (N m)", "torque_response": "k_resp",
                "delay": "delay (s)"}


def _axis_label(criterion: Criterion) -> str:
    """The varied quantity of a protocol criterion, with its unit."""
    if criterion.kind == "model":
        return f"{criterion.quantity} / nominal" if criterion.relative else criterion.quantity
    return _AXIS_LABELS.get(criterion.kind, criterion.kind)


def plot_relative_costs(result: BenchmarkResult, path: str | os.PathLike | None = None
                        ) -> Figure:
    """Relative cost ``J / J_nominal`` against the varied quantity, one panel per criterion.

    Failed values are marked with crosses (at the bottom edge where the run has no cost).
    """
    specs = {c.name: c for c in result.protocol.criteria}
    crit = [c for c in result.criteria().values() if c.values and not np.isnan(c.values[0])]
    cols = 4
    rows = int(np.ceil(len(crit) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.6 * rows), squeeze=False)
    for ax, c in zip(axes.flat, crit):
        for variant in c.variants:
            rel = np.array([np.nan if v is None else v for v in c.relative_cost[variant]])
            ok = np.array(c.level_success[variant])
            ax.plot(c.values, rel, "-", lw=1, label=variant if len(c.variants) > 1 else None)
            ax.plot(np.array(c.values)[ok], rel[ok], "o", ms=3, color="C2")
            values = np.array(c.values)
            costly = ~ok & ~np.isnan(rel)
            ax.plot(values[costly], rel[costly], "x", ms=4, color="C3")
            no_cost = ~ok & np.isnan(rel)
            if no_cost.any():  # (an empty unclipped line would stretch the layout)
                ax.plot(values[no_cost], np.full(no_cost.sum(), 0.03), "x", ms=4, color="C3",
                        transform=ax.get_xaxis_transform(), clip_on=False)
        ax.set_title(f"{c.name} ({c.count}/{c.total})", fontsize=9)
        ax.set_xlabel(_axis_label(specs[c.name]), fontsize=8)
        ax.set_ylabel("J / J_nominal", fontsize=8)
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
        if len(c.variants) > 1:
            ax.legend(fontsize=6)
    for ax in list(axes.flat)[len(crit):]:
        ax.axis("off")
    fig.suptitle(f"relative cost: {result.info.get('controller')} {result.info.get('robot')} "
                 f"{result.info.get('model')}", fontsize=10)
    return finish(fig, path)
