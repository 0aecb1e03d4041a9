"""Executors for independent simulation tasks: serial, local processes, or a Dask cluster.

Every parallel part of pendulab (benchmarks, design grids, tuning) takes a
``concurrent.futures.Executor`` from :func:`make_executor`. Workers pin BLAS to one thread:
with many small linear-algebra calls per simulation, BLAS threading is pure overhead.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import re
from contextlib import contextmanager

from .errors import OptionError, require
from .limits import MAX_WORKERS, check_size

__all__ = ["pin_blas_threads", "make_executor", "SerialExecutor", "executor_scope"]

_BLAS_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def pin_blas_threads() -> None:
    """Limit BLAS/OpenMP to one thread in this process (worker initializer)."""
    for var in _BLAS_VARS:
        os.environ[var] = "1"
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - threadpoolctl is a dependency
        return
    threadpool_limits(1)


class SerialExecutor(cf.Executor):
    """Runs each task at submission, in this process (same API as the pools). Errors are
    delivered through the future; an interrupt (Ctrl-C) propagates at once."""

    def submit(self, fn, /, *args, **kwargs):
        future: cf.Future = cf.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as exc:  # noqa: BLE001 - delivered through the future
            future.set_exception(exc)
        return future


def make_executor(workers: int = 1, scheduler: str | None = None) -> cf.Executor:
    """``SerialExecutor`` for 1 worker, a process pool for more, or a Dask cluster's executor.

    ``scheduler`` is a Dask scheduler address (``tcp://HOST:PORT``) or a
    ``distributed.Client``; it needs the optional extra ``distributed``.
    """
    if scheduler is not None:
        if workers != 1:
            raise OptionError("--workers does not apply with --scheduler: the cluster's "
                              "workers run the tasks")
        distributed = require("distributed", "distributed", "running on a Dask cluster")
        client = scheduler if isinstance(scheduler, distributed.Client) else \
            _connect(distributed, scheduler)
        client.run(pin_blas_threads)
        return client.get_executor()
    if workers < 1:
        raise OptionError(f"--workers must be at least 1, got {workers}")
    check_size(workers, MAX_WORKERS, "worker processes", f"--workers {workers}")
    if workers == 1:
        return SerialExecutor()
    return cf.ProcessPoolExecutor(max_workers=workers, initializer=pin_blas_threads)


#: A Dask scheduler address: protocol://host:port.
_ADDRESS = re.compile(r"^[a-z]+://[^\s/:]+:\d+$")
#: Seconds to wait for a Dask scheduler.
CONNECT_TIMEOUT = 10.0


def _connect(distributed, address: str):
    """A ``distributed.Client`` of ``address``, or :class:`OptionError` saying why not."""
    if not isinstance(address, str) or not _ADDRESS.match(address):
        raise OptionError(f"--scheduler must be an address like tcp://HOST:PORT, got "
                          f"{address!r}")
    try:
        return distributed.Client(address, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as exc:
        raise OptionError(f"--scheduler {address}: cannot reach the Dask scheduler within "
                          f"{CONNECT_TIMEOUT:g} s ({type(exc).__name__}: "
                          f"{' '.join(str(exc).split())})") from None


@contextmanager
def executor_scope(workers: int = 1, scheduler=None):
    """Context manager around :func:`make_executor` that shuts local pools down."""
    ex = make_executor(workers, scheduler)
    try:
        yield ex
    finally:
        ex.shutdown(wait=True, cancel_futures=True) if not scheduler else None
