"""The paper's full robustness study: 5 controllers x 2 robots x 2 models (SPEC.md 8)."""

from __future__ import annotations

import concurrent.futures as cf
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .. import __version__
from ..control.registry import controller_record
from ..control.swingup import SWINGUP_CONTROLLERS, nominal_trajectory
from ..interrupts import sigterm_as_interrupt
from ..io import staged, write_json
from .lock import folder_lock
from .protocol import Protocol, load_protocol
from .report import write_benchmark_outputs, write_tables
from .result import BenchmarkResult
from .runner import run_benchmark
from .tasks import BenchmarkSpec, ControllerSpec

__all__ = ["study_specs", "run_study", "benchmark_folder"]

ROBOTS = ("acrobot", "pendubot")
MODELS = ("M1", "M2")


def study_specs(protocol: str | Protocol = "paper",
                controllers: Sequence[str] = SWINGUP_CONTROLLERS,
                robots: Sequence[str] = ROBOTS, models: Sequence[str] = MODELS,
                seed: int = 0) -> list[BenchmarkSpec]:
    """The benchmarks of the study, in a fixed order.

    ``protocol`` is a shipped name, a YAML file or a :class:`Protocol`. A protocol with a
    fixed nominal model (the leaderboards') runs each robot and controller once, whatever
    ``models`` says.
    """
    proto = load_protocol(protocol)
    specs = []
    for model in (models if proto.model is None else models[:1]):
        for robot in robots:
            for name in controllers:
                x0 = controller_record(name).x0
                specs.append(BenchmarkSpec(proto, robot, model, ControllerSpec(name, x0=x0), seed))
    return specs


def prepare_nominals(specs: list[BenchmarkSpec]) -> None:
    """Compute (and cache) every nominal trajectory once, before workers need them."""
    for spec in specs:
        if controller_record(spec.controller.name).nominal:
            nominal_trajectory(spec.nominal_params())


def benchmark_folder(spec: BenchmarkSpec) -> str:
    """The folder of a benchmark in a study: ``controller_robot_model``.

    The model is the nominal model the protocol uses, ``/`` as ``_``; a plug-in
    ``dir/file.py:make`` is named ``file.py_make``.
    """
    model = (spec.protocol.model or spec.model).replace("/", "_")
    name = spec.controller.name.replace("\\", "/").rsplit("/", 1)[-1]  # a plug-in file's name
    return f"{re.sub(r'[^A-Za-z0-9._-]', '_', name)}_{spec.robot}_{model}"


def run_study(out: str | Path, executor: cf.Executor | None = None, *,
              specs: list[BenchmarkSpec] | None = None, progress: bool = True,
              figures: bool = True) -> list[BenchmarkResult]:
    """Run every benchmark (each resumable in its own folder), then write the summaries.

    They are the combined table, ``result.json`` (one summary per benchmark) and the
    figures. ``specs`` defaults to :func:`study_specs`. ``out`` is locked for the whole
    study; a SIGTERM is handled like Ctrl-C.
    """
    out = Path(out)
    specs = specs if specs is not None else study_specs()
    with sigterm_as_interrupt(), folder_lock(out):
        return _run_study(out, executor, specs, progress, figures)


def _run_study(out: Path, executor: cf.Executor | None, specs: list[BenchmarkSpec],
               progress: bool, figures: bool) -> list[BenchmarkResult]:
    prepare_nominals(specs)
    results: list[BenchmarkResult] = []
    summaries: list[dict[str, Any]] = []
    for spec in specs:
        sub = out / benchmark_folder(spec)
        sub.mkdir(parents=True, exist_ok=True)
        res = run_benchmark(spec, sub, executor, progress=progress)
        write_benchmark_outputs(res, sub, figures=figures)
        results.append(res)
        crit = res.criteria().values()
        summaries.append({"folder": sub.name, "controller": spec.controller.name,
                          "robot": spec.robot, "model": res.info["model"],
                          "score": res.score, "category_scores": res.category_scores(),
                          "successes": sum(c.count for c in crit),
                          "total": sum(c.total for c in crit),
                          "wall_time_total": res.info["wall_time_total"]})
    with staged(out) as folder:
        files = write_tables(results, folder)
        write_json(folder.file("result.json"), {
            "command": "study", "protocol": specs[0].protocol.name if specs else None,
            "protocol_version": specs[0].protocol.version if specs else None,
            "seed": specs[0].seed if specs else None, "software_version": __version__,
            "benchmarks": summaries, "files": files})
        if figures:
            from ..viz.benchmark import plot_category_scores  # lazy: matplotlib only for figures

            for model in sorted({r.info["model"] for r in results}):
                mine = [r for r in results if r.info["model"] == model]
                plot_category_scores(
                    mine, folder.file(f"category_scores_{model.replace('/', '_')}.png"))
    return results
