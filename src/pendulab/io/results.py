"""Result files: ``result.json`` with numpy-aware encoding, and stale outputs."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DataFormatError

__all__ = ["write_json", "read_json", "to_jsonable", "discard"]


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays and paths (recursively) to JSON types."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        value = float(obj)
        return value if np.isfinite(value) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def write_json(path: str | os.PathLike, data: dict) -> Path:
    """Write ``data`` as indented JSON; non-finite floats become ``null``.

    The file is replaced at once (written beside it, then renamed), so an interrupted write
    leaves the previous file, never a truncated one.
    """
    path = Path(path)
    text = json.dumps(to_jsonable(data), indent=2, allow_nan=False) + "\n"
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)
    return path


def read_json(path: str | os.PathLike) -> dict:
    """Read a JSON file, with a clear error for a missing or malformed file."""
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except OSError as exc:
        raise DataFormatError(f"cannot read {path}: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise DataFormatError(f"{path} is not valid JSON: {exc}") from None


def discard(out: str | os.PathLike, *names: str) -> None:
    """Remove files ``names`` of an earlier run in ``out`` that this run does not write.

    They would otherwise sit beside results they do not belong to.
    """
    for name in names:
        (Path(out) / name).unlink(missing_ok=True)
