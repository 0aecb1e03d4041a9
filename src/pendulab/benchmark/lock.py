"""An exclusive lock on an output folder, so two runs never write one checkpoint.

:func:`folder_lock` takes a non-blocking ``flock`` on ``FOLDER/.pendulab.lock`` and writes
the holder's pid and command into it; a second process is refused at once with a message
naming the first. The kernel releases the lock when its process ends, however it ends
(a SIGKILL leaves no stale lock). The same thread may take a lock it holds again.
"""

from __future__ import annotations

import os
import shlex
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ..errors import OptionError

try:
    import fcntl
except ImportError:  # pragma: no cover - not on Windows: no locking there
    fcntl = None

__all__ = ["LOCK_FILE", "folder_lock"]

LOCK_FILE = ".pendulab.lock"

_held: dict[str, tuple[int, int]] = {}  # folder -> (thread id, depth)
_guard = threading.Lock()


def _command() -> str:
    argv = [Path(sys.argv[0]).name if sys.argv and sys.argv[0] else "python"] + sys.argv[1:]
    text = shlex.join(argv)
    return text if len(text) <= 200 else text[:197] + "..."


@contextmanager
def folder_lock(folder: str | os.PathLike) -> Iterator[None]:
    """Hold the folder's lock for the block, or raise :class:`OptionError` naming the holder.

    Parameters
    ----------
    folder : the run's output directory (``--out``), created if needed.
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
        f.close()  # releases the flock


def _open_locked(folder: Path):
    path = folder / LOCK_FILE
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
    f.seek(0)
    f.truncate()
    f.write(f"pid {os.getpid()}: {_command()}\n")
    f.flush()
    return f
