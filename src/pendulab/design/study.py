"""Link-length design for a large LQR region of attraction (SPEC.md 7).

A :class:`DesignStudy` says how one design ``(l1, l2)`` is scored: the design model of
:func:`pendulab.params.design_model` (point masses, ideal motors), the upright LQR with
``Q``, ``R``, and an ROA estimator of :mod:`pendulab.roa` with its options. Every design
is estimated with the same seed (common random numbers), so differences between designs
are not sampling noise and the objective CMA-ES sees is deterministic.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from ..errors import OptionError, check_choice
from ..params import Actuation, ModelParams, design_model
from ..roa import METHODS, ROAEstimate, RunSettings, estimate, lqr_closed_loop

__all__ = ["DesignStudy", "DesignPoint"]


@dataclass(frozen=True)
class DesignPoint:
    """One scored design.

    Link lengths ``l1``, ``l2`` (m), ROA level ``rho`` and ``volume``, verification
    ``fraction`` and ``status`` of the estimate, wall time ``seconds`` (not compared).
    """

    l1: float
    l2: float
    rho: float
    volume: float
    fraction: float
    status: str
    seconds: float = field(default=0.0, compare=False)


@dataclass(frozen=True)
class DesignStudy:
    """How designs are scored (picklable, so worker processes can evaluate it).

    ``robot``: ``acrobot`` or ``pendubot``; ``method``: an ROA method of
    :data:`pendulab.roa.METHODS`; ``options``: keyword options of that estimator
    (``n_samples``, ``solver``, ``form``, ``n_verify``, ...); ``seed``: the seed of every
    estimate; ``mass`` (kg) and ``torque_limit`` (N m) of the design model.
    """

    robot: str = "acrobot"
    method: str = "najafi"
    Q: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0)
    R: float = 1.0
    mass: float = 0.6
    torque_limit: float = 6.0
    seed: int = 0
    options: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        runs = self.options.get("runs")
        if isinstance(runs, dict):  # read back from JSON
            object.__setattr__(self, "options", dict(self.options, runs=RunSettings(**runs)))
        if Actuation.parse(self.robot) is Actuation.FULL:
            raise OptionError("the design study is for the acrobot or the pendubot, not 'full'")
        check_choice(self.method, METHODS, "ROA method")

    def model(self, l1: float, l2: float) -> ModelParams:
        """The design model (SPEC.md 7) with link lengths ``l1``, ``l2`` (m)."""
        return design_model(float(l1), float(l2), self.robot, self.mass, self.torque_limit)

    def estimate(self, l1: float, l2: float) -> ROAEstimate:
        """The ROA estimate of design ``(l1, l2)``."""
        loop = lqr_closed_loop(self.model(l1, l2), Q=self.Q, R=self.R)
        return estimate(loop, self.method, seed=self.seed, **self.options)

    def evaluate(self, l1: float, l2: float) -> DesignPoint:
        """Score design ``(l1, l2)``: its ROA volume and how the estimate was verified."""
        start = time.perf_counter()
        est = self.estimate(l1, l2)
        v = est.verification
        return DesignPoint(float(l1), float(l2), est.rho, est.volume,
                           v.fraction if v is not None else float("nan"), est.status,
                           time.perf_counter() - start)

    def to_dict(self) -> dict[str, Any]:
        """The study's fields as a mapping (``DesignStudy(**d)`` rebuilds it)."""
        return asdict(self)


def points_to_arrays(points: list[DesignPoint], shape: tuple[int, ...]) -> dict[str, np.ndarray]:
    """Fields of ``points`` as arrays of ``shape`` (``status`` as strings)."""
    return {name: np.array([getattr(p, name) for p in points]).reshape(shape)
            for name in ("rho", "volume", "fraction", "status", "seconds")}
