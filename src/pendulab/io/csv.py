"""Trajectory and experiment CSV files in the column layout of SPEC.md 11.

The community's tools write the same names, so their files load unchanged (including
headers with spaces after commas, and ``time`` columns that are not exactly uniform).
"""

from __future__ import annotations

import io as _io
import lzma
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Literal, overload

import numpy as np

from .._typing import ArrayLike
from ..errors import DataFormatError

__all__ = ["COLUMNS", "GROUPS", "read_csv", "write_csv", "group", "pick_group", "check_time"]

#: Every known column in file order (SPEC.md 11).
COLUMNS = (
    "time", "pos1", "pos2", "vel1", "vel2", "tau1", "tau2", "acc1", "acc2",
    "pos_meas1", "pos_meas2", "vel_meas1", "vel_meas2", "pos_filt1", "pos_filt2",
    "vel_filt1", "vel_filt2", "pos_des1", "pos_des2", "vel_des1", "vel_des2",
    "tau_con1", "tau_con2", "tau_fric1", "tau_fric2", "tau_meas1", "tau_meas2",
    "tau_des1", "tau_des2", "tau_pert1", "tau_pert2",
    "K11", "K12", "K13", "K14", "K21", "K22", "K23", "K24", "k1", "k2",
)
#: Names of column groups and their columns (a group is read as one (n, k) array).
GROUPS = {
    "x": ("pos1", "pos2", "vel1", "vel2"),
    "u": ("tau1", "tau2"),
    "acc": ("acc1", "acc2"),
    "x_meas": ("pos_meas1", "pos_meas2", "vel_meas1", "vel_meas2"),
    "x_filt": ("pos_filt1", "pos_filt2", "vel_filt1", "vel_filt2"),
    "x_des": ("pos_des1", "pos_des2", "vel_des1", "vel_des2"),
    "tau_con": ("tau_con1", "tau_con2"),
    "tau_fric": ("tau_fric1", "tau_fric2"),
    "tau_meas": ("tau_meas1", "tau_meas2"),
    "tau_des": ("tau_des1", "tau_des2"),
    "tau_pert": ("tau_pert1", "tau_pert2"),
    "K": ("K11", "K12", "K13", "K14", "K21", "K22", "K23", "K24"),
    "k": ("k1", "k2"),
}
_ORDER = {name: i for i, name in enumerate(COLUMNS)}


def read_csv(path: str | os.PathLike, required: tuple[str, ...] = ("time",),
             allow_unknown: bool = True, allow_empty: bool = False) -> dict[str, np.ndarray]:
    """Read a trajectory/experiment CSV into ``{column: (n,) float array}``.

    Raises :class:`DataFormatError` (naming the file, line and column) for a missing file,
    a missing required column, non-numeric or non-finite values, ragged rows, or no data
    rows (unless ``allow_empty``: then every column is an empty array). A ``.xz`` file is
    decompressed first (the shipped community trajectories).
    """
    path = Path(path)
    try:
        if path.suffix == ".xz":
            with lzma.open(path, "rt", encoding="utf-8") as fh:
                text = fh.read()
        else:
            text = path.read_text()
    except lzma.LZMAError as exc:
        raise DataFormatError(f"cannot read {path}: not an xz file ({exc})") from None
    except OSError as exc:
        raise DataFormatError(f"cannot read {path}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise DataFormatError(f"{path}: not a text (UTF-8) CSV file") from None
    if "\x00" in text:
        raise DataFormatError(f"{path}: not a text CSV file (binary data: NUL bytes)")
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise DataFormatError(f"{path}: empty file, expected a header line")
    header = [h.strip() for h in lines[0].lstrip("#").split(",")]
    if len(set(header)) != len(header):
        raise DataFormatError(f"{path}: duplicate column names in header {header}")
    unknown = [h for h in header if h not in _ORDER]
    if unknown and not allow_unknown:
        raise DataFormatError(f"{path}: unknown columns {unknown}")
    missing = [c for c in required if c not in header]
    if missing:
        raise DataFormatError(f"{path}: missing required columns {missing}; found {header}")
    body = "\n".join(lines[1:])
    if not body.strip():
        if allow_empty:
            return {name: np.zeros(0) for name in header}
        raise DataFormatError(f"{path}: no data rows")
    try:
        data = np.loadtxt(_io.StringIO(body), delimiter=",", ndmin=2, dtype=np.float64)
    except ValueError as exc:
        raise DataFormatError(f"{path}: malformed data ({exc})") from None
    if data.shape[1] != len(header):
        raise DataFormatError(
            f"{path}: {data.shape[1]} values per row but {len(header)} columns in the header")
    bad = ~np.isfinite(data)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise DataFormatError(f"{path}: non-finite value in column {header[col]!r} "
                              f"at data row {row + 1} (line {row + 2})")
    return {name: data[:, i].copy() for i, name in enumerate(header)}


def check_time(time: np.ndarray, source: str = "data", uniform: bool = False,
               rtol: float = 1e-6) -> float:
    """Check that ``time`` is finite and increases strictly; return the median step (s).

    ``uniform`` additionally requires equal steps within ``rtol`` of the median.
    """
    time = np.asarray(time, dtype=np.float64)
    if time.ndim != 1 or time.size < 2:
        raise DataFormatError(f"{source}: need at least 2 time samples, got {time.size}")
    if not np.all(np.isfinite(time)):
        i = int(np.argmin(np.isfinite(time)))
        raise DataFormatError(f"{source}: time sample {i} is not finite ({time[i]})")
    steps = np.diff(time)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        raise DataFormatError(f"{source}: time is not strictly increasing at sample {i + 1} "
                              f"({time[i]:.6g} s -> {time[i + 1]:.6g} s)")
    dt = float(np.median(steps))
    if uniform and np.max(np.abs(steps - dt)) > rtol * dt + 1e-12:
        i = int(np.argmax(np.abs(steps - dt)))
        raise DataFormatError(f"{source}: time steps are not uniform (step {i + 1} is "
                              f"{steps[i]:.6g} s, median {dt:.6g} s)")
    return dt


@overload
def group(columns: Mapping[str, np.ndarray], name: str,
          required: Literal[True] = True) -> np.ndarray: ...


@overload
def group(columns: Mapping[str, np.ndarray], name: str, required: bool) -> np.ndarray | None: ...


def group(columns: Mapping[str, np.ndarray], name: str, required: bool = True) -> np.ndarray | None:
    """Stack a column group (see :data:`GROUPS`) into an (n, k) array.

    A missing column raises :class:`DataFormatError`, or returns None if not ``required``.
    """
    names = GROUPS[name]
    present = [c in columns for c in names]
    if all(present):
        return np.stack([columns[c] for c in names], axis=-1)
    if required:
        missing = [c for c, p in zip(names, present) if not p]
        raise DataFormatError(f"missing columns {missing} (group {name!r})")
    return None


def pick_group(columns: Mapping[str, np.ndarray], prefixes: tuple[str, ...],
               source: str | os.PathLike, what: str) -> tuple[np.ndarray, str]:
    """The first present pair ``{prefix}1, {prefix}2`` as an (n, 2) array, and its prefix.

    Raises :class:`DataFormatError` naming ``source`` and ``what`` when none is present.
    """
    for prefix in prefixes:
        names = (f"{prefix}1", f"{prefix}2")
        if all(c in columns for c in names):
            return np.stack([columns[c] for c in names], axis=-1), prefix
    wanted = " or ".join(f"{p}1, {p}2" for p in prefixes)
    raise DataFormatError(f"{source}: no {what} columns ({wanted}); found {sorted(columns)}")


def write_csv(path: str | os.PathLike, columns: Mapping[str, ArrayLike | None]) -> Path:
    """Write columns (each (n,), or a group name with an (n, k) array) in SPEC order.

    Columns given as None are left out.
    """
    flat: dict[str, np.ndarray] = {}
    for name, values in columns.items():
        if values is None:
            continue
        arr = np.asarray(values, dtype=np.float64)
        if name in GROUPS:
            names = GROUPS[name]
            if arr.ndim != 2 or arr.shape[1] != len(names):
                raise DataFormatError(f"group {name!r} needs shape (n, {len(names)}), "
                                      f"got {arr.shape}")
            flat.update({c: arr[:, i] for i, c in enumerate(names)})
        elif name in _ORDER:
            flat[name] = arr.reshape(-1)
        else:
            raise DataFormatError(f"unknown column {name!r}")
    if "time" not in flat:
        raise DataFormatError("a trajectory CSV needs a 'time' column")
    lengths = {len(v) for v in flat.values()}
    if len(lengths) != 1:
        raise DataFormatError(f"columns have different lengths {sorted(lengths)}")
    order = sorted(flat, key=_ORDER.__getitem__)
    table = np.column_stack([flat[n] for n in order])
    path = Path(path)
    np.savetxt(path, table, delimiter=",", header=",".join(order), comments="", fmt="%.17g")
    return path
