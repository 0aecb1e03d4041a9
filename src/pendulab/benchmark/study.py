"""The paper's full robustness study: 5 controllers x 2 robots x 2 models (SPEC.md 8)."""

from __future__ import annotations

import concurrent.futures as cf
from pathlib import Path

from ..control.swingup import SWINGUP_CONTROLLERS, nominal_trajectory
from .protocol import get_protocol, start_state
from .report import write_benchmark_outputs, write_tables
from .result import BenchmarkResult
from .runner import run_benchmark
from .tasks import BenchmarkSpec, ControllerSpec

__all__ = ["study_specs", "run_study"]

ROBOTS = ("acrobot", "pendubot")
MODELS = ("M1", "M2")


def study_specs(protocol: str = "paper", controllers=SWINGUP_CONTROLLERS, robots=ROBOTS,
                models=MODELS, seed: int = 0) -> list[BenchmarkSpec]:
    """The benchmarks of the study, in a fixed order. A protocol with a fixed nominal model
    (the leaderboards') runs each robot and controller once, whatever ``models`` says."""
    proto = get_protocol(protocol)
    specs = []
    for model in (models if proto.model is None else models[:1]):
        for robot in robots:
            for name in controllers:
                specs.append(BenchmarkSpec(proto, robot, model,
                                           ControllerSpec(name, x0=start_state(name)), seed))
    return specs


def prepare_nominals(specs: list[BenchmarkSpec]) -> None:
    """Compute (and cache) every nominal trajectory once, before workers need them."""
    for spec in specs:
        if spec.controller.name not in ("pfl", "ilqr-mpc-free"):
            nominal_trajectory(spec.nominal_params())


def run_study(out: str | Path, executor: cf.Executor | None = None, *, specs=None,
              progress: bool = True, figures: bool = True) -> list[BenchmarkResult]:
    """Run every benchmark (each resumable in its own folder) and write the combined table."""
    out = Path(out)
    specs = specs if specs is not None else study_specs()
    prepare_nominals(specs)
    results = []
    for spec in specs:
        sub = out / f"{spec.controller.name}_{spec.robot}_{spec.model}"
        sub.mkdir(parents=True, exist_ok=True)
        res = run_benchmark(spec, sub, executor, progress=progress)
        write_benchmark_outputs(res, sub, figures=figures)
        results.append(res)
    write_tables(results, out)
    if figures:
        from ..viz.benchmark import plot_category_scores

        for model in sorted({r.info["model"] for r in results}):
            mine = [r for r in results if r.info["model"] == model]
            plot_category_scores(mine, out / f"category_scores_{model.replace('/', '_')}.png")
    return results
