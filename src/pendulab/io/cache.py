"""By-value disk caches: read, else compute and write atomically; bounded, LRU eviction.

One implementation serves every cache of results keyed by the value of their inputs (the
nominal trajectories, the TVLQR designs, the plan library: ``PENDULAB_CACHE/<kind>``).

- **Read**: the file is loaded if it is there (its mtime is then set to now: the last use);
  a file that is missing, gone meanwhile or unreadable is computed again.
- **Write**: to a temporary file of this process beside it, then renamed over it, so a
  parallel worker reads the old file, the new one or none, never half of one.
- **Eviction**: after a write, the folder's files beyond its size bound go, least recently
  used first (by mtime), never the one just written. Deleting a file another process has
  open does not disturb its read (POSIX keeps the data until it closes it); one about to
  open it finds it gone and computes it again. A file used since the listing (its mtime
  changed) is kept. Temporary files of other processes are left alone (and not counted)
  unless older than :data:`STALE_TMP_S`: a crashed writer's, deleted.

The bound is :data:`DEFAULT_MAX_MB` megabytes (10^6 bytes) per cache folder, or the
environment variable :data:`MAX_MB_VARIABLE` (``0``: no cache kept beyond the file just
written).
"""

from __future__ import annotations

import contextlib
import os
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from ..errors import OptionError

__all__ = ["cached_value", "evict", "cache_limit", "DEFAULT_MAX_MB", "MAX_MB_VARIABLE",
           "STALE_TMP_S"]

#: Default size bound of one cache folder (MB).
DEFAULT_MAX_MB = 500.0
#: The environment variable overriding :data:`DEFAULT_MAX_MB`.
MAX_MB_VARIABLE = "PENDULAB_CACHE_MAX_MB"
#: Age (s) from which another process's temporary file counts as left by a crashed writer.
STALE_TMP_S = 3600.0
_TMP = ".tmp"

T = TypeVar("T")


def cache_limit() -> int:
    """The size bound of one cache folder (bytes), from :data:`MAX_MB_VARIABLE`.

    Returns
    -------
    int
        Bytes (default :data:`DEFAULT_MAX_MB` MB).

    Raises
    ------
    OptionError
        If the variable is not a number of megabytes >= 0.
    """
    text = os.environ.get(MAX_MB_VARIABLE)
    if text is None or not text.strip():
        return int(DEFAULT_MAX_MB * 1e6)
    try:
        mb = float(text)
    except ValueError:
        mb = float("nan")
    if not mb >= 0 or mb == float("inf"):
        raise OptionError(f"{MAX_MB_VARIABLE} must be a number of megabytes >= 0, got {text!r}")
    return int(mb * 1e6)


def _temporary(path: Path) -> Path:
    """The temporary file of this process and thread for ``path`` (same folder and suffix)."""
    return path.with_name(f"{path.stem}.{os.getpid()}-{threading.get_ident()}{_TMP}"
                          f"{path.suffix}")


def evict(folder: str | os.PathLike, max_bytes: int, keep: str | os.PathLike | None = None
          ) -> list[Path]:
    """Delete the least recently used files of ``folder`` until it holds ``max_bytes``.

    Parameters
    ----------
    folder : path
        The cache folder (its files; subfolders are not counted).
    max_bytes : int
        The bound (bytes).
    keep : path, optional
        A file never deleted (the one just written).

    Returns
    -------
    list of Path
        The files deleted: stale temporary files (:data:`STALE_TMP_S`), then the least
        recently used, oldest first.
    """
    now = time.time()
    keep_path = None if keep is None else Path(keep).resolve()
    entries = []
    deleted: list[Path] = []
    try:
        listing = list(os.scandir(os.fspath(folder)))
    except OSError:
        return deleted
    for entry in listing:
        try:
            if not entry.is_file(follow_symlinks=False):
                continue
            st = entry.stat(follow_symlinks=False)
        except OSError:
            continue  # gone meanwhile
        path = Path(entry.path)
        if _TMP not in path.name:
            entries.append((st.st_mtime_ns, st.st_size, path))
        elif now - st.st_mtime >= STALE_TMP_S:  # a crashed writer's: garbage
            try:
                os.unlink(path)
                deleted.append(path)
            except OSError:
                pass
        # else another writer's, in progress: not counted, not touched
    total = sum(size for _, size, _ in entries)
    for mtime, size, path in sorted(entries, key=lambda e: (e[0], e[2].name)):
        if total <= max_bytes:
            break
        if keep_path is not None and path.resolve() == keep_path:
            continue
        try:
            if os.stat(path).st_mtime_ns != mtime:
                continue  # used since the listing: now among the newest
            os.unlink(path)
        except OSError:
            continue  # gone meanwhile (another evictor): its bytes are gone all the same
        total -= size
        deleted.append(path)
    return deleted


def cached_value(path: str | os.PathLike | None, compute: Callable[[], T],
                 read: Callable[[Path], T], write: Callable[[T, Path], Any], *,
                 unreadable: tuple[type[BaseException], ...] = ()) -> T:
    """The value cached at ``path`` if it is there, else ``compute()``, then written.

    Parameters
    ----------
    path : path or None
        The cache file (``None``: no cache, just ``compute()``).
    compute : callable
        ``compute() -> value``.
    read : callable
        ``read(path) -> value``; a missing file raises :class:`FileNotFoundError`.
    write : callable
        ``write(value, path)``: writes the file ``path`` (a temporary name with
        ``path``'s suffix; what it returns is ignored).
    unreadable : tuple of exception types
        What ``read`` raises for a file it cannot read (beyond a missing one), which is
        then computed again and replaced.

    Returns
    -------
    value
        Read, or computed (and written, atomically; the folder then evicted to
        :func:`cache_limit`, least recently used first). A failed write only loses the
        cache entry.

    Raises
    ------
    OptionError
        If :data:`MAX_MB_VARIABLE` is not a number of megabytes >= 0 (before any work).
    """
    if path is None:
        return compute()
    limit = cache_limit()  # a bad bound is an error before the work, not after
    path = Path(path)
    missing: tuple[type[BaseException], ...] = (FileNotFoundError, *unreadable)
    try:
        value = read(path)
    except missing:
        pass  # not cached, evicted meanwhile, or unreadable: compute it
    else:
        try:
            os.utime(path)  # the last use, for the eviction
        except OSError:
            pass  # evicted since the read: the value is read all the same
        return value
    value = compute()
    tmp = _temporary(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write(value, tmp)
        os.replace(tmp, path)
    except OSError:  # a cache only: never fail the computation for it
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
        return value
    evict(path.parent, limit, keep=path)
    return value
