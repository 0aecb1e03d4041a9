"""The one line a first run prints while numba compiles the kernels it needs.

numba caches compiled kernels on disk (``cache=True``, in the folder
:func:`pendulab._configure_numba_cache` chose); a first run, or the first after a source
edit, compiles them, which takes tens of seconds. :func:`compile_notice` looks for the
cache index of each kernel a job needs and, when one is missing, says so with an estimate:
the time the last cold run took (kept beside the cache folders), else :data:`DEFAULT_S`.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TextIO

__all__ = ["uncached", "compile_notice", "DEFAULT_S"]

#: Estimate (s) before any cold run was timed here: the compiling part of the main job's
#: first run on 2 cores (about 14 s of its 17 s of CPU, the default nominal shipped;
#: docs/simulation.md).
DEFAULT_S = 15.0
_RECORD = "first-run-seconds.json"


def uncached(kernels: Iterable[Any]) -> list[str]:
    """Names of the numba dispatchers in ``kernels`` without an on-disk cache index."""
    missing = []
    for kernel in kernels:
        cache = getattr(kernel, "_cache", None)
        index = getattr(getattr(cache, "_cache_file", None), "_index_path", None)
        if index is None or not os.path.isfile(index):
            missing.append(getattr(kernel, "__qualname__", repr(kernel)))
    return missing


def _record_path() -> Path | None:
    folder = os.environ.get("NUMBA_CACHE_DIR")
    return Path(folder).parent / _RECORD if folder else None


def _estimate(job: str) -> float:
    path = _record_path()
    try:
        return float(json.loads(path.read_text())[job]) if path is not None else DEFAULT_S
    except (OSError, ValueError, KeyError, TypeError):
        return DEFAULT_S


def _remember(job: str, seconds: float) -> None:
    path = _record_path()
    if path is None:
        return
    try:
        data = json.loads(path.read_text()) if path.is_file() else {}
        data = data if isinstance(data, dict) else {}
        data[job] = round(seconds, 1)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(data))
    except (OSError, ValueError):
        pass  # an estimate only: never fail the run for it


@contextmanager
def compile_notice(job: str, kernels: Iterable[Any],
                   stream: TextIO | None = None) -> Iterator[bool]:
    """Around the part of ``job`` that compiles ``kernels``: one line when they are not cached.

    Yields whether the cache was cold; a cold block's duration becomes the next estimate.
    """
    missing = uncached(kernels)
    if missing:
        print(f"first run: compiling numba kernels ({len(missing)} not cached), about "
              f"{_estimate(job):.0f} s once; later runs load them from the cache",
              file=stream or sys.stderr, flush=True)
    start = time.perf_counter()
    yield bool(missing)
    if missing:
        _remember(job, time.perf_counter() - start)
