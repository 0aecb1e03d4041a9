"""Tuning ``library-rti`` against the v3 board's score: the ``v3`` objective.

:class:`V3Loss` is a picklable loss ``z -> float`` for :func:`~pendulab.tune.cmaes`: it
decodes ``z`` into options of ``library-rti`` (:mod:`pendulab.control.rti`), builds the
entry as the leaderboard does (:func:`~pendulab.benchmark.performance.task_controller` on
the v3 design model), runs the board's own v3 run
(:func:`~pendulab.benchmark.performance.run_v3`) once per seed and returns ``-score`` (the
mean over the seeds). A candidate that fails (it cannot be built, or a run raises a
:class:`~pendulab.errors.PendulabError`) gets the worst loss, 0 (a score of 0).

The search vector holds the supervisor's lookup and catch settings, those that keep the
library (its plans, their TVLQRs and the MPC's cost): the plans are solved once and cached
on disk (``PENDULAB_CACHE``), so a candidate is a build that reads them and the v3 runs::

    z = [log10 time_weight, log10 rho, log10 rho_out / rho, log10 catch / rho,
         log10 catch_torque]

``time_weight`` (1/s) weighs a knot's time not "up" in the lookup; ``rho`` and ``rho_out``
(the LQR's cost-to-go) bound the balancing LQR's region with hysteresis, ``catch`` is the
region once a plan has ended, ``catch_torque`` the share of the torque limit the LQR's
unsaturated torque must keep to take over before a plan's end
(:class:`~pendulab.control.replan.ReplanSupervisor`). The ratios' exponents are clipped at 0
when decoded: ``rho_out >= rho`` and ``catch >= rho`` hold for any ``z``. Left out: the
balancing LQR's weights (``lqr_Q``, ``lqr_R``: its ``S`` decides which horizon a plan keeps,
and the plans' cache key does not hold it; it also redesigns every TVLQR), the TVLQR's
weights, ``plan_R``, ``horizons``, ``accept``, ``grid`` and ``upright_speeds`` (a library of
their own, minutes to solve), and the MPC's ``N``, ``max_iter`` (the compute bound per call).
"""

from __future__ import annotations

import concurrent.futures as cf
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._typing import ArrayLike, FloatArray
from ..benchmark.performance import run_v3, task_controller
from ..control.combinators import load_preset
from ..control.library import library_preset
from ..errors import OptionError, PendulabError
from .leaderboard import seed_check, tune_scaled
from .tuner import TuneResult

__all__ = ["V3Loss", "V3_NAMES", "V3_BOUNDS", "rti_preset", "score_rti", "tune_library_rti"]

#: The entry the v3 objective tunes.
CONTROLLER = "library-rti"
#: Names of the search vector's entries.
V3_NAMES = ("log10_time_weight", "log10_rho", "log10_rho_out_over_rho", "log10_catch_over_rho",
            "log10_catch_torque")
#: Search bounds of ``z`` (decades): time_weight 0.1 to 100 1/s; rho 0.3 to 20; rho_out and
#: catch 1 to 30 times rho; catch_torque 0.3 to 5 times the torque limit.
V3_BOUNDS = (np.array([-1.0, -0.5, 0.0, 0.0, -0.5]), np.array([2.0, 1.3, 1.5, 1.5, 0.7]))


def rti_preset(robot: str) -> dict[str, Any]:
    """``library-rti``'s settings for ``robot``: its preset over ``library-tvlqr``'s.

    ``presets/library_rti.yml`` over ``library_tvlqr.yml`` over ``replan_tvlqr.yml`` (the
    order the entry's factory merges them in).
    """
    if robot not in ("acrobot", "pendubot"):
        raise OptionError(f"{CONTROLLER} is for the acrobot or the pendubot, not {robot!r}")
    return library_preset(robot) | load_preset("library_rti", robot)


@dataclass(frozen=True)
class V3Loss:
    """``-mean v3 score`` of ``library-rti`` with the options of ``z`` (see the module).

    ``robot``: ``acrobot`` or ``pendubot``; ``seeds``: the v3 runs' seeds (the loss is the
    mean); ``protocol``: the performance protocol of the run (a v3 task).
    """

    robot: str
    seeds: tuple[int, ...] = (1, 2, 3)
    protocol: str = "v3"

    def __post_init__(self) -> None:
        rti_preset(self.robot)  # the robot check
        if not self.seeds:
            raise OptionError("the loss needs at least one seed")

    names = V3_NAMES

    def encode(self, options: dict[str, Any]) -> FloatArray:
        """The search vector (5,) of ``options`` (the preset's where a key is missing).

        ``rho_out`` and ``catch`` must be >= ``rho``, all of them > 0.
        """
        o = rti_preset(self.robot) | dict(options)
        v = {k: float(o[k]) for k in ("time_weight", "rho", "rho_out", "catch", "catch_torque")}
        if not all(np.isfinite(x) and x > 0 for x in v.values()):
            raise OptionError(f"the v3 search needs positive settings, got {v}")
        if v["rho_out"] < v["rho"] or v["catch"] < v["rho"]:
            raise OptionError(f"rho_out and catch must be >= rho, got {v}")
        return np.log10([v["time_weight"], v["rho"], v["rho_out"] / v["rho"],
                         v["catch"] / v["rho"], v["catch_torque"]])

    def decode(self, z: ArrayLike) -> dict[str, float]:
        """The options of the search vector ``z`` (5,): ``library-rti``'s keywords."""
        z = np.asarray(z, dtype=np.float64).reshape(-1)
        if z.size != len(V3_NAMES):
            raise OptionError(f"the v3 search vector has {len(V3_NAMES)} entries "
                              f"({' '.join(V3_NAMES)}), got {z.size}")
        rho = float(10.0 ** z[1])
        return {"time_weight": float(10.0 ** z[0]), "rho": rho,
                "rho_out": rho * float(10.0 ** max(z[2], 0.0)),
                "catch": rho * float(10.0 ** max(z[3], 0.0)),
                "catch_torque": float(10.0 ** z[4])}

    def __call__(self, z: ArrayLike) -> float:
        """``-score`` of ``z`` (mean over the seeds), 0 for a failing candidate."""
        try:
            scores = score_rti(self.robot, self.decode(z), self.seeds, self.protocol)
        except PendulabError:
            return 0.0
        return -float(np.mean(scores))


def score_rti(robot: str, options: dict[str, Any], seeds: Iterable[int],
              protocol: str = "v3") -> list[float]:
    """The v3 score per seed of ``library-rti`` built with ``options`` (one build)."""
    ctrl = task_controller(CONTROLLER, robot, options, protocol=protocol)
    return [float(run_v3(ctrl, robot, seed=int(s), protocol=protocol)["score"]) for s in seeds]


def tune_library_rti(loss: V3Loss, start: dict[str, Any] | None = None, *,
                     sigma0: float = 0.3, budget: int = 40, popsize: int | None = None,
                     workers: int = 1, seed: int = 0, held_back: tuple[int, ...] = (0, 4, 5),
                     executor: cf.Executor | None = None, progress: bool = True
                     ) -> tuple[TuneResult, dict[str, float], dict]:
    """CMA-ES over ``z`` (see the module) from ``start`` (default the shipped preset).

    ``sigma0`` is in decades. The best options are then scored on ``loss.seeds`` and on the
    ``held_back`` seeds (one build each). Returns ``(result, best options, check)``,
    ``check`` holding both means and their gap.
    """
    z0 = loss.encode(start or {})
    result = tune_scaled(loss, z0, np.ones(z0.size), V3_BOUNDS, sigma0=sigma0, budget=budget,
                         popsize=popsize, workers=workers, seed=seed, executor=executor,
                         progress=progress, description=f"tune {CONTROLLER} {loss.robot} v3")
    best = loss.decode(result.z_best)
    check = seed_check(lambda seeds: score_rti(loss.robot, best, seeds, loss.protocol),
                       loss.seeds, held_back)
    result.names = V3_NAMES
    result.values = dict(zip(V3_NAMES, map(float, result.z_best), strict=True))
    result.meta |= {"family": CONTROLLER, "robot": loss.robot, "objective": "v3",
                    "check": check, "best": best}
    return result, best, check
