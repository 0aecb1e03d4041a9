"""Tuning against a leaderboard's score: the ``sim-v2`` and ``robustness-v2`` objectives.

:class:`ScoreLoss` is a picklable loss ``z -> float`` for :func:`~pendulab.tune.cmaes`: it
decodes ``z`` into a ``fast-tvlqr`` swing-up problem (:class:`~pendulab.control.fast_swingup.
FastSwingup`; ``z = [T, log10 q_pos, log10 q_vel, log10 R, log10 qf_pos, log10 qf_vel]``:
the horizon in s and the iLQR weights, one per kind of state entry), builds the controller
(its iLQR nominal, TVLQR, LQR), runs the board's single swing-up
(:func:`~pendulab.benchmark.performance.run_performance` under the board's protocol) with
the given seed(s) and returns ``-score`` (the mean over the seeds). A run that fails gets
``1 + |e(T) / (1, 1, 4, 4)|`` (capped at 10), ``e(T)`` the wrapped error to the upright
when the nominal ends; a nominal that misses the upright gets 10.
:func:`tune_fast_tvlqr` runs CMA-ES on it, then scores the best candidate on held-back
seeds (the overfitting check).

The ``robustness-v2`` objective is the robustness board's score (the mean of its six
category scores over the protocol's 723 runs, :func:`~pendulab.benchmark.run_benchmark`,
about 5 s a candidate): a candidate that cannot be built scores 0. Its search vector adds the
levers that hold up under model error, delay and noise: ``z[6:] = [log10 lqr_R, log10 s_v,
log10 tvlqr_R, log10 estimator]``, the balancing LQR's input weight, a factor on its
velocity weights (``lqr_Q = (q1, q2, s_v q3, s_v q4)`` of the base problem), the TVLQR's
input weight and the velocity variance of the Kalman estimate near the upright
(:class:`~pendulab.control.fast_swingup.FastSwingup`'s ``estimator``); with
``keep_nominal`` the search keeps the base's swing-up (its horizon and iLQR weights: the
sim-v2 entry's nominal) and varies these four alone. With
``floor``, an entry whose sim-v2 score falls below it is penalised by ``5 (floor - score)``
(the robust entry keeps its sim-v2 score).
"""

from __future__ import annotations

import concurrent.futures as cf
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace

import numpy as np

from .._typing import ArrayLike, FloatArray
from ..benchmark import BenchmarkSpec, ControllerSpec, load_protocol, run_benchmark
from ..benchmark.boards import BOARDS, Board
from ..benchmark.performance import (
    PerformanceProtocol,
    design_model,
    load_performance_protocol,
    run_performance,
)
from ..control.estimation import RIG_R_MEAS
from ..control.fast_swingup import FastSwingup, fast_tvlqr
from ..dynamics.angles import UPRIGHT, state_error
from ..errors import OptionError, PendulabError
from .tuner import FAILED, TuneResult, cmaes

__all__ = ["ScoreLoss", "OBJECTIVES", "TUNE_START", "tune_fast_tvlqr", "score_entry",
           "tune_start", "tune_scaled", "seed_check"]

#: Objectives of ``pendulab tune --objective``: the boards (:data:`~pendulab.benchmark.boards.
#: BOARDS`) whose score is the loss.
OBJECTIVES: dict[str, Board] = {name: BOARDS[name] for name in ("sim-v2", "robustness-v2")}
#: Where ``pendulab tune --controller fast-tvlqr`` starts: the best of a hand scan (horizon
#: 1, 1.5, 2 s; R 0.3 to 10; Q 0.3 to 3; velocity weights 0.1 or 1) on the sim-v2 score,
#: with a 0.2 s blend at the handover (kept: the search does not vary it).
TUNE_START = {
    "acrobot": FastSwingup(1.5, (1.0, 1.0, 1.0, 1.0), 10.0, (1000.0, 1000.0, 100.0, 100.0),
                           blend=0.2),
    "pendubot": FastSwingup(2.0, (1.0, 1.0, 0.1, 0.1), 3.0, (1000.0, 1000.0, 100.0, 100.0),
                            blend=0.2),
}


def tune_start(robot: str, objective: str) -> FastSwingup:
    """Where ``pendulab tune --objective`` starts.

    :data:`TUNE_START` for sim-v2; for robustness-v2 the shipped ``fast-tvlqr`` entry
    (``presets/fast_tvlqr.yml``) with the rig's estimator (its velocity variance
    :data:`~pendulab.control.estimation.RIG_R_MEAS`).
    """
    if objective == "sim-v2":
        return TUNE_START[robot]
    return replace(FastSwingup.from_preset(robot), estimator=RIG_R_MEAS[2])


#: Error scale of a failed run's loss (rad, rad, rad/s, rad/s).
_MISS_SCALE = np.array([1.0, 1.0, 4.0, 4.0])


@dataclass(frozen=True)
class ScoreLoss:
    """``-score`` of the ``fast-tvlqr`` problem ``z`` (see the module) on ``robot``.

    ``objective``: a key of :data:`OBJECTIVES`; ``seeds``: the runs' seeds (the loss is the
    mean); ``base``: the problem whose other settings (LQR, TVLQR weights) ``z`` keeps;
    ``floor``: the sim-v2 score a robustness candidate must keep (None: no constraint);
    ``keep_nominal``: a robustness search keeps the base's swing-up (see the module).
    """

    robot: str
    base: FastSwingup
    objective: str = "sim-v2"
    seeds: tuple[int, ...] = (0,)
    floor: float | None = None
    keep_nominal: bool = False

    def __post_init__(self) -> None:
        if self.objective not in OBJECTIVES:
            raise OptionError(f"unknown objective {self.objective!r}; known: "
                              f"{', '.join(OBJECTIVES)}")
        if self.robot not in ("acrobot", "pendubot"):
            raise OptionError(f"the {self.objective} objective is for the acrobot or the "
                              f"pendubot, not {self.robot!r}")
        if not self.seeds:
            raise OptionError("the loss needs at least one seed")
        if (self.floor is not None or self.keep_nominal) and not self.robust:
            raise OptionError("a sim-v2 floor and keeping the nominal apply to the "
                              "robustness-v2 objective")

    @property
    def robust(self) -> bool:
        """Whether the board is a robustness board (the search vector has 10 entries)."""
        return OBJECTIVES[self.objective].kind == "robustness"

    @property
    def names(self) -> tuple[str, ...]:
        """The names of the search vector's entries."""
        if self.keep_nominal:
            return _ROBUST_NAMES
        return _NAMES + (_ROBUST_NAMES if self.robust else ())

    @property
    def protocol(self) -> PerformanceProtocol:
        """The board's performance protocol (sim-v2's for a robustness board's floor)."""
        return load_performance_protocol(OBJECTIVES["sim-v2" if self.robust
                                                     else self.objective].protocol)

    @staticmethod
    def _swingup_vector(swingup: FastSwingup) -> np.ndarray:
        """The swing-up's part (6,) of the search vector."""
        return np.array([swingup.horizon, np.log10(swingup.Q[0]), np.log10(swingup.Q[2]),
                         np.log10(swingup.R), np.log10(swingup.Qf[0]),
                         np.log10(swingup.Qf[2])])

    def encode(self, swingup: FastSwingup) -> np.ndarray:
        """The search vector (6,) or (10,) of ``swingup`` (its joints' first entries).

        A robustness vector needs an ``estimator`` > 0.
        """
        z = list(self._swingup_vector(swingup))
        if self.robust:
            z += [np.log10(swingup.lqr_R), np.log10(swingup.lqr_Q[2] / self.base.lqr_Q[2]),
                  np.log10(swingup.tvlqr_R), np.log10(swingup.estimator)]
        return np.array(z[len(_NAMES):] if self.keep_nominal else z)

    def decode(self, z: ArrayLike) -> FastSwingup:
        """The problem of the search vector ``z`` (6,) or (10,)."""
        z = np.asarray(z, dtype=np.float64)
        if self.keep_nominal:
            z = np.concatenate([self._swingup_vector(self.base), z])
        q, qv, r, qf, qfv = (10.0 ** z[1:6]).tolist()
        out = replace(self.base, horizon=float(z[0]), Q=(q, q, qv, qv), R=r,
                      Qf=(qf, qf, qfv, qfv))
        if not self.robust:
            return out
        lqr_r, s_v, tv_r, var = (10.0 ** z[6:10]).tolist()
        q1, q2, q3, q4 = self.base.lqr_Q
        return replace(out, lqr_R=lqr_r, lqr_Q=(q1, q2, s_v * q3, s_v * q4), tvlqr_R=tv_r,
                       estimator=var)

    def __call__(self, z: ArrayLike) -> float:
        """``-score`` of ``z`` (mean over the seeds), or the miss of a failed run."""
        if self.robust:
            return self._robust_loss(z)
        spec = self.protocol
        try:
            swingup = self.decode(z)
            ctrl = fast_tvlqr(design_model(self.robot, spec), swingup, spec.dt, cache=False)
        except PendulabError:
            return FAILED
        losses = []
        for seed in self.seeds:
            out = run_performance(ctrl, self.robot, spec, seed=seed)
            if out["criteria"]["success"] and out["failed"] is None:
                losses.append(-out["score"])
                continue
            run = out["result"]
            i = min(int(np.searchsorted(run.t, swingup.horizon)), run.t.size - 1)
            miss = np.linalg.norm(state_error(run.x[i], UPRIGHT) / _MISS_SCALE)
            losses.append(1.0 + min(float(miss), FAILED - 1.0) if np.isfinite(miss)
                          else FAILED)
        return float(np.mean(losses))

    def _robust_loss(self, z: ArrayLike) -> float:
        """``-score`` of the robustness board (mean over the seeds), plus the floor's penalty."""
        swingup = self.decode(z)
        try:
            scores = [r["score"] for r in score_entry(self.robot, swingup, self.objective,
                                                      self.seeds)]
        except PendulabError:  # the nominal misses the upright: the worst score
            return 0.0
        loss = -float(np.mean(scores))
        if self.floor is not None:
            sim = score_entry(self.robot, swingup, "sim-v2", (0,))[0]["score"]
            loss += 5.0 * max(0.0, self.floor - sim)
        return loss


def score_entry(robot: str, swingup: FastSwingup, objective: str = "sim-v2",
                seeds: Iterable[int] = (0,), cache: bool = True) -> list[dict]:
    """The board's run of ``fast-tvlqr`` with ``swingup`` per seed.

    Returns one dict per seed: ``seed``, ``score`` and the criteria (a performance board)
    or the category scores (a robustness board: its benchmark run serially, the nominal
    cached on disk whatever ``cache`` says, as the benchmark's controller is built by name).
    """
    board = OBJECTIVES[objective]
    if board.kind == "robustness":
        protocol = load_protocol(board.protocol)
        cspec = ControllerSpec("fast-tvlqr", swingup.to_dict())
        out = []
        for seed in seeds:
            res = run_benchmark(BenchmarkSpec(protocol, robot, protocol.model or "", cspec,
                                              seed=int(seed)), progress=False)
            out.append({"seed": int(seed), "score": res.score, **res.category_scores()})
        return out
    spec = load_performance_protocol(board.protocol)
    ctrl = fast_tvlqr(design_model(robot, spec), swingup, spec.dt, cache=cache)
    out = []
    for seed in seeds:
        run = run_performance(ctrl, robot, spec, seed=seed)
        out.append({"seed": int(seed), "score": run["score"], **run["criteria"]})
    return out


#: Names of the search vector's entries (sim-v2), and those the robustness objective adds.
_NAMES = ("horizon", "log10_q", "log10_qv", "log10_R", "log10_qf", "log10_qfv")
_ROBUST_NAMES = ("log10_lqr_R", "log10_lqr_vel_factor", "log10_tvlqr_R", "log10_estimator")
#: Search bounds of ``z``: horizon (s), then decades of the weights (and of the robustness
#: objective's LQR input weight, LQR velocity factor, TVLQR input weight, estimator variance).
_BOUNDS = (np.array([1.0, -3.0, -3.0, -2.0, 0.0, -1.0]), np.array([3.0, 2.0, 2.0, 2.0, 5.0, 4.0]))
_ROBUST_BOUNDS = (np.array([-2.0, -3.0, -2.0, -5.0]), np.array([3.0, 1.0, 2.0, 0.0]))
#: Initial step of ``z``: 0.25 s on the horizon, half a decade on the weights.
_SIGMA_SCALE = np.array([0.5, 1.0, 1.0, 1.0, 1.0, 1.0])


def tune_fast_tvlqr(loss: ScoreLoss, start: FastSwingup | None = None, *,
                    sigma0: float = 0.5, budget: int = 200, popsize: int | None = None,
                    workers: int = 1, seed: int = 0,
                    held_back: tuple[int, ...] = (1, 2, 3, 4, 5),
                    executor: cf.Executor | None = None, progress: bool = True
                    ) -> tuple[TuneResult, FastSwingup, dict]:
    """CMA-ES over ``z`` (see the module) from ``start`` (default ``loss.base``).

    The best problem is then scored on ``loss.seeds`` and on the ``held_back`` seeds.
    Returns ``(result, best problem, check)``, ``check`` holding both means and their gap.

    ``sigma0`` is in decades of the weights (half of it in s on the horizon).
    """
    z0 = loss.encode(loss.base if start is None else start)
    scale, lo, hi = _SIGMA_SCALE, *_BOUNDS
    if loss.robust:
        scale = np.concatenate([scale, np.ones(len(_ROBUST_NAMES))])
        lo, hi = np.concatenate([lo, _ROBUST_BOUNDS[0]]), np.concatenate([hi, _ROBUST_BOUNDS[1]])
    if loss.keep_nominal:
        n = len(_NAMES)
        scale, lo, hi = scale[n:], lo[n:], hi[n:]
    result = tune_scaled(loss, z0, scale, (lo, hi), sigma0=sigma0, budget=budget,
                         popsize=popsize, workers=workers, seed=seed, executor=executor,
                         progress=progress,
                         description=f"tune fast-tvlqr {loss.robot} {loss.objective}")
    best = loss.decode(result.z_best)
    check = seed_check(lambda seeds: [r["score"] for r in score_entry(
        loss.robot, best, loss.objective, seeds, cache=False)], loss.seeds, held_back)
    result.names = loss.names
    result.values = dict(zip(result.names, map(float, result.z_best), strict=True))
    result.meta |= {"family": "fast-tvlqr", "robot": loss.robot, "objective": loss.objective,
                    "check": check, "best": best.to_dict()}
    return result, best, check


def tune_scaled(loss: Callable[[FloatArray], float], z0: ArrayLike, scale: ArrayLike,
                bounds: tuple[ArrayLike, ArrayLike], *, sigma0: float, budget: int,
                popsize: int | None, workers: int, seed: int, executor: cf.Executor | None,
                progress: bool, description: str) -> TuneResult:
    """:func:`~pendulab.tune.cmaes` of ``loss`` over ``z / scale``, from ``z0`` (n,).

    ``scale`` (n,) sets each entry's step (``sigma0 * scale``: CMA-ES searches ``z / scale``);
    ``bounds`` ``(lower, upper)`` (n,) are on ``z``. The result's ``z_best`` and ``z0`` are
    in ``z`` (the scale undone).
    """
    scale = np.asarray(scale, dtype=np.float64)
    lo, hi = (np.asarray(b, dtype=np.float64) for b in bounds)
    result = cmaes(_Scaled(loss, scale), np.asarray(z0) / scale, sigma0, budget=budget,
                   popsize=popsize, bounds=(lo / scale, hi / scale),
                   workers=workers, seed=seed, executor=executor, progress=progress,
                   description=description)
    result.z_best, result.z0 = result.z_best * scale, result.z0 * scale
    return result


def seed_check(scores: Callable[[tuple[int, ...]], list[float]], seeds: Iterable[int],
               held_back: Iterable[int]) -> dict:
    """The overfitting check of a tuned entry: its mean score on ``seeds`` and ``held_back``.

    ``scores(seeds)`` gives the entry's score per seed. Returns ``tuning_seeds``,
    ``tuning_mean``, ``held_back_seeds``, ``held_back_mean`` and their ``gap`` (tuning minus
    held back).
    """
    seeds, held_back = tuple(seeds), tuple(held_back)
    tuned, held = scores(seeds), scores(held_back)
    return {"tuning_seeds": list(seeds), "tuning_mean": float(np.mean(tuned)),
            "held_back_seeds": list(held_back), "held_back_mean": float(np.mean(held)),
            "gap": float(np.mean(tuned) - np.mean(held))}


@dataclass(frozen=True)
class _Scaled:
    """``loss(z * scale)`` (CMA-ES searches the scaled vector; picklable)."""

    loss: Callable[[FloatArray], float]
    scale: np.ndarray

    def __call__(self, z: ArrayLike) -> float:
        return self.loss(np.asarray(z) * self.scale)
