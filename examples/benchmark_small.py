"""A small robustness benchmark: the paper's protocol cut down, LQR balancing the pendubot.

The paper's criteria (model parameters, velocity noise, torque noise and response, delay)
with three values each and short runs from near the top, run in parallel
workers; prints the success table and plots the relative cost against each varied quantity.
"""

import argparse
import os
from pathlib import Path

import numpy as np

from pendulab.benchmark import (
    BenchmarkSpec,
    ControllerSpec,
    Criterion,
    RunSettings,
    get_protocol,
    run_benchmark,
    success_table,
    table_markdown,
)
from pendulab.viz import plot_relative_costs

FAST = os.environ.get("PENDULAB_EXAMPLES_FAST") == "1"  # the smoke run of CI
parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", type=Path, default=Path("out/examples/benchmark_small"))
out = parser.parse_args().out
out.mkdir(parents=True, exist_ok=True)

paper = get_protocol("paper")
criteria = tuple(Criterion(c.name, c.category, c.kind, (c.values[0], c.values[10], c.values[-1]),
                           c.quantity, c.relative, min(c.repetitions, 1 if FAST else 3),
                           c.variants) for c in paper.criteria)
protocol = paper.with_changes(criteria=criteria, run=RunSettings(1.0 if FAST else 3.0, 0.002),
                              success_rule="final", eps=(0.35, 0.35, 1.0, 1.0))
spec = BenchmarkSpec(protocol, "pendubot", "M2",
                     ControllerSpec("lqr", {"Q": [10, 10, 1, 1], "R": 1.0},
                                    x0=(np.pi - 0.15, 0.15, 0.0, 0.0)), seed=0)
result = run_benchmark(spec, progress=False)
plot_relative_costs(result, out / "benchmark_small.png")
print(table_markdown(*success_table([result])))
