"""An exclusive lock on an output folder, so two runs never write one checkpoint.

:func:`folder_lock` takes a non-blocking ``flock`` on ``FOLDER/.pendulab.lock`` and writes
the holder's pid and command into it; a second process is refused at once with a message
naming the first. The file is removed when the lock is released, and the kernel releases
the lock when its process ends, however it ends (the file a SIGKILL leaves is no lock). The
same thread may take a lock it holds again.
"""

from __future__ import annotations

import os
import shlex
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

from ..errors import OptionError

try:
    import fcntl
except ImportError:  # pragma: no cover - not on Windows: no locking there
    fcntl = None  # type: ignore[assignment]

__all__ = ["LOCK_FILE", "folder_lock"]

LOCK_FILE = ".pendulab.lock"

_held: dict[str, tuple[int, int]] = {}  # folder -> (thread id, depth)
_guard = threading.Lock()


def _command() -> str:
    argv = [Path(sys.argv[0]).name if sys.argv and sys.argv[0] else "python"] + sys.argv[1:]
    text = shlex.join(argv)
    return text if len(text) <= 200 else text[:197] + "..."


@contextmanager
def folder_lock(folder: str | os.PathLike[str]) -> Iterator[None]:
    """Hold the folder's lock for the block, or raise :class:`OptionError` naming the holder.

    Parameters
    ----------
    folder : str or os.PathLike
        The run's output directory (``--out``), created if needed.
    """
    key = str(Path(folder).resolve())
    me = threading.get_ident()
    with _guard:
        owner, depth = _held.get(key, (me, 0))
        if owner != me:
            raise OptionError(f"{folder} is in use by another run of this process; "
                              "use another --out")
        if depth:
            _held[key] = (me, depth + 1)
    if depth:  # already ours: nothing more to take
        try:
            yield
        finally:
            with _guard:
                _held[key] = (me, depth)
        return
    f = _open_locked(Path(folder))
    with _guard:
        _held[key] = (me, 1)
    try:
        yield
    finally:
        with _guard:
            del _held[key]
        _release(f)


def _open_locked(folder: Path) -> IO[str]:
    """The lock file, opened and locked.

    A file the holder removed while we took it (its release) is not the lock any more: take
    the new one.
    """
    path = (folder / LOCK_FILE).absolute()
    for _ in range(100):
        f = _try_lock(folder, path)
        mine, now = os.fstat(f.fileno()), _stat(path)
        if now is not None and (now.st_dev, now.st_ino) == (mine.st_dev, mine.st_ino):
            break
        f.close()
    else:  # pragma: no cover - a hundred lost races
        raise OptionError(f"{folder}: could not take its lock {LOCK_FILE}; try again")
    f.seek(0)
    f.truncate()
    f.write(f"pid {os.getpid()}: {_command()}\n")
    f.flush()
    return f


def _stat(path: Path) -> os.stat_result | None:
    try:
        return os.stat(path)
    except FileNotFoundError:
        return None


def _try_lock(folder: Path, path: Path) -> IO[str]:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        f = path.open("a+")
    except OSError as exc:
        raise OptionError(f"{folder}: cannot create the folder or its lock file {LOCK_FILE} "
                          f"({exc.strerror})") from None
    if fcntl is None:  # pragma: no cover
        return f
    try:
        fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        f.seek(0)
        holder = f.read().strip() or "a process that has not written its pid yet"
        f.close()
        raise OptionError(f"{folder} is in use by another pendulab run ({holder}); wait for "
                          "it to end or use another --out") from None
    return f


def _release(f: IO[str]) -> None:
    """Remove the lock file (while still holding it, see :func:`_open_locked`), unlock."""
    try:
        os.unlink(f.name)
    except OSError:
        pass
    f.close()
