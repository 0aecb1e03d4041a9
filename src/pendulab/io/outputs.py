"""Output folders written all at once: a failed run leaves the previous run's files intact.

A command writes its files into a staging folder inside ``--out`` (see :func:`staged`); on
success they replace the previous files (one rename each, nothing copied), on failure the
staging folder is removed, so ``--out`` never holds a mix of two runs. Files in ``--out`` that
the command does not write (a benchmark's checkpoint, the user's own files) are untouched.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from ..errors import OptionError

__all__ = ["OutputFolder", "staged", "STAGING_PREFIX"]

#: Name prefix of the staging folders (followed by the writing process's id).
STAGING_PREFIX = ".pendulab-staging-"


class OutputFolder:
    """The output folder ``path`` of one run, with its staging folder :attr:`stage`.

    Write each file to :meth:`file` (in the staging folder) and record it by :meth:`final`
    (its path once committed); :meth:`discard` names files of an earlier run that this run
    does not write. Use it through :func:`staged`.
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        if str(path) == "":
            raise OptionError("--out must name a directory, got an empty path")
        if self.path.exists() and not self.path.is_dir():
            raise OptionError(f"--out {self.path} exists and is not a directory")
        self._created = _first_missing(self.path)
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            self._remove_created()
            raise OptionError(f"--out {self.path}: cannot create the directory "
                              f"({exc.strerror or exc})") from None
        try:
            _remove_orphans(self.path)
            self.stage = Path(tempfile.mkdtemp(prefix=f"{STAGING_PREFIX}{os.getpid()}-",
                                               dir=self.path))
        except OSError as exc:
            self._remove_created()
            raise OptionError(f"--out {self.path}: the directory is not writable "
                              f"({exc.strerror or exc})") from None
        self._discard: set[str] = set()

    def file(self, name: str) -> Path:
        """Where to write the output file ``name`` (in the staging folder)."""
        return self.stage / name

    def final(self, path: str | os.PathLike) -> str:
        """The path a staged file will have in :attr:`path` once committed."""
        return str(self.path / Path(path).relative_to(self.stage))

    def discard(self, *names: str) -> None:
        """Remove these files of an earlier run on :meth:`commit` (unless written again)."""
        self._discard.update(names)

    @property
    def empty(self) -> bool:
        """Whether nothing has been staged yet."""
        return not any(self.stage.iterdir())

    def commit(self) -> None:
        """Move the staged files into :attr:`path` and remove the discarded ones."""
        written = sorted(self.stage.iterdir())
        for item in written:
            item.replace(self.path / item.name)
        for name in self._discard - {item.name for item in written}:
            if not (self.path / name).is_dir():
                (self.path / name).unlink(missing_ok=True)
        self.stage.rmdir()

    def abort(self) -> None:
        """Remove the staging folder (and ``path`` itself if this run created it)."""
        shutil.rmtree(self.stage, ignore_errors=True)
        self._remove_created()

    def _remove_created(self) -> None:
        if self._created is None:
            return
        with contextlib.suppress(OSError):  # not empty: someone else wrote there
            for folder in (self.path, *self.path.parents):
                folder.rmdir()
                if folder == self._created:
                    break


@contextlib.contextmanager
def staged(path: str | os.PathLike, *, keep_on_error: bool = False) -> Iterator[OutputFolder]:
    """An :class:`OutputFolder` committed when the block ends normally, aborted on an error.

    ``keep_on_error`` commits what was staged even when the block raises (a rig run's
    recording is evidence worth keeping); a block that staged nothing changes nothing.
    """
    out = OutputFolder(path)
    try:
        yield out
    except BaseException:
        if keep_on_error and not out.empty:
            out.commit()
        else:
            out.abort()
        raise
    out.commit()


def _first_missing(path: Path) -> Path | None:
    """The outermost folder of ``path`` that does not exist yet (None: it exists)."""
    missing = None
    for folder in (path, *path.parents):
        if folder.exists():
            break
        missing = folder
    return missing


def _remove_orphans(folder: Path) -> None:
    """Remove staging folders left by killed processes."""
    for item in folder.glob(f"{STAGING_PREFIX}*"):
        pid = item.name[len(STAGING_PREFIX):].split("-")[0]
        if pid.isdigit() and not _alive(int(pid)):
            shutil.rmtree(item, ignore_errors=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # exists, owned by someone else
        return True
    return True
