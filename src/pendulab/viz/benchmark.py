"""Figures of robustness benchmarks: category-score bars and relative-cost curves."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402

from .. import params as P  # noqa: E402
from ..errors import PendulabError  # noqa: E402
from ..params import ModelParams  # noqa: E402
from .figure import finish  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..benchmark.protocol import Criterion
    from ..benchmark.result import BenchmarkResult

__all__ = ["plot_category_scores", "plot_relative_costs", "design_value"]


def plot_category_scores(results: Sequence[BenchmarkResult],
                         path: str | os.PathLike | None = None) -> Figure:
    """Category scores in the style of the paper's Fig. 5.

    One panel per robot, a group of bars per category, one bar per benchmark (controller,
    and the model when the results have several), its score in percent written on it.
    """
    cats = list(results[0].protocol.categories)
    robots = list(dict.fromkeys(r.info.get("robot") for r in results))
    models = {r.info.get("model") for r in results}
    controllers = list(dict.fromkeys(
        (r.info.get("controller"), r.info.get("model") if len(models) > 1 else None)
        for r in results))
    fig, axes = plt.subplots(1, len(robots), squeeze=False, sharey=True,
                             figsize=(max(6.0, 0.5 * len(cats) * max(2, len(controllers)))
                                      * len(robots) / 2 + 2, 3.8))
    width = 0.8 / max(1, len(controllers))
    for ax, robot in zip(axes.flat, robots):
        for i, key in enumerate(controllers):
            mine = [r for r in results if r.info.get("robot") == robot
                    and (r.info.get("controller"), r.info.get("model") if len(models) > 1
                         else None) == key]
            if not mine:
                continue
            scores = mine[0].category_scores()
            heights = [100 * scores.get(c, 0.0) for c in cats]
            x = np.arange(len(cats)) + (i - (len(controllers) - 1) / 2) * width
            bars = ax.bar(x, heights, width, color=f"C{i}",
                          label=" ".join(str(k) for k in key if k is not None))
            if len(controllers) * len(cats) <= 40:
                ax.bar_label(bars, fmt="%.0f", fontsize=6, padding=1)
        ax.set_xticks(np.arange(len(cats)), [c.replace("_", " ") for c in cats], rotation=20,
                      fontsize=8)
        ax.set_ylim(0, 110)
        ax.set_title(str(robot), fontsize=10)
        ax.grid(axis="y", alpha=0.3)
    axes.flat[0].set_ylabel("robustness score (%)")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    if len(robots) > 1:
        handles, labels = [], []
        for ax in axes.flat:
            for h, lab in zip(*ax.get_legend_handles_labels()):
                if lab not in labels:
                    handles.append(h)
                    labels.append(lab)
    axes.flat[-1].legend(handles, labels, fontsize=7, loc="upper right")
    fig.suptitle(f"robustness categories ({results[0].protocol.name}, "
                 f"{', '.join(sorted(str(m) for m in models))})", fontsize=10)
    return finish(fig, path)


_AXIS_LABELS = {"meas_noise_vel": "velocity noise std (rad/s)",
                "torque_noise": "torque noise std (N m)", "torque_response": "k_resp",
                "delay": "delay (s)"}


def _axis_label(criterion: Criterion) -> str:
    """The varied quantity of a protocol criterion, with its unit."""
    if criterion.kind == "model":
        return f"{criterion.quantity} / nominal" if criterion.relative else criterion.quantity
    return _AXIS_LABELS.get(criterion.kind, criterion.kind)


#: The unperturbed value of each non-model criterion kind (the design model's).
_DESIGN_VALUES = {"meas_noise_vel": 0.0, "torque_noise": 0.0, "torque_response": 1.0,
                  "delay": 0.0}


def design_value(criterion: Criterion, nominal: ModelParams | None = None) -> float | None:
    """The value of a sweep that is the design model itself.

    1 for a relative model parameter, the ``nominal`` model's value for an absolute one, no
    noise, ``k_resp`` 1, no delay (None where unknown).
    """
    if criterion.kind == "model":
        if criterion.relative:
            return 1.0
        return None if nominal is None else float(getattr(nominal, criterion.quantity))
    return _DESIGN_VALUES.get(criterion.kind)


def _nominal_of(result: BenchmarkResult) -> ModelParams | None:
    """The benchmark's nominal model from its info (None if it cannot be loaded)."""
    try:
        return P.load(str(result.info.get("model")), robot=result.info.get("robot"),
                      variant=result.protocol.nominal_variant,
                      torque_limit=result.protocol.torque_limit)
    except PendulabError:
        return None


def plot_relative_costs(result: BenchmarkResult, path: str | os.PathLike | None = None,
                        nominal: ModelParams | None = None) -> Figure:
    """Relative cost ``J / J_nominal`` against the varied quantity, in the paper's Fig. 6 style.

    One panel per criterion; each value's background is green where the value
    counts as a success and red where it does not (one horizontal band per variant, the
    first at the bottom), a dotted line marks the design model's value
    (:func:`design_value`; ``nominal`` default: the benchmark's, loaded by name).
    Values without a cost (the run failed) leave a gap in the curve.
    """
    specs = {c.name: c for c in result.protocol.criteria}
    nominal = _nominal_of(result) if nominal is None else nominal
    crit = [c for c in result.criteria().values() if c.values and not np.isnan(c.values[0])]
    cols = min(4, max(1, len(crit)))
    rows = int(np.ceil(len(crit) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.6 * rows), squeeze=False)
    for ax, c in zip(axes.flat, crit):
        values = np.array(c.values, dtype=float)
        mids = (values[1:] + values[:-1]) / 2
        step = np.diff(values).min() if values.size > 1 else 1.0
        edges = np.concatenate([[values[0] - step / 2], mids, [values[-1] + step / 2]])
        n_var = len(c.variants)
        for k, variant in enumerate(c.variants):
            ok = np.array(c.level_success[variant])
            for j in range(values.size):
                ax.axvspan(edges[j], edges[j + 1], ymin=k / n_var, ymax=(k + 1) / n_var,
                           color="#7fc97f" if ok[j] else "#f08080", alpha=0.45, lw=0)
            rel = np.array([np.nan if v is None else v for v in c.relative_cost[variant]])
            ax.plot(values, rel, "o-", ms=2.5, lw=1.2, color=f"C{k}" if n_var > 1 else "k",
                    label=variant if n_var > 1 else None)
        mark = design_value(specs[c.name], nominal)
        if mark is not None:
            ax.axvline(mark, color="k", ls=":", lw=1.2)
        ax.set_xlim(edges[0], edges[-1])
        ax.set_title(f"{c.name} ({c.count}/{c.total})", fontsize=9)
        ax.set_xlabel(_axis_label(specs[c.name]), fontsize=8)
        ax.set_ylabel("J / J_nominal", fontsize=8)
        costs = np.array([v for var in c.variants for v in c.relative_cost[var]
                          if v is not None and v > 0])
        if costs.size and costs.max() > 10 * costs.min():  # log only over a decade or more
            ax.set_yscale("log")
            ax.yaxis.set_minor_formatter(NullFormatter())
        ax.ticklabel_format(axis="x", style="sci", scilimits=(-3, 4))  # Ir: 1e-4 N m s^2
        ax.grid(alpha=0.3)
        if n_var > 1:
            ax.legend(fontsize=6)
    for ax in list(axes.flat)[len(crit):]:
        ax.axis("off")
    fig.suptitle(f"relative cost: {result.info.get('controller')} {result.info.get('robot')} "
                 f"{result.info.get('model')} (green: success, red: failure; dotted: the "
                 "design model)", fontsize=10)
    return finish(fig, path)
