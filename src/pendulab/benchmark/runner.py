"""Running a benchmark's tasks through an executor, with per-task checkpoints.

Finished tasks are appended to ``OUT/tasks.jsonl`` (see :mod:`.checkpoint`: keyed by the
values that determine the results, flushed to disk), so an interrupted benchmark resumes
without redoing finished simulations. Each run that finishes (or is interrupted: Ctrl-C,
SIGTERM, an exception) appends a ``{"session": {...}}`` line with its wall time, so the
total wall time of a benchmark run in several sessions is known. ``OUT`` is locked for
the run (:mod:`.lock`): a second run on it is refused.
"""

from __future__ import annotations

import concurrent.futures as cf
import itertools
import math
import os
import time
from dataclasses import fields
from pathlib import Path
from typing import Any, TypeVar

from ..interrupts import sigterm_as_interrupt
from ..parallel import SerialExecutor
from .checkpoint import Checkpoint
from .lock import folder_lock
from .result import BenchmarkResult
from .tasks import BenchmarkSpec, Task, TaskResult, benchmark_controller, make_tasks, run_task

__all__ = ["run_benchmark", "load_checkpoint"]

CHECKPOINT = "tasks.jsonl"

T = TypeVar("T")

_FIELDS = tuple(f.name for f in fields(TaskResult))


def _run_chunk(spec: BenchmarkSpec, tasks: list[Task]) -> list[TaskResult]:
    return [run_task(spec, t) for t in tasks]


def _task_result(row: dict[str, Any], tasks: list[Task]) -> TaskResult:
    """The task record ``row`` of a checkpoint as a result of one of ``tasks``."""
    missing = [k for k in _FIELDS if k not in row]
    unknown = [k for k in row if k not in _FIELDS]
    if missing or unknown:
        names = missing or unknown
        raise ValueError(f"{'missing' if missing else 'unknown'} field"
                         f"{'s' if len(names) > 1 else ''} {', '.join(names[:4])}"
                         f"{', ...' if len(names) > 4 else ''}")
    index = row["index"]
    task = tasks[index] if isinstance(index, int) and 0 <= index < len(tasks) else None
    if task is None or (row["criterion"], row["value_index"], row["variant"],
                        row["repetition"]) != (task.criterion, task.value_index, task.variant,
                                               task.repetition):
        raise ValueError(f"task {index!r} is not a task of this protocol")
    fields_: dict[str, Any] = dict(row, value=math.nan if row["value"] is None else row["value"])
    return TaskResult(**fields_)


def _row(result: TaskResult) -> dict[str, Any]:
    return {k: (None if isinstance(v, float) and v != v else v)
            for k, v in result.to_dict().items()}


def _checkpoint(out: str | os.PathLike[str], spec: BenchmarkSpec) -> Checkpoint:
    return Checkpoint(Path(out) / CHECKPOINT, spec.identity())


def _read(ckpt: Checkpoint, tasks: list[Task]
          ) -> tuple[dict[int, TaskResult], list[dict[str, Any]]]:
    rows, sessions = ckpt.read(lambda row: _task_result(row, tasks))
    return {r.index: r for r in rows}, sessions


def load_checkpoint(path: str | os.PathLike[str], spec: BenchmarkSpec
                    ) -> dict[int, TaskResult]:
    """Finished tasks of the benchmark ``spec`` in the checkpoint file ``path``, by index.

    Empty if there is none; refuses another benchmark's checkpoint or a damaged one
    (:class:`OptionError`, :class:`DataFormatError`).
    """
    ckpt = Checkpoint(path, spec.identity())
    return _read(ckpt, make_tasks(spec.protocol))[0]


def make_chunks(tasks: list[T], workers: int, chunk_size: int | None = None,
                max_size: int = 25) -> list[list[T]]:
    """Split ``tasks`` (in order) into the chunks sent to workers.

    With ``chunk_size``, chunks of that size. Otherwise guided: each chunk takes a quarter
    of the remaining tasks per worker, at most ``max_size``, so chunks shrink to single
    tasks towards the end and no worker idles long while the last chunk runs.
    """
    chunks: list[list[T]] = []
    i = 0
    while i < len(tasks):
        size = chunk_size or max(1, min(max_size, (len(tasks) - i) // (4 * max(1, workers))))
        chunks.append(tasks[i:i + size])
        i += size
    return chunks


def run_benchmark(spec: BenchmarkSpec, out: str | os.PathLike[str] | None = None,
                  executor: cf.Executor | None = None, *, chunk_size: int | None = None,
                  progress: bool = True, fresh: bool = False,
                  max_tasks: int | None = None) -> BenchmarkResult:
    """Run (or resume) a benchmark; returns the aggregated :class:`BenchmarkResult`.

    ``out`` holds the checkpoint (none without ``out``) and is locked while the benchmark
    runs; ``executor`` defaults to serial; ``max_tasks`` stops after that many new tasks
    (for tests and partial runs); ``fresh`` starts over once the controller is built,
    keeping the old checkpoint as ``tasks.jsonl.bak``. A SIGTERM is handled like Ctrl-C
    (the session is recorded, then :class:`~pendulab.interrupts.Terminated` is raised).
    """
    spec = spec.pinned()  # every task uses the model values the checkpoint is keyed by
    with sigterm_as_interrupt():
        if out is None:
            return _run(spec, None, executor, chunk_size, progress, fresh, max_tasks)
        with folder_lock(out):
            return _run(spec, _checkpoint(out, spec), executor, chunk_size, progress, fresh,
                        max_tasks)


def _run(spec: BenchmarkSpec, ckpt: Checkpoint | None, executor: cf.Executor | None,
         chunk_size: int | None, progress: bool, fresh: bool,
         max_tasks: int | None) -> BenchmarkResult:
    executor = executor or SerialExecutor()
    tasks = make_tasks(spec.protocol)
    done: dict[int, TaskResult] = {}
    sessions: list[dict[str, Any]] = []
    if ckpt is not None and not fresh:
        done, sessions = _read(ckpt, tasks)
    pending = [t for t in tasks if t.index not in done]
    if max_tasks is not None:
        pending = pending[:max_tasks]
    if pending:  # a controller that cannot be built fails here, not in every task
        benchmark_controller(spec)
    if fresh and ckpt is not None:  # start over, keeping the old tasks
        ckpt.backup()
    workers = getattr(executor, "_max_workers", 1)
    chunks = make_chunks(pending, workers, chunk_size)
    start = time.perf_counter()
    from tqdm.auto import tqdm  # asyncio and all: only where a run shows its progress

    bar = tqdm(total=len(tasks), initial=len(done), disable=not progress, unit="sim",
               desc=f"{spec.controller.name} {spec.robot} {spec.protocol.model or spec.model}")
    # A serial executor runs a chunk as it is submitted: submit one at a time, so each is
    # checkpointed before the next runs (and Ctrl-C stops the run). Pools take them all.
    window = 1 if isinstance(executor, SerialExecutor) else max(1, len(chunks))
    todo = iter(chunks)
    running: set[cf.Future[list[TaskResult]]] = set()
    n_new = 0
    try:
        for chunk in itertools.islice(todo, window):
            running.add(executor.submit(_run_chunk, spec, chunk))
        while running:
            finished, running = cf.wait(running, return_when=cf.FIRST_COMPLETED)
            for fut in finished:
                results = fut.result()
                for r in results:
                    done[r.index] = r
                n_new += len(results)
                if ckpt is not None:
                    ckpt.append([_row(r) for r in results])
                bar.update(len(results))
                following = next(todo, None)
                if following is not None:
                    running.add(executor.submit(_run_chunk, spec, following))
    finally:
        for fut in running:
            fut.cancel()
        bar.close()
        session = {"wall_time": time.perf_counter() - start, "tasks": n_new, "workers": workers}
        if ckpt is not None:
            if n_new:
                ckpt.append([{"session": session}])
            ckpt.close()
    totals = sessions + [session] if n_new else sessions
    info = {"robot": spec.robot, "model": spec.protocol.model or spec.model,
            "controller": spec.controller.name, "controller_options": spec.controller.options,
            "seed": spec.seed, "wall_time": session["wall_time"], "workers": workers,
            "wall_time_total": sum(r["wall_time"] for r in totals), "sessions": len(totals),
            "task_time": sum(r.wall_time for r in done.values()),
            "complete": len(done) == len(tasks)}
    return BenchmarkResult(spec.protocol, info, [done[i] for i in sorted(done)])
