"""Trajectories in small lossless files: float64 bits, third differences, byte planes.

A nominal trajectory is smooth, so the bit patterns of neighbouring samples of one column
differ little: their third differences (modulo 2^64) are small integers, whose high bytes
are nearly all 0 or 255. Stored byte plane by byte plane, those compress well (a 6 s
swing-up at 1 ms with its gains: 477 kB as a compressed ``npz`` of the floats, 260 kB
packed). Reading undoes each step exactly, so the floats come back bit for bit.

The file is an ``npz`` (deflate) holding, per field of :data:`FIELDS` that is set, the
planes (8, columns, samples) ``uint8`` and the field's shape.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..errors import DataFormatError
from .trajectory import Trajectory

__all__ = ["FIELDS", "write_packed", "read_packed"]

#: The :class:`Trajectory` arrays a packed file holds (``K``, ``k`` when set).
FIELDS = ("t", "X", "U", "K", "k")
_ORDER = 3  # differences taken; the third gave the smallest file of one, two, three


def _pack(a: np.ndarray) -> np.ndarray:
    """Byte planes (8, m, n) of the ``_ORDER``-th differences of ``a``'s columns (n, ...)."""
    cols = np.ascontiguousarray(a.reshape(a.shape[0], -1).T, dtype="<f8")  # (m, n)
    d = cols.view("<u8").copy()
    for _ in range(_ORDER):
        d[:, 1:] = d[:, 1:] - d[:, :-1]  # modulo 2^64
    return np.ascontiguousarray(d.view(np.uint8).reshape(*d.shape, 8).transpose(2, 0, 1))


def _unpack(planes: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """The array of ``shape`` that :func:`_pack` turned into ``planes``."""
    d = np.ascontiguousarray(planes.transpose(1, 2, 0)).view("<u8")[..., 0]
    for _ in range(_ORDER):
        d = np.cumsum(d, axis=1, dtype="<u8")  # modulo 2^64, the inverse of one difference
    return np.ascontiguousarray(d.view("<f8").T, dtype=np.float64).reshape(shape)


def write_packed(traj: Trajectory, path: str | os.PathLike) -> Path:
    """Write ``traj``'s arrays (:data:`FIELDS`) to ``path`` (``.npz``); returns the path."""
    arrays: dict[str, np.ndarray] = {}
    for name in FIELDS:
        value = getattr(traj, name)
        if value is not None:
            a = np.asarray(value, dtype=np.float64)
            arrays[name] = _pack(a)
            arrays[f"{name}_shape"] = np.array(a.shape, dtype=np.int64)
    path = Path(path)
    np.savez_compressed(path, **arrays)  # type: ignore[arg-type]
    return path


def read_packed(path: str | os.PathLike) -> Trajectory:
    """The trajectory :func:`write_packed` wrote to ``path``, bit for bit.

    Raises :class:`~pendulab.errors.DataFormatError` for a file that is not one.
    """
    try:
        with np.load(path) as data:
            fields = {name: _unpack(data[name], tuple(int(s) for s in data[f"{name}_shape"]))
                      for name in FIELDS if name in data.files}
    except (OSError, ValueError, KeyError) as exc:
        raise DataFormatError(f"{path}: not a packed trajectory ({exc})") from None
    if not {"t", "X", "U"} <= fields.keys():
        raise DataFormatError(f"{path}: a packed trajectory needs t, X and U")
    return Trajectory(t=fields["t"], X=fields["X"], U=fields["U"], K=fields.get("K"),
                      k=fields.get("k"), metadata={"source": str(path)})
