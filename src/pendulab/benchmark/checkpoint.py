"""The checkpoint file of a resumable run: finished tasks, one JSON line each.

Line 1 is the header ``{"<what>": KEY, "identity": {...}}``: the *identity* holds the values
of everything that determines the results (for a benchmark: the protocol version, the
nominal model's parameters, the controller and its options, the seed, the software
version) and KEY is its hash. A checkpoint whose key differs is refused, naming what changed.
Then come task records and ``{"session": {...}}`` records. The header is written with the
first records, so a run that fails before its first task leaves no file. A torn last line
(the process was killed while writing) is ignored and cut off before the next records;
anything else that is not a record is refused with its line number and the way out.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any, TypeVar

from ..errors import DataFormatError, OptionError

__all__ = ["Checkpoint", "identity_key", "describe_changes"]

T = TypeVar("T")

_RECOVER = "rerun with --fresh (keeps a backup) or another --out"


def _jsonable(value: Any) -> Any:
    return value.tolist() if hasattr(value, "tolist") else str(value)


def _canonical(identity: dict[str, Any]) -> dict[str, Any]:
    """The identity as it reads back from JSON (tuples as lists, arrays as lists)."""
    out: dict[str, Any] = json.loads(json.dumps(identity, default=_jsonable))
    return out


def identity_key(identity: dict[str, Any]) -> str:
    """A 16-hex-digit hash of an identity's values."""
    text = json.dumps(_canonical(identity), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _show(value: Any, width: int = 40) -> str:
    text = value if isinstance(value, str) else json.dumps(value)
    return text if len(text) <= width else text[:width - 3] + "..."


def describe_changes(old: dict[str, Any], new: dict[str, Any]) -> str:
    """What differs between two identities, as a phrase.

    For example ``the model changed (I2 0.05 -> 0.06) and the seed changed (0 -> 1)``; for a
    mapping, the entries that differ.
    """
    parts = []
    for name in list(new) + [k for k in old if k not in new]:
        a, b = old.get(name), new.get(name)
        if a == b:
            continue
        if isinstance(a, dict) and isinstance(b, dict):
            keys = list(b) + [k for k in a if k not in b]
            diff = [f"{k} {_show(a.get(k))} -> {_show(b.get(k))}" for k in keys
                    if a.get(k) != b.get(k)]
            more = f", ... ({len(diff)} entries)" if len(diff) > 3 else ""
            parts.append(f"the {name} changed ({', '.join(diff[:3])}{more})")
        else:
            parts.append(f"the {name} changed ({_show(a)} -> {_show(b)})")
    return " and ".join(parts) or "its key differs"


class Checkpoint:
    """The checkpoint ``path`` of the run ``identity`` (``what`` names the kind of run).

    Parameters
    ----------
    path : str or os.PathLike
        The JSONL file (``OUT/tasks.jsonl``).
    identity : dict
        The values that determine the results (JSON-able mapping, labels as keys).
    what : str
        The kind of run, the header's first key and the word in messages.
    """

    def __init__(self, path: str | os.PathLike[str], identity: dict[str, Any],
                 what: str = "benchmark") -> None:
        self.path = Path(path)
        self.identity = _canonical(identity)
        self.key = identity_key(identity)
        self.what = what
        self._file: IO[str] | None = None

    def _where(self, line: int | None = None) -> str:
        where = f"{self.path.name} in {self.path.parent}"
        return where if line is None else f"{where}, line {line}"

    def _bad(self, line: int, problem: str) -> DataFormatError:
        return DataFormatError(f"{self._where(line)} {problem}: the checkpoint is damaged; "
                               f"{_RECOVER}")

    def _record(self, raw: bytes, line: int) -> dict[str, Any]:
        try:
            value = json.loads(raw.decode())
        except UnicodeDecodeError:
            raise self._bad(line, "is not text") from None
        except json.JSONDecodeError:
            raise self._bad(line, "is not JSON") from None
        if not isinstance(value, dict):
            raise self._bad(line, f"is {_show(value, 20)}, not a record")
        return value

    def _check_header(self, header: dict[str, Any]) -> None:
        if self.what not in header:
            raise self._bad(1, f"is not the header of a {self.what} checkpoint")
        if header[self.what] == self.key:
            return
        if not isinstance(header.get("identity"), dict):
            raise OptionError(f"{self._where()} was written by an older pendulab that did not "
                              f"record the values it ran with; {_RECOVER}")
        raise OptionError(f"{self._where()} belongs to another {self.what}: "
                          f"{describe_changes(header['identity'], self.identity)}; {_RECOVER}")

    def _lines(self) -> list[bytes]:
        """The file's complete lines (none if there is no file)."""
        if self.path.is_dir():
            raise DataFormatError(f"{self.path} is a directory, not a checkpoint; {_RECOVER}")
        try:
            data = self.path.read_bytes()
        except FileNotFoundError:
            return []
        except OSError as exc:
            raise DataFormatError(f"{self.path}: cannot read the checkpoint "
                                  f"({exc.strerror})") from None
        lines = data.split(b"\n")
        torn = lines.pop()  # b"" after a final newline, else the torn line of a killed run
        if torn and not torn.startswith(b"{"):
            raise self._bad(len(lines) + 1, "is not a record")
        return lines

    def read(self, parse: Callable[[dict[str, Any]], T]
             ) -> tuple[list[T], list[dict[str, Any]]]:
        """``(task records, session records)``, each task record through ``parse``.

        Parameters
        ----------
        parse : callable
            Builds a task from its record; raises ``TypeError``, ``ValueError`` or
            ``KeyError`` for a record that is not one of this run's tasks.

        Raises
        ------
        OptionError
            For another run's checkpoint (naming what changed and the way out).
        DataFormatError
            For a damaged one (naming the line and the way out).
        """
        lines = self._lines()
        if not lines:
            return [], []
        self._check_header(self._record(lines[0], 1))
        tasks: list[T] = []
        sessions: list[dict[str, Any]] = []
        for n, raw in enumerate(lines[1:], start=2):
            record = self._record(raw, n)
            if self.what in record or "identity" in record:
                raise self._bad(n, "is a second header (did two runs write to this folder?)")
            if "session" in record:
                sessions.append(record["session"])
                continue
            try:
                tasks.append(parse(record))
            except (TypeError, ValueError, KeyError) as exc:
                raise self._bad(n, f"is not a task record ({exc})") from None
        return tasks, sessions

    def backup(self) -> None:
        """Move the checkpoint (file or whatever is in its place) to ``<name>.bak``."""
        if not (self.path.exists() or self.path.is_symlink()):
            return
        try:
            self.path.replace(self.path.with_name(self.path.name + ".bak"))
        except OSError as exc:
            raise OptionError(f"{self.path}: cannot keep it as {self.path.name}.bak "
                              f"({exc.strerror}); move it away yourself") from None

    def append(self, records: list[dict[str, Any]]) -> None:
        """Append records, flushed to disk.

        The first call writes the header if the file has none and cuts off a torn last line.
        """
        if self._file is None:
            self._file = self._open()
        file = self._file
        for record in records:
            file.write(json.dumps(record) + "\n")
        file.flush()
        os.fsync(file.fileno())

    def _open(self) -> IO[str]:
        try:
            data = self.path.read_bytes() if self.path.exists() else b""
            keep = data.rfind(b"\n") + 1
            if keep < len(data):
                os.truncate(self.path, keep)
            f = self.path.open("a")
        except OSError as exc:
            raise OptionError(f"{self.path}: cannot write the checkpoint ({exc.strerror})") \
                from None
        if keep == 0:
            f.write(json.dumps({self.what: self.key, "identity": self.identity}) + "\n")
        return f

    def close(self) -> None:
        """Close the file (a later :meth:`append` opens it again)."""
        if self._file is not None:
            self._file.close()
            self._file = None
