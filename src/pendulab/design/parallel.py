"""Parallel evaluation over worker processes with one BLAS thread each and a progress bar."""

from __future__ import annotations

import contextlib
import multiprocessing
import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, TypeVar

from tqdm.auto import tqdm

from ..errors import OptionError
from ..limits import MAX_WORKERS, check_size

T = TypeVar("T")

__all__ = ["WorkerPool", "BLAS_THREAD_VARIABLES"]

#: Environment variables that fix the thread count of the common BLAS/OpenMP runtimes.
BLAS_THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                         "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS", "BLIS_NUM_THREADS")


def _init_worker() -> None:
    """Worker initializer: one BLAS thread.

    Through threadpoolctl if installed, else the variables, which the spawned interpreter
    already inherited before it imported numpy.
    """
    for name in BLAS_THREAD_VARIABLES:
        os.environ[name] = "1"
    with contextlib.suppress(ImportError):
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)


@contextlib.contextmanager
def _single_threaded_environment() -> Iterator[None]:
    """Set the BLAS variables to 1 while workers are spawned; restore them afterwards.

    Spawned workers inherit the environment before they import numpy.
    """
    saved = {name: os.environ.get(name) for name in BLAS_THREAD_VARIABLES}
    os.environ.update({name: "1" for name in BLAS_THREAD_VARIABLES})
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


class WorkerPool:
    """``workers`` spawned processes (``workers <= 1``: evaluate in this process).

    Use as a context manager; :meth:`map` keeps the order of its items.
    """

    def __init__(self, workers: int = 1, progress: bool = True) -> None:
        if int(workers) != workers or workers < 1:
            raise OptionError(f"workers must be a positive integer, got {workers}")
        check_size(workers, MAX_WORKERS, "worker processes", f"workers {workers}")
        self.workers, self.progress = int(workers), progress
        self._pool: ProcessPoolExecutor | None = None
        self._env = contextlib.ExitStack()

    def __enter__(self) -> WorkerPool:
        if self.workers > 1:
            self._env.enter_context(_single_threaded_environment())
            self._pool = ProcessPoolExecutor(self.workers, multiprocessing.get_context("spawn"),
                                             initializer=_init_worker)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
            self._pool = None
        self._env.close()

    def map(self, fn: Callable[..., T], items: Iterable[Sequence[Any]],
            desc: str | None = None) -> list[T]:
        """``[fn(*item) for item in items]``, in parallel when the pool has workers."""
        items = list(items)
        bar = tqdm(total=len(items), desc=desc, disable=not self.progress, leave=False)
        with bar:
            if self._pool is None:
                results = []
                for item in items:
                    results.append(fn(*item))
                    bar.update()
                return results
            futures = {self._pool.submit(fn, *item): k for k, item in enumerate(items)}
            done: list[T | None] = [None] * len(items)
            for future in as_completed(futures):
                done[futures[future]] = future.result()
                bar.update()
            return done  # type: ignore[return-value]  # every slot is filled
