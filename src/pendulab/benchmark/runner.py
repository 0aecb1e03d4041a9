"""Running a benchmark's tasks through an executor, with per-task checkpoints.

Finished tasks are appended to ``OUT/tasks.jsonl`` (one JSON line each, flushed to disk), so
an interrupted benchmark resumes without redoing finished simulations; a torn last line
(the process was killed while writing) is ignored. Each run that finishes (or is
interrupted by an exception) appends a ``{"session": {...}}`` line with its wall time, so the
total wall time of a benchmark run in several sessions is known.
"""

from __future__ import annotations

import concurrent.futures as cf
import itertools
import json
import os
import time
from pathlib import Path

from tqdm.auto import tqdm

from ..errors import DataFormatError, OptionError
from ..parallel import SerialExecutor
from .result import BenchmarkResult
from .tasks import BenchmarkSpec, Task, TaskResult, benchmark_controller, make_tasks, run_task

__all__ = ["run_benchmark", "load_checkpoint"]

CHECKPOINT = "tasks.jsonl"


def _run_chunk(spec: BenchmarkSpec, tasks: list[Task]) -> list[TaskResult]:
    return [run_task(spec, t) for t in tasks]


def load_checkpoint(path: Path, key: str) -> dict[int, TaskResult]:
    """Finished tasks of the benchmark ``key`` in a checkpoint file (empty if none)."""
    return _read_checkpoint(path, key)[0]


def _read_checkpoint(path: Path, key: str) -> tuple[dict[int, TaskResult], list[dict]]:
    """``(finished tasks by index, session records)`` of a checkpoint file."""
    done: dict[int, TaskResult] = {}
    sessions: list[dict] = []
    if not path.is_file():
        return done, sessions
    with path.open() as f:
        lines = f.read().splitlines()
    if not lines:
        return done, sessions
    try:
        head = json.loads(lines[0])
    except json.JSONDecodeError:
        raise DataFormatError(f"{path}: unreadable checkpoint header") from None
    if head.get("benchmark") != key:
        raise OptionError(f"{path} belongs to another benchmark (protocol, model, controller or "
                          "seed differ); use another --out directory or --fresh")
    for line in lines[1:]:
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue  # torn last line of a killed run
        if "session" in row:
            sessions.append(row["session"])
            continue
        done[row["index"]] = TaskResult(**{k: (float("nan") if k == "value" and v is None else v)
                                           for k, v in row.items()})
    return done, sessions


def _append(f, results: list[TaskResult]) -> None:
    for r in results:
        row = {k: (None if isinstance(v, float) and v != v else v) for k, v in r.to_dict().items()}
        f.write(json.dumps(row) + "\n")
    f.flush()
    os.fsync(f.fileno())


def make_chunks(tasks: list, workers: int, chunk_size: int | None = None,
                max_size: int = 25) -> list[list]:
    """Split ``tasks`` (in order) into the chunks sent to workers.

    With ``chunk_size``, chunks of that size. Otherwise guided: each chunk takes a quarter
    of the remaining tasks per worker, at most ``max_size``, so chunks shrink to single
    tasks towards the end and no worker idles long while the last chunk runs.
    """
    chunks, i = [], 0
    while i < len(tasks):
        size = chunk_size or max(1, min(max_size, (len(tasks) - i) // (4 * max(1, workers))))
        chunks.append(tasks[i:i + size])
        i += size
    return chunks


def run_benchmark(spec: BenchmarkSpec, out: str | os.PathLike | None = None,
                  executor: cf.Executor | None = None, *, chunk_size: int | None = None,
                  progress: bool = True, fresh: bool = False,
                  max_tasks: int | None = None) -> BenchmarkResult:
    """Run (or resume) a benchmark; returns the aggregated :class:`BenchmarkResult`.

    ``out`` holds the checkpoint (none without ``out``); ``executor`` defaults to serial;
    ``max_tasks`` stops after that many new tasks (for tests and partial runs); ``fresh``
    starts over once the controller is built, keeping the old checkpoint as
    ``tasks.jsonl.bak``.
    """
    executor = executor or SerialExecutor()
    tasks = make_tasks(spec.protocol)
    ckpt = None if out is None else Path(out) / CHECKPOINT
    done: dict[int, TaskResult] = {}
    sessions: list[dict] = []
    if ckpt is not None:
        ckpt.parent.mkdir(parents=True, exist_ok=True)
        if not fresh:
            done, sessions = _read_checkpoint(ckpt, spec.key)
    pending = [t for t in tasks if t.index not in done]
    if max_tasks is not None:
        pending = pending[:max_tasks]
    if pending:  # a controller that cannot be built fails here, not in every task
        benchmark_controller(spec)
    if fresh and ckpt is not None and ckpt.exists():  # start over, keeping the old tasks
        ckpt.replace(ckpt.with_name(CHECKPOINT + ".bak"))
    workers = getattr(executor, "_max_workers", 1)
    chunks = make_chunks(pending, workers, chunk_size)
    start = time.perf_counter()
    f = None
    if ckpt is not None:
        new_file = not ckpt.exists() or ckpt.stat().st_size == 0
        torn = not new_file and not ckpt.read_bytes().endswith(b"\n")
        f = ckpt.open("a")
        if torn:  # end the torn line of a killed run so the next record starts afresh
            f.write("\n")
        if new_file:
            f.write(json.dumps({"benchmark": spec.key, "protocol": spec.protocol.version}) + "\n")
            f.flush()
    bar = tqdm(total=len(tasks), initial=len(done), disable=not progress, unit="sim",
               desc=f"{spec.controller.name} {spec.robot} {spec.protocol.model or spec.model}")
    # A serial executor runs a chunk as it is submitted: submit one at a time, so each is
    # checkpointed before the next runs (and Ctrl-C stops the run). Pools take them all.
    window = 1 if isinstance(executor, SerialExecutor) else max(1, len(chunks))
    todo = iter(chunks)
    running: set = set()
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
                if f is not None:
                    _append(f, results)
                bar.update(len(results))
                chunk = next(todo, None)
                if chunk is not None:
                    running.add(executor.submit(_run_chunk, spec, chunk))
    finally:
        for fut in running:
            fut.cancel()
        bar.close()
        session = {"wall_time": time.perf_counter() - start, "tasks": n_new, "workers": workers}
        if f is not None:
            if n_new:
                f.write(json.dumps({"session": session}) + "\n")
            f.close()
    totals = sessions + [session] if n_new else sessions
    info = {"robot": spec.robot, "model": spec.protocol.model or spec.model,
            "controller": spec.controller.name, "controller_options": spec.controller.options,
            "seed": spec.seed, "wall_time": session["wall_time"], "workers": workers,
            "wall_time_total": sum(r["wall_time"] for r in totals), "sessions": len(totals),
            "task_time": sum(r.wall_time for r in done.values()),
            "complete": len(done) == len(tasks)}
    return BenchmarkResult(spec.protocol, info, [done[i] for i in sorted(done)])
