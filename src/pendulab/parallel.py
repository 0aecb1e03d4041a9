"""Executors for independent simulation tasks: serial, local processes, or a Dask cluster.

Every parallel part of pendulab (benchmarks, design grids, tuning) takes a
``concurrent.futures.Executor`` from :func:`make_executor`. Workers pin BLAS to one thread:
with many small linear-algebra calls per simulation, BLAS threading is pure overhead. Local
workers die with their parent (:func:`die_with_parent`), and :func:`executor_scope` stops
them at once when the run is interrupted (Ctrl-C, SIGTERM) instead of waiting for them.
"""

from __future__ import annotations

import concurrent.futures as cf
import ctypes
import os
import re
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any, TypeVar

from .errors import OptionError, require
from .limits import MAX_WORKERS, check_size

if TYPE_CHECKING:
    from distributed import Client

__all__ = ["pin_blas_threads", "die_with_parent", "make_executor", "SerialExecutor",
           "executor_scope"]

_PR_SET_PDEATHSIG = 1

T = TypeVar("T")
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


def die_with_parent(poll: float = 0.5) -> None:
    """Make this process end when its parent does (a pool worker whose parent was killed).

    On Linux, ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` has the kernel kill it at once (it fires
    when the *thread* that started the process ends: pools start their workers from the
    thread that first submits). Everywhere, a daemon thread also checks every ``poll``
    seconds whether the process was handed to a new parent, and exits if so.
    """
    parent = os.getppid()
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL))
        except (OSError, AttributeError):  # pragma: no cover - no prctl in this libc
            pass

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(poll)
        os._exit(1)

    threading.Thread(target=watch, name="die-with-parent", daemon=True).start()


def _init_worker() -> None:
    """Initialise a local pool worker.

    One BLAS thread, the default SIGTERM action (a forked worker inherits the parent's
    handler) and no life after the parent.
    """
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    pin_blas_threads()
    die_with_parent()


class SerialExecutor(cf.Executor):
    """Runs each task at submission, in this process (same API as the pools).

    Errors are delivered through the future; an interrupt (Ctrl-C) propagates at once.
    """

    def submit(self, fn: Callable[..., T], /, *args: Any, **kwargs: Any) -> cf.Future[T]:
        """Run ``fn(*args, **kwargs)`` now; return a finished future with its outcome."""
        future: cf.Future[T] = cf.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as exc:  # noqa: BLE001 - delivered through the future
            future.set_exception(exc)
        return future


def make_executor(workers: int = 1, scheduler: str | Client | None = None) -> cf.Executor:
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
    return cf.ProcessPoolExecutor(max_workers=workers, initializer=_init_worker)


def _stop_workers(ex: cf.Executor) -> None:
    """Terminate a process pool's workers (running tasks are lost; they are not waited for)."""
    processes = getattr(ex, "_processes", None) or {}  # no public API before Python 3.14
    for process in list(processes.values()):
        if process.is_alive():
            process.terminate()


#: A Dask scheduler address: protocol://host:port.
_ADDRESS = re.compile(r"^[a-z]+://[^\s/:]+:\d+$")
#: Seconds to wait for a Dask scheduler.
CONNECT_TIMEOUT = 10.0


def _connect(distributed: Any, address: str) -> Client:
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
def executor_scope(workers: int = 1, scheduler: str | Client | None = None
                   ) -> Iterator[cf.Executor]:
    """Context manager around :func:`make_executor` that shuts local pools down.

    When the block is interrupted, the pool is shut down at once, terminating its workers.
    """
    ex = make_executor(workers, scheduler)
    try:
        yield ex
    except KeyboardInterrupt:
        _stop_workers(ex)
        raise
    finally:
        ex.shutdown(wait=True, cancel_futures=True) if not scheduler else None
