"""From a protocol to independent, seeded simulation tasks, and running one task.

A :class:`BenchmarkSpec` fixes the protocol, the robot, the nominal model and the
controller; :func:`make_tasks` lists its tasks (task 0 is the unperturbed nominal run used
for relative costs); :func:`run_task` runs one in any process. Each task's randomness comes
from ``SeedSequence(root_seed, spawn_key=(index,))``, so results do not depend on the order
or the place in which tasks run. A task whose run fails (the simulation diverged, the
controller raised) is a failed task; a configuration error raises out of the benchmark.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import __version__
from .. import params as P
from ..control.registry import make_controller
from ..errors import OptionError
from ..filters import OnlineFilter, make_filter
from ..sim import SimEffects, SimulationError, run_success, simulate
from .checkpoint import identity_key
from .criteria import RunContext, get_kind
from .protocol import Criterion, Protocol

if TYPE_CHECKING:
    from .._typing import ControllerLike, FloatArray
    from ..sim import SimResult

__all__ = ["ControllerSpec", "BenchmarkSpec", "Task", "TaskResult", "make_tasks", "run_task",
           "benchmark_controller", "run_cost"]


@dataclass(frozen=True)
class ControllerSpec:
    """A controller by name or plug-in spec (each worker resolves it).

    Parameters
    ----------
    name : str
        A registered name, preset or plug-in spec (``path/file.py:factory``).
    options : dict
        JSON-able options of its factory.
    family : str, optional
        The record whose timing it runs with (default its own).
    x0 : tuple of 4 float
        The start state (rad, rad/s).
    """

    name: str
    options: dict[str, Any] = field(default_factory=dict)
    family: str | None = None
    x0: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)

    @property
    def timing_family(self) -> str:
        """The record whose timing it runs with."""
        return self.family or self.name

    def key(self) -> str:
        """The spec as canonical JSON (a cache key)."""
        return json.dumps(asdict(self), sort_keys=True, default=str)


@dataclass(frozen=True)
class BenchmarkSpec:
    """One benchmark: a protocol, a robot, a nominal model name, a controller, a root seed.

    Parameters
    ----------
    protocol : Protocol
        The robustness protocol.
    robot : str
        ``acrobot`` or ``pendubot``.
    model : str
        The nominal model's name (unless the protocol fixes one).
    controller : ControllerSpec
        The tested controller.
    seed : int
        The root seed, a non-negative integer.
    nominal : ModelParams, optional
        The nominal model as loaded (the runner pins it, so a parameter file edited during
        a run changes nothing).

    Raises
    ------
    OptionError
        If the seed is not a non-negative integer.
    """

    protocol: Protocol
    robot: str
    model: str
    controller: ControllerSpec
    seed: int = 0
    nominal: P.ModelParams | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        seed = self.seed
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise OptionError(f"the seed must be a non-negative integer, got {seed!r}")

    def nominal_params(self) -> P.ModelParams:
        """The nominal model: the pinned one, else loaded from its name."""
        if self.nominal is not None:
            return self.nominal
        name = self.protocol.model or self.model
        return P.load(name, robot=self.robot, variant=self.protocol.nominal_variant,
                      torque_limit=self.protocol.torque_limit)

    def pinned(self) -> BenchmarkSpec:
        """The benchmark with its nominal model loaded once (see ``nominal``)."""
        return self if self.nominal is not None else replace(self, nominal=self.nominal_params())

    def identity(self) -> dict[str, Any]:
        """The values that determine the benchmark's results, by label.

        This is a checkpoint's header: the nominal model's parameters as loaded, not its
        name or path.
        """
        c = self.controller
        return {"protocol": self.protocol.version, "robot": self.robot,
                "model": self.nominal_params().to_dict(), "controller": c.name,
                "controller options": c.options, "timing family": c.timing_family,
                "start state": list(c.x0), "controller source": _source_digest(c.name),
                "seed": int(self.seed), "software version": __version__}

    @property
    def key(self) -> str:
        """Hash of :meth:`identity` (for checkpoints)."""
        return identity_key(self.identity())


def _source_digest(controller: str) -> str | None:
    """A hash of a plug-in controller's file (``path/to/file.py:factory``), else None."""
    path, sep, _ = controller.rpartition(":")
    if not (sep and path.endswith(".py") and Path(path).is_file()):
        return None
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


@dataclass(frozen=True)
class Task:
    """One simulation: criterion, value (index), filter variant and repetition."""

    index: int
    criterion: str
    value_index: int
    value: float
    variant: str
    repetition: int


@dataclass(frozen=True)
class TaskResult(Task):
    """Outcome of one task (``cost`` is None when the run failed)."""

    success: bool
    reached: bool
    final: bool
    cost: float | None
    error: str | None
    wall_time: float

    def to_dict(self) -> dict[str, Any]:
        """The fields as a dict."""
        return asdict(self)


def make_tasks(protocol: Protocol) -> list[Task]:
    """All tasks of a protocol; index 0 is the nominal (unperturbed) run."""
    tasks = [Task(0, "nominal", 0, float("nan"), "none", 0)]
    for c in protocol.criteria:
        for vi, value in enumerate(c.sweep):
            for variant in c.variants:
                for rep in range(c.repetitions):
                    tasks.append(Task(len(tasks), c.name, vi, float(value), variant, rep))
    return tasks


def variant_filter(protocol: Protocol, variant: str, dt: float,
                   nominal: P.ModelParams) -> OnlineFilter:
    """The filter of a criterion variant (a registered filter name).

    Built for the step ``dt`` (s) on the nominal model; ``lowpass`` takes the protocol's
    ``lowpass_alpha``.
    """
    options = {"alpha": protocol.lowpass_alpha} if variant == "lowpass" else {}
    return make_filter(variant, dt=dt, params=nominal, **options)


def _plant_and_effects(crit: Criterion | None, task: Task,
                       ctx: RunContext) -> tuple[P.ModelParams, SimEffects]:
    if crit is None:
        return ctx.nominal, SimEffects()
    plant, effects = get_kind(crit.kind).apply(crit, task.value, ctx)
    return plant, SimEffects(**effects)


def run_cost(result: SimResult, protocol: Protocol, error: FloatArray | None = None) -> float:
    """The cost ``J = mean_t e^T Q e + mean_t u^T R u + e_N^T Qf e_N`` of a run.

    ``e`` are the wrapped errors to the goal: ``error`` (N+1, 4) if already computed, else
    ``result.error()``; ``Q``, ``R``, ``Qf`` are the protocol's (diagonal) cost weights.
    """
    e = result.error() if error is None else error
    Q, Qf = np.asarray(protocol.cost_Q), np.asarray(protocol.cost_Qf)
    return float(np.mean((e ** 2) @ Q) + protocol.cost_R * np.mean(np.sum(result.u ** 2, axis=1))
                 + (e[-1] ** 2) @ Qf)


_CONTROLLERS: dict[tuple[Any, ...], ControllerLike] = {}  # (controller key, nominal, robot, values)


def benchmark_controller(spec: BenchmarkSpec, nominal: P.ModelParams | None = None
                         ) -> ControllerLike:
    """The controller of a benchmark on its nominal model, built once per process.

    It is reset before each run. Raises what building it raises (unknown name, bad
    options, ...).
    """
    nominal = spec.nominal_params() if nominal is None else nominal
    key = (spec.controller.key(), nominal.name, nominal.robot, tuple(nominal.as_array()))
    if key not in _CONTROLLERS:
        _CONTROLLERS[key] = make_controller(spec.controller.name, nominal,
                                            **spec.controller.options)
    return _CONTROLLERS[key]


def run_task(spec: BenchmarkSpec, task: Task) -> TaskResult:
    """Run one task (in any process).

    A failing simulation (:class:`SimulationError`: it diverged, the controller raised) is a
    failed task, not an error. Configuration errors raise: a controller that cannot be built
    (:func:`benchmark_controller`), options the simulation or a criterion kind refuses.
    """
    start = time.perf_counter()
    protocol = spec.protocol
    settings = protocol.settings_for(spec.controller.timing_family)
    nominal = spec.nominal_params()
    crit = None if task.criterion == "nominal" else \
        next(c for c in protocol.criteria if c.name == task.criterion)
    seed = np.random.SeedSequence(spec.seed, spawn_key=(task.index,))
    rng_pert, rng_sim = (np.random.default_rng(s) for s in seed.spawn(2))
    error: str | None = None
    cost: float | None = None
    reached = final = success = False
    ctrl = benchmark_controller(spec, nominal)
    plant, effects = _plant_and_effects(crit, task, RunContext(protocol, nominal, rng_pert,
                                                               settings.t_final))
    filt = variant_filter(protocol, task.variant, settings.dt, nominal)
    try:
        res = simulate(plant, ctrl, spec.controller.x0, settings.t_final, settings.dt,
                       integrator=protocol.integrator, effects=effects, filter=filt,
                       seed=rng_sim)
    except SimulationError as exc:
        error = f"{type(exc).__name__}: {exc}"
    else:
        deviation = res.error()
        inside = np.all(np.abs(deviation) < np.asarray(protocol.eps), axis=-1)
        reached, final = run_success(inside, "reached"), run_success(inside, "final")
        success = run_success(inside, protocol.success_rule)
        cost = run_cost(res, protocol, deviation)
    return TaskResult(**asdict(task), success=bool(success), reached=bool(reached),
                      final=bool(final), cost=cost, error=error,
                      wall_time=time.perf_counter() - start)
