"""ROA volume over a grid of link lengths (the heat map of SPEC.md 7)."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._typing import ArrayLike
from ..errors import DataFormatError, OptionError
from ..io.results import read_json, write_json
from ..limits import MAX_RUNS, check_size
from .parallel import WorkerPool
from .study import DesignStudy, points_to_arrays

__all__ = ["DesignMap", "volume_map", "length_grid"]


#: Longest link length (m) of a design (the map and the CMA-ES box).
MAX_LENGTH = 10.0


def length_grid(n: int = 50, low: float = 0.1, high: float = 0.4) -> np.ndarray:
    """``n`` link lengths from ``low`` to ``high`` (m), inclusive."""
    if n < 1 or not 0 < low <= high <= MAX_LENGTH:
        raise OptionError(f"need n >= 1 and 0 < low <= high <= {MAX_LENGTH:g} m, got n={n}, "
                          f"[{low}, {high}]")
    check_size(n * n, MAX_RUNS, "map cells", f"a grid of {n} lengths per link")
    return np.linspace(low, high, n)


@dataclass
class DesignMap:
    """ROA estimates on the grid ``l1`` (n1,) x ``l2`` (n2,) of link lengths in m.

    Arrays (n1, n2) of ``rho``, ``volume``, verification ``fraction`` and ``status``,
    per-cell ``seconds``; ``wall_time`` (s) of the whole map with ``workers`` processes.
    """

    study: DesignStudy
    l1: np.ndarray
    l2: np.ndarray
    rho: np.ndarray
    volume: np.ndarray
    fraction: np.ndarray
    status: np.ndarray
    seconds: np.ndarray
    wall_time: float = 0.0
    workers: int = 1
    meta: dict[str, Any] = field(default_factory=dict)

    def best(self, verified_only: bool = True) -> tuple[float, float, float]:
        """``(l1, l2, volume)`` of the grid cell with the largest volume.

        Only cells whose estimate passed its verification count, unless
        ``verified_only=False``.
        """
        vol = np.where(self.status == "verified", self.volume, -np.inf) if verified_only \
            else self.volume
        if not np.any(np.isfinite(vol)):
            raise OptionError("no grid cell has a verified estimate")
        i, j = np.unravel_index(np.argmax(vol), vol.shape)
        return float(self.l1[i]), float(self.l2[j]), float(self.volume[i, j])

    def to_dict(self) -> dict[str, Any]:
        """The map as a JSON-ready mapping (inverse of :meth:`from_dict`)."""
        return {"study": self.study.to_dict(), "l1": self.l1, "l2": self.l2, "rho": self.rho,
                "volume": self.volume, "fraction": self.fraction,
                "status": self.status.tolist(), "seconds": self.seconds,
                "wall_time": self.wall_time, "workers": self.workers, "meta": self.meta}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> DesignMap:
        """Rebuild a map from :meth:`to_dict`'s mapping (else :class:`DataFormatError`)."""
        try:
            arr = {k: np.asarray(data[k], dtype=np.float64)
                   for k in ("l1", "l2", "rho", "volume", "fraction", "seconds")}
            study = dict(data["study"])
            study["Q"] = tuple(study["Q"])
            return cls(DesignStudy(**study), status=np.asarray(data["status"], dtype=str),
                       wall_time=float(data["wall_time"]), workers=int(data["workers"]),
                       meta=dict(data.get("meta") or {}), **arr)
        except (KeyError, TypeError, ValueError) as exc:
            raise DataFormatError(f"not a design map: {exc!r}") from None

    def to_json(self, path: str | os.PathLike) -> Path:
        """Write the map as JSON to ``path``."""
        return write_json(path, self.to_dict())

    @classmethod
    def from_json(cls, path: str | os.PathLike) -> DesignMap:
        """Read a map written by :meth:`to_json`."""
        return cls.from_dict(read_json(path))


def volume_map(study: DesignStudy, l1: ArrayLike | None = None, l2: ArrayLike | None = None,
               workers: int = 1, progress: bool = True) -> DesignMap:
    """Estimate the ROA of every design on the grid ``l1`` x ``l2`` (m).

    The grid defaults to 50 x 50 over 0.1 to 0.4 m; the cells are evaluated in parallel
    over ``workers`` processes, with a progress bar.
    """
    l1 = length_grid() if l1 is None else np.asarray(l1, dtype=np.float64)
    l2 = length_grid() if l2 is None else np.asarray(l2, dtype=np.float64)
    cells = [(a, b) for a in l1 for b in l2]
    start = time.perf_counter()
    with WorkerPool(workers, progress) as pool:
        points = pool.map(study.evaluate, cells, desc=f"ROA map ({study.robot})")
    wall = time.perf_counter() - start
    return DesignMap(study, l1, l2, wall_time=wall, workers=workers,
                     **points_to_arrays(points, (len(l1), len(l2))))  # type: ignore[arg-type]
