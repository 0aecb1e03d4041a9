"""CMA-ES tuning of controller parameters on a simulation loss (SPEC.md 4.6).

- :func:`cmaes` minimises any picklable ``loss(z) -> float`` with the ``cma`` package,
  evaluating each generation in parallel through a :class:`concurrent.futures.Executor`
  (by default :func:`pendulab.parallel.make_executor`: a process pool whose workers pin
  BLAS to one thread), seeded (its own
  :class:`numpy.random.Generator`, never the global one), with a tqdm progress bar.
- :class:`SimulationLoss` turns a controller family (:data:`SPACES`: ``pfl``, ``lqr``) into
  such a loss: it decodes ``z`` (log10 of the parameters), builds the controller, simulates
  the nominal run (plus optional seeded perturbed runs: the same profiles for every
  candidate) and scores it with one of :data:`LOSSES`.
- :func:`tune_controller` ties both together and returns a :class:`TuneResult`.

Results do not depend on the number of workers: a generation is evaluated as a whole and
the losses are told to CMA-ES in order.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import time
from collections.abc import Callable, Mapping
from contextlib import nullcontext
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import cma
import numpy as np

from ..control.lqr import LQRController
from ..control.pfl import PFL_START, pfl_with_lqr
from ..dynamics.angles import UPRIGHT, state_error
from ..errors import OptionError, PendulabError, check_choice
from ..io import write_json
from ..limits import MAX_POPSIZE, MAX_RUNS, check_size
from ..parallel import executor_scope
from ..params import ModelParams
from ..sim import GaussianPulses, SimEffects, SimulationError, simulate

if TYPE_CHECKING:
    from .._typing import ArrayLike, FloatArray, PathLike
    from ..contracts import Controller
    from ..sim import SimResult

__all__ = ["cmaes", "TuneResult", "SimulationLoss", "ParameterSpace", "SPACES", "LOSSES",
           "tune_controller", "swingup_loss"]

#: Success tolerance of the paper's benchmark (SPEC.md 8).
EPS = np.array([0.1, 0.1, 0.5, 0.5])
#: Loss of a run that failed (diverged, or the controller raised).
FAILED = 10.0


# --- the optimiser ------------------------------------------------------------------------
@dataclass
class TuneResult:
    """Outcome of a CMA-ES run.

    ``z_best``, ``z0`` (n,): search-space vectors; ``history``: the best loss after each
    generation; ``values``: the best named parameters; ``wall_time`` in s.
    """

    z_best: FloatArray
    loss_best: float
    z0: FloatArray
    loss0: float
    evaluations: int
    generations: int
    seed: int
    history: list[float] = field(default_factory=list)  # best loss after each generation
    names: tuple[str, ...] = ()
    values: dict[str, float] = field(default_factory=dict)
    wall_time: float = 0.0
    meta: dict[str, Any] = field(default_factory=dict)

    def to_json(self, path: PathLike) -> Path:
        """Write the result as JSON."""
        return write_json(path, asdict(self))


def cmaes(loss: Callable[[FloatArray], float], z0: ArrayLike, sigma0: float = 0.5, *,
          budget: int = 100, popsize: int | None = None,
          bounds: tuple[ArrayLike, ArrayLike] | None = None, workers: int = 1, seed: int = 0,
          executor: cf.Executor | None = None, progress: bool = True,
          description: str = "CMA-ES") -> TuneResult:
    """Minimise ``loss(z)`` from ``z0`` (n,) with step size ``sigma0``.

    ``budget``: number of loss evaluations (besides the one of ``z0``); ``popsize``: CMA-ES
    population (default ``4 + 3 ln n``); ``bounds``: ``(lower, upper)`` scalars or (n,);
    ``workers``: processes (1 evaluates in this process); ``executor``: any Executor
    instead (e.g. a dask client's); ``seed``: int, the same seed gives the same result.
    """
    z_start = np.asarray(z0, dtype=np.float64).reshape(-1)
    if budget < 1 or workers < 1:
        raise OptionError(f"budget and workers must be >= 1, got {budget} and {workers}")
    check_size(budget, MAX_RUNS, "simulations", f"budget {budget}")
    if popsize is not None and not 2 <= popsize <= MAX_POPSIZE:
        raise OptionError(f"popsize must be from 2 to {MAX_POPSIZE:,} (CMA-ES needs two "
                          f"candidates per generation), got {popsize}")
    if not (np.isfinite(sigma0) and sigma0 > 0):
        raise OptionError(f"sigma0 must be positive, got {sigma0}")
    rng = np.random.default_rng(seed)
    opts: dict[str, Any] = {"seed": math.nan, "randn": lambda lam, n: rng.standard_normal((lam, n)),
            "maxfevals": budget, "verbose": -9, "tolfun": 0.0, "tolx": 1e-12}
    if popsize is not None:
        opts["popsize"] = int(popsize)
    if bounds is not None:
        opts["bounds"] = [list(np.broadcast_to(b, z_start.shape)) for b in bounds]
    es = cma.CMAEvolutionStrategy(z_start, sigma0, opts)
    start = time.perf_counter()
    with nullcontext(executor) if executor is not None else executor_scope(workers) as pool:
        loss0 = float(loss(z_start))
        best_z, best, n_eval = z_start.copy(), loss0, 0
        history: list[float] = []
        bar = _progress(budget, description, progress)
        while n_eval < budget:
            n = min(es.popsize, budget - n_eval)
            zs = es.ask() if n == es.popsize else es.ask(n)
            values = [float(v) for v in pool.map(loss, [np.asarray(z) for z in zs])]
            if len(zs) == es.popsize:
                es.tell(zs, values)
            n_eval += len(zs)
            i = int(np.argmin(values))
            if values[i] < best:
                best, best_z = values[i], np.asarray(zs[i]).copy()
            history.append(best)
            bar.update(len(zs))
            bar.set_postfix(best=f"{best:.4g}")
            if len(zs) < es.popsize or es.stop():
                break
        bar.close()
    return TuneResult(z_best=best_z, loss_best=best, z0=z_start, loss0=loss0, evaluations=n_eval,
                      generations=len(history), seed=int(seed), history=history,
                      wall_time=time.perf_counter() - start,
                      meta={"sigma0": sigma0, "popsize": es.popsize, "workers": workers})


def _progress(total: int, description: str, enabled: bool) -> Any:
    """A tqdm progress bar over ``total`` simulations (disabled unless ``enabled``)."""
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=description, unit="sim", disable=not enabled, leave=False)


# --- losses and parameter spaces ----------------------------------------------------------
def swingup_loss(result: SimResult, kind: str = "swingup", eps: ArrayLike = EPS,
                 goal: ArrayLike = UPRIGHT) -> float:
    """Score one run (a :class:`pendulab.sim.SimResult`), lower is better.

    - ``closest``: ``min_t |e(t) / eps|`` (below 1 means the goal was reached);
    - ``final``: mean of ``|e / eps|`` over the last second;
    - ``swingup``: the time from which the state stays within eps, over the run length
      (in [0, 1)), or ``1 + log(1 + final)`` when it does not stay up.

    ``eps`` (4,) are the tolerances (rad, rad/s), ``goal`` (4,) the target state.
    """
    e = np.linalg.norm(state_error(result.x, goal) / np.asarray(eps), axis=1)
    if kind == "closest":
        return float(np.min(e))
    n_last = max(1, int(round(1.0 / float(result.meta.get("dt", 0.002)))))
    final = float(np.mean(e[-n_last:]))
    if kind == "final":
        return final
    if kind != "swingup":
        raise OptionError(f"unknown loss {kind!r}; expected one of {', '.join(LOSSES)}")
    t_up = result.stays_from(eps, goal)
    if t_up is None:
        return 1.0 + math.log1p(final)
    return float((t_up - result.t[0]) / (result.t[-1] - result.t[0]))


#: Names of the run scores of :func:`swingup_loss`.
LOSSES = ("swingup", "closest", "final")


@dataclass(frozen=True)
class ParameterSpace:
    """Named positive parameters searched as ``z = log10(value)`` within ``bounds``."""

    names: tuple[str, ...]
    defaults: tuple[float, ...]
    bounds: tuple[float, float] = (-4.0, 3.0)

    def encode(self, values: Mapping[str, float]) -> FloatArray:
        """``log10`` of the named values (n,)."""
        v = np.array([float(values[k]) for k in self.names])
        if not np.all(np.isfinite(v) & (v > 0)):
            raise OptionError(f"parameters {dict(zip(self.names, v.tolist(), strict=True))} "
                              "must be positive finite numbers to tune")
        return np.log10(v)

    def decode(self, z: ArrayLike) -> dict[str, float]:
        """Named values of the search vector ``z``."""
        return {k: float(10.0 ** zi) for k, zi in zip(self.names, np.asarray(z), strict=True)}


#: Tunable families: PFL gains and LQR cut (``pfl``); LQR weights (``lqr``).
SPACES = {
    "pfl": ParameterSpace(("kp", "kd", "ke", "cut"), (1.0, 1.0, 1.0, 15.0)),
    "lqr": ParameterSpace(("q1", "q2", "q3", "q4", "r"), (1.0, 1.0, 0.1, 0.1, 1.0)),
}


def _build(family: str, params: ModelParams, values: dict[str, float],
           fixed: dict[str, Any]) -> Controller:
    """The ``family``'s controller with the named ``values`` and the ``fixed`` options."""
    if family == "pfl":
        return pfl_with_lqr(params, values["kp"], values["kd"], values["ke"], values["cut"],
                            **fixed)
    Q = [values[k] for k in ("q1", "q2", "q3", "q4")]
    return LQRController(params, Q=Q, R=values["r"], **fixed)


@dataclass(frozen=True)
class SimulationLoss:
    """Picklable loss ``z -> float`` of a controller family on a simulated plant.

    ``family``: a key of :data:`SPACES`; ``plant``: the simulated model; ``design``: the
    controller's model (default the plant); ``fixed``: extra controller options (e.g. the
    LQR ``Q``, ``R`` of ``pfl``); ``x0`` (4,), ``t_final``, ``dt`` (s); ``kind``: a run score
    of :func:`swingup_loss`; ``perturbations``: number of extra runs with random Gaussian
    torque pulses (SPEC.md 3 defaults), drawn from ``seed``; the loss is the mean score.
    """

    family: str
    plant: ModelParams
    design: ModelParams | None = None
    fixed: dict[str, Any] = field(default_factory=dict)
    x0: tuple[float, ...] = PFL_START
    t_final: float = 20.0
    dt: float = 0.002
    kind: str = "swingup"
    perturbations: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        check_choice(self.family, SPACES, "controller family")
        check_choice(self.kind, LOSSES, "loss")
        if int(self.perturbations) != self.perturbations or self.perturbations < 0:
            raise OptionError(f"perturbations must be a whole number >= 0, got "
                              f"{self.perturbations}")
        check_size(1 + self.perturbations, MAX_RUNS, "runs per evaluation",
                   f"perturbations {self.perturbations}")

    @property
    def space(self) -> ParameterSpace:
        """The family's parameter space."""
        return SPACES[self.family]

    def _effects(self) -> list[SimEffects]:
        """The run effects: the nominal run, then the seeded perturbed runs."""
        effects = [SimEffects()]
        seeds = np.random.SeedSequence(self.seed).spawn(self.perturbations)
        for s in seeds:
            pulses = GaussianPulses.random(np.random.default_rng(s), self.t_final,
                                           min_dist=min(1.0, self.t_final / 4))
            effects.append(SimEffects(perturbation=pulses))
        return effects

    def __call__(self, z: ArrayLike) -> float:
        """The mean run score of the parameters ``z`` (``FAILED`` for a failed build)."""
        try:
            controller = _build(self.family, self.design or self.plant, self.space.decode(z),
                                self.fixed)
        except PendulabError:
            return FAILED
        scores = []
        for effects in self._effects():
            try:
                run = simulate(self.plant, controller, self.x0, self.t_final, self.dt,
                               effects=effects)
                scores.append(swingup_loss(run, self.kind))
            except SimulationError:
                scores.append(FAILED)
        return float(np.mean(scores))


def tune_controller(loss: SimulationLoss, start: Mapping[str, float] | None = None, *,
                    sigma0: float = 0.3, budget: int = 100, popsize: int | None = None,
                    workers: int = 1, seed: int = 0, executor: cf.Executor | None = None,
                    progress: bool = True) -> TuneResult:
    """Tune ``loss.family``'s parameters from ``start`` (default the space's defaults).

    ``sigma0`` is in decades (0.3: about a factor 2). Returns a :class:`TuneResult` whose
    ``values`` are the best named parameters.
    """
    space = loss.space
    first = dict(zip(space.names, space.defaults, strict=True)) | dict(start or {})
    result = cmaes(loss, space.encode(first), sigma0, budget=budget, popsize=popsize,
                   bounds=space.bounds, workers=workers, seed=seed, executor=executor,
                   progress=progress, description=f"tune {loss.family}")
    result.names = space.names
    result.values = space.decode(result.z_best)
    result.meta |= {"family": loss.family, "plant": loss.plant.name, "robot": loss.plant.robot,
                    "loss": loss.kind, "perturbations": loss.perturbations,
                    "start": first, "x0": list(loss.x0), "t_final": loss.t_final,
                    "dt": loss.dt, "fixed": loss.fixed}
    return result

