"""The design with the largest ROA volume in a box of link lengths, by CMA-ES."""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import cma
import numpy as np
from tqdm.auto import tqdm

from ..errors import OptionError
from ..io.results import write_json
from ..limits import MAX_RUNS, check_size
from .maps import MAX_LENGTH
from .parallel import WorkerPool
from .study import DesignPoint, DesignStudy

__all__ = ["DesignOptimum", "optimize"]


@dataclass
class DesignOptimum:
    """The best design found by :func:`optimize`.

    ``best`` is a :class:`DesignPoint`, ``history`` every evaluation, ``stop`` the CMA-ES
    stop reasons, ``wall_time`` in s.
    """

    study: DesignStudy
    best: DesignPoint
    history: list[DesignPoint]
    bounds: tuple[float, float]
    seed: int
    stop: dict[str, Any] = field(default_factory=dict)
    wall_time: float = 0.0

    @property
    def evaluations(self) -> int:
        """Number of designs evaluated."""
        return len(self.history)

    def to_dict(self) -> dict[str, Any]:
        """The result as a JSON-ready mapping, with every evaluation."""
        return {"study": self.study.to_dict(), "best": asdict(self.best),
                "bounds": list(self.bounds), "seed": self.seed, "stop": self.stop,
                "evaluations": self.evaluations, "wall_time": self.wall_time,
                "history": [asdict(p) for p in self.history]}

    def to_json(self, path: str | os.PathLike) -> Path:
        """Write :meth:`to_dict` as JSON to ``path``."""
        return write_json(path, self.to_dict())


def _credited_volume(point: DesignPoint) -> float:
    """The volume the search credits: none for an estimate its own check refuted.

    SOS levels in particular can come out too large, and an optimiser would seek those
    out. Unverified estimates (a study without verification runs) keep theirs.
    """
    return 0.0 if point.status == "refuted" else point.volume


def optimize(study: DesignStudy, bounds: tuple[float, float] = (0.2, 0.3),
             x0: Sequence[float] | None = None,
             sigma0: float | None = None, max_evals: int = 120, seed: int = 0,
             workers: int = 1, progress: bool = True) -> DesignOptimum:
    """Maximise the ROA volume over ``l1, l2 in [low, high]`` (m) with CMA-ES (``cma``).

    ``x0`` defaults to the box centre, ``sigma0`` to a quarter of its width; each
    generation is evaluated over ``workers`` processes; ``seed`` seeds CMA-ES. Estimates
    refuted by their verification count as volume 0, in the search and for ``best`` (whose
    ``status`` says whether it was verified; it is refuted only if every estimate was).
    """
    low, high = (float(b) for b in bounds)
    if not 0 < low < high <= MAX_LENGTH:
        raise OptionError(f"bounds must satisfy 0 < low < high <= {MAX_LENGTH:g} m, got "
                          f"{bounds}")
    max_evals = check_size(max_evals, MAX_RUNS, "evaluations", f"max_evals {max_evals}")
    if max_evals < 1:
        raise OptionError(f"max_evals must be at least 1, got {max_evals}")
    x0 = [0.5 * (low + high)] * 2 if x0 is None else [float(v) for v in x0]
    sigma0 = 0.25 * (high - low) if sigma0 is None else float(sigma0)
    opts = {"bounds": [[low, low], [high, high]], "seed": int(seed) + 1,
            "maxfevals": int(max_evals), "verbose": -9, "tolx": 1e-4 * (high - low)}
    es = cma.CMAEvolutionStrategy(x0, sigma0, opts)
    history: list[DesignPoint] = []
    start = time.perf_counter()
    bar = tqdm(total=int(max_evals), desc=f"CMA-ES ({study.robot})", disable=not progress,
               leave=False)
    with WorkerPool(workers, progress=False) as pool, bar:
        while not es.stop() and len(history) < max_evals:
            n = min(es.popsize, max_evals - len(history))  # the last generation may be cut
            X = es.ask() if n == es.popsize else es.ask(n)
            points = pool.map(study.evaluate, [tuple(x) for x in X])
            history += points
            if n == es.popsize:
                es.tell(X, [-_credited_volume(p) for p in points])
            best = max(history, key=_credited_volume)
            bar.update(len(points))
            bar.set_postfix(volume=f"{best.volume:.4g}", l1=f"{best.l1:.4f}",
                            l2=f"{best.l2:.4f}")
    return DesignOptimum(study, best, history, (low, high), int(seed),
                         {k: (float(v) if isinstance(v, (int, float, np.floating)) else str(v))
                          for k, v in es.stop().items()}, time.perf_counter() - start)
